"""Parts the learners share, as ``stable_baselines3.common`` does.

The base of every preference learner (:mod:`~agents.common.preference_learner`, with its
arguments in :mod:`~agents.common.learner_arguments`), the one list of feedback kinds
(:mod:`~agents.common.kinds`), replay buffers that keep true rewards apart, reward ensembles
(:mod:`~agents.common.reward_models`), query selection, state entropy and the text reader.

Nothing here imports a concrete teacher or the label store.
"""

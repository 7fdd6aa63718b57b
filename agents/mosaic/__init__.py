"""MOSAIC (Marta, Holk, Leite): one reward ensemble per objective; r_Ω = Σ w_i r_i.

Each objective's ensemble learns from preferences augmented with per-objective labels,
highlights and the teacher's words.

Built on :class:`agents.PEBBLE` (SB3 SAC, unsupervised pre-training, relabelling, label store,
save/load), replacing only the feedback round. Every choice the paper leaves open, as made here:

- **Environment.** The env returns the scalarized true reward and the objective vector in
  ``info["vector_reward"]`` (MO-Gymnasium's ``LinearReward`` wrapper does both;
  :func:`make_mosaic_env` applies it with the teacher's hidden weights, which only a simulated
  teacher and the evaluation see). :class:`VectorRewardReplayBuffer` keeps the vectors apart
  from the learner, like the scalar true rewards.
- **Per-objective models.** Objective i has its own
  :class:`~agents.common.reward_models.RewardEnsemble` r_i, trained on the pairs labelled for
  objective i: the teacher's ``per_objective`` label, else one read from its text
  (:func:`agents.common.text.labels_from_records`), else **the overall preference μ** (the
  paper, Sec. IV-B: "in case a feature is not present, it simply inherits the overall
  preference"; ``inherit_mu=False`` drops such pairs instead). So a click-only answer trains
  every objective. A label says which segment is *better* on that objective, so r_i
  estimates goodness on i.
- **Highlights (Sec. IV-C).** L_MOSAIC = L_CE − E_{h+}[Σ_{l=0}^{L} λ^l r_i(s_{j−l})] +
  E_{h−}[Σ_{l=0}^{L} λ^l r_i(s_{j−l})], the discount running backward from the highlight's
  end j (λ = ``highlight_lambda`` = 0.9; the paper gives no value), each expectation the mean
  over the minibatch's highlights of that kind. **Departure, the sign**: the paper prints
  +E_{h+} − E_{h−}, whose gradient lowers the reward of a liked stretch; the term has to raise
  it, so both signs are flipped (derivation in :func:`agents.mosaic.reward.highlight_loss`).
  ``highlight_weight`` (default 1, the paper) scales the term. Highlights come from the
  teacher (``answer.highlights``) and from its text through the search functions g_i
  (:func:`agents.mosaic.reward.search_highlights`: the "start"/"middle"/"end" the text names,
  else the best/worst window of r_i's current model; ``text_highlights=False`` turns them
  off).
- **Weights Ω_w.** ``weights="language"`` (default): Ω_w from all texts so far, re-estimated
  every round, by the parser's ``weights`` method if it has one (:class:`LLMParser`: the
  paper's LLM_weights) and else by the offline vote
  :func:`agents.common.text.omega_from_feedback` (**departure**: statements are counted,
  sentiment x value x intensity, with a uniform prior worth one statement; an LLM would weigh
  them by reasoning). Uniform until there is text. ``"uniform"`` fixes 1/k; a sequence fixes
  them. Since each r_i measures goodness, w_i >= 0 says how much objective i matters.
- **Query sampling (Sec. IV-A).** ``query_sampling="weighted_variance"`` (default): the
  paper's per-segment Σ_i Ω_wi (1/M) Σ_m (Σ_t r_i^m − μ̄_i)² over each objective's M members,
  summed over the two segments of a pair (**departures**: μ̄ per objective, not over all
  estimators; the pair sums its segments), top ``reward_batch`` of ``reward_batch x
  large_batch`` candidates; the first round is uniform, as in PEBBLE. ``"variance"`` is the
  same with uniform weights (MOSAIC without the weighting, the ablation's baseline),
  ``"weighted_preference_variance"`` the older Σ_i w_i Var_m P_i^m(σ¹ ≻ σ⁰),
  ``"literal_weighted_variance"`` the formula as printed, Σ_i Ω_wi (R_i − μ̄)² over the n
  objective estimators R_i (member means) with μ̄ their mean (not the default: it is large
  wherever the objectives disagree with each other, however certain each model is, so it
  asks about trade-offs rather than about what the models do not know), ``"uniform"``.
- **Reward.** The buffer holds r_Ω(s, a) = Σ_i w_i mean_m r_i^m(s, a), relabelled after every
  round.
- **Explanation (Step D).** :meth:`MOSAIC.explain` says the learned Ω_w in words
  (:func:`agents.common.text.explain_weights`; **departure**: a template, not an LLM).

Logger keys: ``mosaic/weight_<objective>``, ``mosaic/accuracy_<objective>``, ``mosaic/texts``,
plus PEBBLE's ``pebble/*``.
"""

from agents.mosaic.buffers import VectorRewardReplayBuffer, VectorSegmentPairs
from agents.mosaic.learner import MOSAIC, QUERY_SAMPLING
from agents.mosaic.reward import (
    MultiObjectiveReward,
    highlight_loss,
    highlight_mask,
    search_highlights,
    train_with_highlights,
)
from oracles.errors import ObjectiveMismatchError

__all__ = [
    "MOSAIC",
    "MultiObjectiveReward",
    "ObjectiveMismatchError",
    "QUERY_SAMPLING",
    "VectorRewardReplayBuffer",
    "VectorSegmentPairs",
    "highlight_loss",
    "highlight_mask",
    "search_highlights",
    "train_with_highlights",
]

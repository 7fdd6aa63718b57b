"""Reward ensembles learned from segment feedback, and buffer relabelling.

Shared by PEBBLE and MOSAIC (one ensemble per objective). A member maps one input row (for
PEBBLE a state-action pair ``(s, a)``, flattened and concatenated) to a scalar reward in
(-1, 1); a segment's return R is the sum of its rows' rewards, and

    P(seg1 preferred) = sigma(R(seg1) - R(seg0))          (Bradley-Terry)

Labels follow :class:`oracles.ComparisonAnswer`: mu = 0.0 when seg0 is preferred, 1.0 when seg1
is, 0.5 for equally good (a soft target).

The other kinds of segment feedback have their own likelihoods (:data:`FEEDBACK_LOSSES`,
trained together by :meth:`RewardEnsemble.train_feedback`):

- **best-of-k choice** (Luce's choice axiom): P(segment i chosen) = softmax(R)_i over the k
  shown (:func:`choice_loss`; for k = 2 it is Bradley-Terry);
- **ranking of k** (Plackett-Luce): P(pi) = prod_i exp R_{pi_i} / sum_{j >= i} exp R_{pi_j},
  also for a partial (top-m) ranking (:func:`plackett_luce_loss`);
- **rating of one segment** in n classes (RbRL, White et al., "Rating-based Reinforcement
  Learning", AAAI 2024, arXiv:2307.16348): the predicted returns of the rated segments are
  min-max normalized over the minibatch, R~ in [0, 1]; class boundaries 0 = b_0 <= b_1 <= ...
  <= b_n = 1 are placed so that the share of segments whose R~ falls into class i equals the
  share the teacher rated i (:func:`rating_boundaries`, held constant in the gradient), and

      Q(i) = exp(-k (R~ - b_i)(R~ - b_{i+1})) / sum_j exp(-k (R~ - b_j)(R~ - b_{j+1}))

  is trained by cross-entropy against the rating (:func:`rating_loss`). The product is
  negative only inside class i's interval, so Q peaks on the class whose interval holds R~.

The package's modules, each with one job (import from the package: every name below is
re-exported here):

- :mod:`~agents.common.reward_models.losses`: the likelihoods and the accuracy of returns;
- :mod:`~agents.common.reward_models.feedback`: :class:`SegmentFeedback`, answers as arrays;
- :mod:`~agents.common.reward_models.precision`: float32 or bfloat16 training arithmetic;
- :mod:`~agents.common.reward_models.ensemble`: :class:`RewardEnsemble`;
- :mod:`~agents.common.reward_models.batched`: the members' layers stacked for one pass over
  all of them (``member_pass="batched"``, :data:`MEMBER_PASSES`);
- :mod:`~agents.common.reward_models.stopping`: :class:`TrainResult`, the validation split and
  early stopping;
- :mod:`~agents.common.reward_models.training`: the epoch loop both fits share;
- :mod:`~agents.common.reward_models.relabel`: replay-buffer inputs and relabelling.

The classes give ``agents.common.reward_models`` as their ``__module__``, the path they had when
this was one module: pickles (SB3 zips, ``runtime.pkl``, replay buffers) name that path, so old
pickles load and new ones read the same.
"""

from __future__ import annotations

import numpy as np  # noqa: F401 (typing.get_type_hints(SegmentFeedback) looks ``np`` up here)

# names outside __all__ (the one-module list, unchanged) are re-exported with ``as``
from agents.common.kinds import FEEDBACK_KINDS
from agents.common.reward_models.batched import MEMBER_PASSES as MEMBER_PASSES
from agents.common.reward_models.batched import MemberPass as MemberPass
from agents.common.reward_models.ensemble import SMALL_BATCH as SMALL_BATCH
from agents.common.reward_models.ensemble import LeadingColumns, RewardEnsemble
from agents.common.reward_models.feedback import FEEDBACK_LOSSES, SegmentFeedback
from agents.common.reward_models.losses import (
    RATING_SHARPNESS,
    bradley_terry_loss,
    choice_loss,
    plackett_luce_loss,
    preference_accuracy,
    rating_boundaries,
    rating_loss,
    rating_probs,
)
from agents.common.reward_models.precision import PRECISIONS, Precision
from agents.common.reward_models.precision import resolve_precision as resolve_precision
from agents.common.reward_models.relabel import relabel_replay_buffer, replay_inputs
from agents.common.reward_models.stopping import MIN_VALIDATION_ANSWERS as MIN_VALIDATION_ANSWERS
from agents.common.reward_models.stopping import StopReason as StopReason
from agents.common.reward_models.stopping import TrainResult
from agents.common.reward_models.training import ExtraLoss

__all__ = [
    "ExtraLoss",
    "LeadingColumns",
    "FEEDBACK_KINDS",
    "FEEDBACK_LOSSES",
    "RATING_SHARPNESS",
    "SegmentFeedback",
    "choice_loss",
    "plackett_luce_loss",
    "rating_boundaries",
    "rating_loss",
    "rating_probs",
    "PRECISIONS",
    "Precision",
    "RewardEnsemble",
    "TrainResult",
    "bradley_terry_loss",
    "preference_accuracy",
    "replay_inputs",
    "relabel_replay_buffer",
]

for _cls in (LeadingColumns, RewardEnsemble, SegmentFeedback, TrainResult):
    _cls.__module__ = __name__  # the pickled class path of the one-module days
del _cls

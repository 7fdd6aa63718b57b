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
"""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.torch_layers import create_mlp
from torch import nn
from torch.nn import functional as F

from agents.common.cpu_kernels import bfloat16_autocast_error
from agents.common.kinds import FEEDBACK_KINDS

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


def bradley_terry_loss(returns0: th.Tensor, returns1: th.Tensor, mu: th.Tensor) -> th.Tensor:
    """Cross-entropy of Bradley-Terry preference probabilities against (soft) labels.

    loss = mean_b [ -(1 - mu_b) log sigma(R0_b - R1_b) - mu_b log sigma(R1_b - R0_b) ]

    Args:
        returns0: predicted returns of the first segments, shape (..., B).
        returns1: predicted returns of the second segments, same shape.
        mu: labels, shape (B,): 0 first preferred, 1 second, 0.5 equal.

    Returns:
        Scalar loss averaged over the last axis (and summed over leading axes, e.g. members).
    """
    logits = returns1 - returns0
    per = F.binary_cross_entropy_with_logits(logits, mu.expand_as(logits), reduction="none")
    return per.mean(dim=-1).sum()


def preference_accuracy(returns0: np.ndarray, returns1: np.ndarray, mu: np.ndarray) -> float:
    """Fraction of strict labels (mu in {0, 1}) whose preferred segment has the larger return.

    Equal labels (mu = 0.5) are left out; with no strict label the accuracy is 1.0.

    Args:
        returns0: shape (B,) or (M, B) (then averaged over the M members).
        returns1: same shape as ``returns0``.
        mu: labels, shape (B,).
    """
    strict = mu != 0.5
    if not strict.any():
        return 1.0
    correct = (returns1 > returns0) == (mu > 0.5)
    return float(np.mean(correct[..., strict]))



RATING_SHARPNESS = 100.0
"""Default k of the RbRL rating probability (see the module docstring). The paper tunes k per
task; this default is ours: with 5 equal classes it gives 0.96 to the class whose centre R~
sits on and 0.5 / 0.5 on a boundary."""


def choice_loss(returns: th.Tensor, chosen: th.Tensor) -> th.Tensor:
    """Cross-entropy of Luce's choice probabilities softmax(R) against the chosen segments.

    loss = mean_b [ -R_{b, c_b} + log sum_j exp R_{b, j} ]

    Args:
        returns: predicted returns of the k segments shown, shape (..., B, k).
        chosen: index of the chosen segment of each query, shape (B,), int64 in [0, k).

    Returns:
        Scalar loss averaged over B (and summed over leading axes, e.g. members).
    """
    logp = F.log_softmax(returns, dim=-1)
    idx = chosen.reshape(-1, 1).expand(*logp.shape[:-1], 1)
    return (-logp.gather(-1, idx).squeeze(-1)).mean(dim=-1).sum()


def plackett_luce_loss(returns: th.Tensor, order: th.Tensor, n_ranked: th.Tensor | None = None
                       ) -> th.Tensor:
    """Negative log Plackett-Luce likelihood of (possibly partial, top-m) rankings.

    With g_i = R_{pi_i} the returns in ranked order,
    loss_b = sum_{i < min(m_b, k - 1)} [ log sum_{j >= i} exp g_j - g_i ]: the best segment is
    chosen among all k, the second among the other k - 1, and so on (a top-m ranking stops
    after m choices; the unranked segments stay in every denominator).

    Args:
        returns: predicted returns of the k segments, shape (..., B, k).
        order: segment indices from best to worst, a permutation of range(k) per row, shape
            (B, k), int64 (for a top-m ranking, the unranked ones follow in any order).
        n_ranked: m, how many leading entries of ``order`` the teacher stated, shape (B,)
            (None: all; m >= k - 1 is a full ranking).

    Returns:
        Scalar loss averaged over B (and summed over leading axes).
    """
    k = returns.shape[-1]
    g = returns.gather(-1, order.expand(*returns.shape[:-2], *order.shape))
    tail = th.logcumsumexp(g.flip(-1), dim=-1).flip(-1)  # log sum_{j >= i} exp g_j
    m = th.full(order.shape[:1], k - 1, device=order.device) if n_ranked is None else (
        n_ranked.clamp(max=k - 1))
    mask = th.arange(k, device=order.device)[None, :] < m[:, None]
    return ((tail - g) * mask).sum(dim=-1).mean(dim=-1).sum()


def rating_boundaries(norm_returns: th.Tensor, ratings: th.Tensor, n_classes: int) -> th.Tensor:
    """RbRL's class boundaries on normalized returns, from the share of each rating.

    Sorted ascending, the lowest c_0 normalized returns fall into class 0, the next c_1 into
    class 1, ... (c_i: how many segments the teacher rated i); boundary b_i lies midway between
    the last return of class i - 1 and the first of class i (0 when no segment is rated below
    i, 1 when none is rated i or above); b_0 = 0 and b_n = 1.

    Args:
        norm_returns: normalized predicted returns R~ in [0, 1], shape (..., B).
        ratings: classes, shape (B,), int64 in [0, n_classes).
        n_classes: n >= 2.

    Returns:
        Boundaries, shape (..., n + 1), non-decreasing, without gradient.
    """
    with th.no_grad():
        x = norm_returns.sort(dim=-1).values
        B = x.shape[-1]
        below = th.cumsum(th.bincount(ratings, minlength=n_classes), 0)[:-1]  # (n - 1,)
        lo = x[..., (below - 1).clamp(0, B - 1)]
        hi = x[..., below.clamp(0, B - 1)]
        mid = th.where(below == 0, th.zeros_like(lo),
                       th.where(below >= B, th.ones_like(lo), (lo + hi) / 2))
        zero = th.zeros_like(x[..., :1])
        return th.cat([zero, mid, zero + 1], dim=-1)


def _normalize(returns: th.Tensor) -> th.Tensor:
    """Min-max normalize over the last axis (RbRL's R~); a constant row maps to 0."""
    lo = returns.min(dim=-1, keepdim=True).values
    hi = returns.max(dim=-1, keepdim=True).values
    return (returns - lo) / (hi - lo).clamp_min(1e-8)


def _rating_logits(norm: th.Tensor, boundaries: th.Tensor, sharpness: float) -> th.Tensor:
    """-k (R~ - b_i)(R~ - b_{i+1}), shape (..., B, n), from R~ (..., B), b (..., n + 1)."""
    x = norm.unsqueeze(-1)
    return -sharpness * (x - boundaries[..., None, :-1]) * (x - boundaries[..., None, 1:])


def rating_loss(returns: th.Tensor, ratings: th.Tensor, n_classes: int,
                sharpness: float = RATING_SHARPNESS, boundaries: th.Tensor | None = None
                ) -> th.Tensor:
    """RbRL's multi-class cross-entropy of ratings (see the module docstring).

    Args:
        returns: predicted returns of the rated segments, shape (..., B); normalized over B.
        ratings: classes, shape (B,), int64 in [0, n_classes) (0 the lowest rating).
        n_classes: n >= 2.
        sharpness: k > 0.
        boundaries: b, shape (..., n + 1); None computes :func:`rating_boundaries`.

    Returns:
        Scalar loss averaged over B (and summed over leading axes).
    """
    norm = _normalize(returns)
    if boundaries is None:
        boundaries = rating_boundaries(norm, ratings, n_classes)
    logp = F.log_softmax(_rating_logits(norm, boundaries, sharpness), dim=-1)
    idx = ratings.reshape(-1, 1).expand(*logp.shape[:-1], 1)
    return (-logp.gather(-1, idx).squeeze(-1)).mean(dim=-1).sum()


def rating_probs(returns: np.ndarray, labelled_returns: np.ndarray, labelled_ratings: np.ndarray,
                 n_classes: int, sharpness: float = RATING_SHARPNESS) -> np.ndarray:
    """Per-member RbRL rating distributions of new segments (for query selection).

    Returns are normalized over the labelled and new segments together; the boundaries come
    from the labelled ones (:func:`rating_boundaries`); with no labelled rating they are equal
    widths.

    Args:
        returns: predicted returns of the candidates, shape (M, N).
        labelled_returns: predicted returns of the rated segments, shape (M, L), L >= 0.
        labelled_ratings: their classes, shape (L,).
        n_classes: n >= 2.
        sharpness: k.

    Returns:
        Q, shape (M, N, n), rows summing to 1.
    """
    r = th.as_tensor(np.concatenate([labelled_returns, returns], axis=1), dtype=th.float64)
    norm = _normalize(r)
    L = labelled_returns.shape[1]
    if L:
        b = rating_boundaries(norm[:, :L], th.as_tensor(labelled_ratings, dtype=th.int64),
                              n_classes)
    else:
        b = th.linspace(0, 1, n_classes + 1, dtype=th.float64).expand(r.shape[0], -1)
    return th.softmax(_rating_logits(norm[:, L:], b, sharpness), dim=-1).numpy()


@dataclass(frozen=True)
class SegmentFeedback:
    """Answers of one feedback kind, as arrays, for :meth:`RewardEnsemble.train_feedback`.

    Args:
        kind: one of :data:`FEEDBACK_KINDS`.
        segments: the segments each answer is about, shape (N, S, T, D): S = 2 (comparison),
            1 (rating) or k (choice, ranking).
        labels: comparison: mu, shape (N,), in {0, 0.5, 1}; rating: class, shape (N,), ints in
            [0, n_classes); choice: chosen index, shape (N,), in [0, k); ranking: order from
            best to worst, shape (N, k), a permutation of range(k) per row.
        n_ranked: ranking only: how many leading entries of each order were stated, shape (N,)
            (None: all).
        n_classes: rating only: n >= 2.
        sharpness: rating only: RbRL's k.

    Raises:
        ValueError: for an unknown kind or labels that do not fit the segments.
    """

    kind: str
    segments: np.ndarray
    labels: np.ndarray
    n_ranked: np.ndarray | None = None
    n_classes: int = 0
    sharpness: float = RATING_SHARPNESS

    def __post_init__(self) -> None:
        if self.kind not in FEEDBACK_KINDS:
            raise ValueError(f"kind must be one of {FEEDBACK_KINDS}, got {self.kind!r}")
        seg = np.asarray(self.segments, dtype=np.float32)
        if seg.ndim != 4 or seg.shape[0] == 0:
            raise ValueError(f"segments must have shape (N, S, T, D) with N >= 1, got {seg.shape}")
        n, S = seg.shape[:2]
        want_S = {"comparison": 2, "rating": 1}.get(self.kind)
        if want_S is not None and S != want_S:
            raise ValueError(f"{self.kind} segments must have S = {want_S}, got shape {seg.shape}")
        labels = np.asarray(self.labels)
        shape = (n, S) if self.kind == "ranking" else (n,)
        if labels.shape != shape:
            raise ValueError(f"{self.kind} labels must have shape {shape}, got {labels.shape}")
        if self.kind == "comparison" and not np.isin(labels, (0.0, 0.5, 1.0)).all():
            raise ValueError(f"comparison labels must be 0.0, 0.5 or 1.0, got {np.unique(labels)}")
        if self.kind == "rating" and (self.n_classes < 2 or labels.min() < 0
                                      or labels.max() >= self.n_classes):
            raise ValueError(f"ratings must be classes in [0, n_classes) with n_classes >= 2, "
                             f"got n_classes={self.n_classes}, labels {np.unique(labels)}")
        if self.kind == "choice" and (labels.min() < 0 or labels.max() >= S):
            raise ValueError(f"choices must be indices in [0, {S}), got {np.unique(labels)}")
        if self.kind == "ranking" and not (np.sort(labels, axis=1) == np.arange(S)).all():
            raise ValueError(f"each ranking must be a permutation of range({S})")
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "labels", labels)

    def __len__(self) -> int:
        return int(self.segments.shape[0])


FEEDBACK_LOSSES: dict[str, str] = {
    "comparison": "Bradley-Terry (bradley_terry_loss)",
    "rating": "RbRL multi-class cross-entropy (rating_loss)",
    "choice": "Luce choice over k (choice_loss)",
    "ranking": "Plackett-Luce (plackett_luce_loss)",
}
"""The likelihood each kind is trained with."""


def _feedback_terms(fb: SegmentFeedback, returns: th.Tensor, labels: th.Tensor,
                    n_ranked: th.Tensor | None) -> tuple[th.Tensor, float, float]:
    """(loss, pairs ordered right, implied pairs) of one minibatch; returns (b, S)."""
    with th.no_grad():
        r = returns.detach()
        if fb.kind == "comparison":
            strict = labels != 0.5
            good = float((((r[:, 1] > r[:, 0]) == (labels > 0.5)) & strict).sum())
            total = float(strict.sum())
        elif fb.kind == "rating":
            higher = labels[:, None] > labels[None, :]
            good = float(((r[:, 0][:, None] > r[:, 0][None, :]) & higher).sum())
            total = float(higher.sum())
        elif fb.kind == "choice":
            best = r.gather(1, labels[:, None])
            good = float((best > r).sum())
            total = float(r.numel() - r.shape[0])
        else:
            g = r.gather(1, labels)
            k = g.shape[1]
            m = (th.full_like(labels[:, 0], k - 1) if n_ranked is None
                 else n_ranked.clamp(max=k - 1))
            later = th.triu(th.ones(k, k, dtype=th.bool, device=g.device), 1)[None]
            stated = (th.arange(k, device=g.device)[None, :] < m[:, None])[:, :, None] & later
            good = float(((g[:, :, None] > g[:, None, :]) & stated).sum())
            total = float(stated.sum())
    if fb.kind == "comparison":
        loss = bradley_terry_loss(returns[:, 0], returns[:, 1], labels)
    elif fb.kind == "rating":
        loss = rating_loss(returns[:, 0], labels, fb.n_classes, fb.sharpness)
    elif fb.kind == "choice":
        loss = choice_loss(returns, labels)
    else:
        loss = plackett_luce_loss(returns, labels, n_ranked)
    return loss, good, total


SMALL_BATCH = 64
"""Inputs of at most this many rows are predicted in one stacked pass over all members."""

Precision = Literal["auto", "float32", "bfloat16"]
"""The type of a ``precision`` argument."""

PRECISIONS: tuple[str, ...] = get_args(Precision)
"""Accepted ``precision`` values of :class:`RewardEnsemble`."""

ExtraLoss = Callable[[th.Tensor, th.Tensor, th.Tensor], th.Tensor]
"""A term added to one member's minibatch loss in :meth:`RewardEnsemble.train`.

Called as ``extra_loss(index, rewards0, rewards1)`` with the minibatch's pair indices into the
training set, shape (B,), and that member's per-step rewards of the first and second segments,
shape (B, T) each (float32, with gradients); returns a scalar tensor.
"""


def _has_fast_bfloat16(device: th.device) -> bool:
    """Whether bfloat16 matrix products run faster than float32 here (AMX CPUs, recent GPUs)."""
    if device.type == "cuda":  # native bfloat16 tensor cores from Ampere (compute 8.x) on
        return th.cuda.is_available() and th.cuda.get_device_capability(device)[0] >= 8
    if device.type == "cpu":
        is_amx = getattr(th.cpu, "_is_amx_tile_supported", None)
        try:
            return bool(is_amx()) if is_amx is not None else False
        except RuntimeError:
            return False
    return False


def resolve_precision(precision: str, device: th.device) -> Literal["float32", "bfloat16"]:
    """Turn a ``precision`` argument into the one used on ``device`` ("auto" decides).

    bfloat16 is used only where a bfloat16-autocast layer's forward and backward pass work here
    (probed once, :func:`agents.common.cpu_kernels.bfloat16_autocast_error`): "auto" then
    takes float32 silently, an explicit "bfloat16" with a warning that names the reason.

    Raises:
        ValueError: for a value outside :data:`PRECISIONS`.
    """
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision == "float32":
        return "float32"
    if precision == "auto" and not _has_fast_bfloat16(device):
        return "float32"
    error = bfloat16_autocast_error(device.type) if device.type in ("cpu", "cuda") else None
    if error is not None:
        if precision == "bfloat16":
            warnings.warn(f"reward precision 'bfloat16' fails on this {device.type} ({error}); "
                          "reward training runs in float32", stacklevel=3)
        return "float32"
    return "bfloat16"


StopReason = Literal["target", "validation", "max_epochs", "max_minibatches", ""]
"""Why a fit stopped (:attr:`TrainResult.stopped`); "" for a result not made by a fit."""

MIN_VALIDATION_ANSWERS = 20
"""Fewest held-out answers (of one answer set) a validation split of :meth:`RewardEnsemble.train`
and :meth:`~RewardEnsemble.train_feedback` makes: where round(validation_fraction N) is fewer,
all N answers are trained on (no split, :attr:`TrainResult.n_validation` 0); at a fraction of
0.2 a split needs N >= 100. Measured on Pendulum-v1's ladder pool (oracle teacher, fits to 0.97
training accuracy): validation losses over 2 to 6 answers stopped fits at noise (held-out
Spearman of a 10-answer choice fit 0.00 against 0.84 without a split, of a 30-answer rating fit
0.15 against 0.68); from about 20 held-out answers the stopped fits score as the fits without a
split do, or close."""


@dataclass(frozen=True)
class TrainResult:
    """Outcome of :meth:`RewardEnsemble.train` and :meth:`RewardEnsemble.train_feedback`.

    The fields after ``minibatches`` have defaults, so ``TrainResult(epochs, loss, accuracy)``
    (a result put together by hand, e.g. MOSAIC's over its objectives) stays valid.
    """

    epochs: int
    """Epochs run (<= max_epochs)."""
    loss: float
    """Mean training loss per member (Bradley-Terry for :meth:`~RewardEnsemble.train`; the
    kinds' losses summed for :meth:`~RewardEnsemble.train_feedback`) over the epoch whose
    weights are returned: the last one without a validation split, ``best_epoch`` with one."""
    accuracy: float
    """Training accuracy over that epoch (the training part only), averaged over members
    (strict labels only)."""
    minibatches: int = 0
    """Optimizer steps taken in all (minibatches, each over all members)."""
    val_accuracy: float = float("nan")
    """Accuracy of the returned weights on the validation answers (the same orders as
    ``accuracy``); NaN without a split."""
    val_loss: float = float("nan")
    """Loss per member of the returned weights on the validation answers, each kind's
    likelihood over all its validation answers at once (float32 predictions,
    :meth:`RewardEnsemble.segment_returns`); NaN without a split."""
    stopped: StopReason = ""
    """Why training stopped: "target" (training accuracy exceeded ``target_accuracy``),
    "validation" (the validation loss had not improved for ``patience`` epochs: converged),
    "max_epochs" or "max_minibatches" (a hard cap ended it: possibly not converged). When
    several hold after the same epoch the first of this list is given. "" for a result made
    by hand."""
    best_epoch: int = 0
    """The epoch whose weights are returned (the lowest validation loss; ``epochs`` without a
    split)."""
    n_validation: int = 0
    """Answers held out for validation, all kinds together; 0 without a split (a
    ``validation_fraction`` of 0, or too few answers for :data:`MIN_VALIDATION_ANSWERS`
    held-out ones)."""
    validation_index: tuple[tuple[int, ...], ...] = ()
    """The held-out answers: per answer set (:meth:`~RewardEnsemble.train`: one;
    :meth:`~RewardEnsemble.train_feedback`: one per entry of ``feedback``) their indices into
    it, ascending (empty where that set was not split); () without a split."""


def _validation_split(rng: np.random.Generator, n: int, fraction: float
                      ) -> tuple[np.ndarray, np.ndarray] | None:
    """(training, validation) indices of n answers, each ascending, or None for no split.

    No split (and no draw from ``rng``) for ``fraction`` 0 or round(fraction n) <
    MIN_VALIDATION_ANSWERS; else one permutation from ``rng``: its first round(fraction n)
    entries, at most n - 1, are the validation part.
    """
    n_val = int(round(fraction * n))
    if fraction <= 0.0 or n_val < MIN_VALIDATION_ANSWERS:
        return None
    n_val = min(n - 1, n_val)
    perm = rng.permutation(n)
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])


def _check_stopping(validation_fraction: float, patience: int) -> None:
    """Raise ValueError for a ``validation_fraction`` outside [0, 1) or ``patience`` < 1."""
    if not 0.0 <= validation_fraction < 1.0:
        raise ValueError(f"validation_fraction must be in [0, 1), got {validation_fraction}")
    if patience < 1:
        raise ValueError(f"patience must be >= 1 epoch, got {patience}")


class _BestEpoch:
    """Early stopping on the validation loss: the best epoch, its weights, the epochs since."""

    def __init__(self, patience: int) -> None:
        self.patience = patience
        self.loss = float("inf")
        self.state: dict[str, th.Tensor] | None = None
        self.fields: dict[str, Any] = {}
        self.since = 0

    def update(self, members: nn.Module, criterion: float, **fields: Any) -> None:
        """Record an epoch and its validation loss ``criterion``.

        Where it is the lowest so far, a copy of the members' weights and the epoch's
        ``fields`` (returned by :meth:`restore`) are kept.
        """
        if criterion < self.loss:
            self.loss, self.since, self.fields = criterion, 0, fields
            self.state = {k: v.detach().clone() for k, v in members.state_dict().items()}
        else:
            self.since += 1

    @property
    def exhausted(self) -> bool:
        """Whether ``patience`` epochs have passed without improvement."""
        return self.since >= self.patience

    def restore(self, members: nn.Module) -> dict[str, Any]:
        """Load the best epoch's weights into ``members``; returns its recorded fields."""
        if self.state is not None:
            members.load_state_dict(self.state)
        return self.fields


def _stop_reason(accuracy: float, target: float, best: _BestEpoch | None, steps: int,
                 max_minibatches: int | None) -> StopReason | None:
    """Why training stops after this epoch, or None to go on.

    The first that holds of: training accuracy above ``target``, ``patience`` epochs without
    a lower validation loss, ``max_minibatches`` steps taken.
    """
    if accuracy > target:
        return "target"
    if best is not None and best.exhausted:
        return "validation"
    if max_minibatches is not None and steps >= max_minibatches:
        return "max_minibatches"
    return None


class LeadingColumns(nn.Module):
    """Keeps the first ``n`` entries of the last axis: (..., D) -> (..., n); no parameters."""

    def __init__(self, n: int):
        super().__init__()
        self.n = int(n)

    def forward(self, x: th.Tensor) -> th.Tensor:
        """(..., D) -> (..., n): the leading ``n`` columns."""
        return x[..., : self.n]

    def extra_repr(self) -> str:
        """What ``print(module)`` shows: ``n``."""
        return f"n={self.n}"


class RewardEnsemble:
    """Ensemble of reward MLPs trained on segment preferences.

    Args:
        input_dim: width D of an input row (e.g. obs_dim + act_dim).
        n_members: ensemble size M (default 3).
        hidden_sizes: hidden layer widths (default three layers of 256).
        activation: activation module class of the hidden layers (default LeakyReLU).
        output_tanh: squash each member's output into (-1, 1) with tanh (default True).
        lr: Adam learning rate (default 3e-4), one optimizer over all members.
        precision: arithmetic of the training passes. "float32"; "bfloat16" (autocast: the
            matrix products in bfloat16 with float32 accumulation, weights, optimizer state,
            segment sums and loss in float32); "auto" (default) takes bfloat16 where the
            hardware has fast bfloat16 products (CPUs with AMX, CUDA GPUs that support it) and
            float32 elsewhere. Predictions (relabelling, query scores) are always float32.
        device: torch device.
        seed: seeds the members' initial weights and the minibatch shuffling; None for torch's
            and numpy's global state.
        input_columns: read only the first ``input_columns`` entries of each row (rows still
            have width ``input_dim``); e.g. ``obs_dim`` for a reward of the observation alone
            when rows are (observation, action). None (default) reads the whole row.

    Raises:
        ValueError: for a non-positive ``input_dim`` or ``n_members``, or ``input_columns``
            outside 1..input_dim.
    """

    def __init__(
        self,
        input_dim: int,
        n_members: int = 3,
        hidden_sizes: Sequence[int] = (256, 256, 256),
        activation: type[nn.Module] = nn.LeakyReLU,
        output_tanh: bool = True,
        lr: float = 3e-4,
        precision: Precision = "auto",
        device: th.device | str = "cpu",
        seed: int | None = None,
        input_columns: int | None = None,
    ):
        if int(input_dim) < 1:
            raise ValueError(f"input_dim must be >= 1, got {input_dim}")
        if input_columns is not None and not 1 <= int(input_columns) <= int(input_dim):
            raise ValueError(f"input_columns must be None or in 1..input_dim={input_dim}, got "
                             f"{input_columns}")
        if int(n_members) < 1:
            raise ValueError(f"n_members must be >= 1, got {n_members}")
        if lr <= 0:
            raise ValueError(f"lr must be > 0, got {lr}")
        self.input_dim = int(input_dim)
        """Width D of an input row."""
        self.input_columns = None if input_columns is None else int(input_columns)
        """How many leading entries of a row the members read (None: all D)."""
        self.n_members = int(n_members)
        """Ensemble size M."""
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        """Hidden layer widths."""
        self.activation = activation
        """Hidden activation class."""
        self.output_tanh = bool(output_tanh)
        """Whether outputs are squashed into (-1, 1)."""
        self.lr = float(lr)
        """Adam learning rate."""
        self.device = th.device(device)
        """Torch device."""
        self.precision = precision
        """The ``precision`` argument ("auto", "float32" or "bfloat16")."""
        self.train_dtype = resolve_precision(precision, self.device)
        """Arithmetic the training passes use here: "float32" or "bfloat16"."""
        gen = None if seed is None else th.Generator().manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        """Shuffles minibatches."""
        members = []
        read = self.input_dim if self.input_columns is None else self.input_columns
        for _ in range(self.n_members):
            net = nn.Sequential(
                *([] if self.input_columns is None else [LeadingColumns(read)]),
                *create_mlp(
                    read,
                    1,
                    list(self.hidden_sizes),
                    activation,
                    squash_output=output_tanh,
                )
            )
            if gen is not None:
                with th.no_grad():
                    for module in net.modules():
                        if isinstance(module, nn.Linear):
                            bound = 1.0 / np.sqrt(module.in_features)
                            module.weight.uniform_(-bound, bound, generator=gen)
                            module.bias.uniform_(-bound, bound, generator=gen)
            members.append(net)
        self.members = nn.ModuleList(members).to(self.device)
        """The M reward networks, each (..., D) -> (..., 1)."""
        self.optimizer = th.optim.Adam(self.members.parameters(), lr=self.lr)
        """Adam over all members' parameters."""
        self._stack_key: tuple[tuple[int, int, int], ...] | None = None
        self._param_owners: tuple[tuple[nn.Module, ...], list[nn.Module]] | None = None
        self._stack: list[tuple[th.Tensor, th.Tensor] | nn.Module] | None = None

    # ------------------------------------------------------------------------------ predicting
    def forward(self, x: th.Tensor) -> th.Tensor:
        """Per-member rewards of input rows, with gradients.

        Args:
            x: shape (..., D).

        Returns:
            Rewards, shape (M, ...).
        """
        return th.stack([m(x).squeeze(-1) for m in self.members])

    def _check_rows(self, x: np.ndarray, name: str = "x") -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        if x.ndim < 1 or x.shape[-1] != self.input_dim:
            raise ValueError(
                f"{name} must have shape (..., {self.input_dim}) (input_dim), got shape {x.shape}"
            )
        return x

    def predict(
        self, x: np.ndarray, *, members: bool = False, chunk_size: int = 65536
    ) -> np.ndarray:
        """Predicted reward of input rows, without gradients, in chunks.

        Args:
            x: shape (N, D) (or (..., D)).
            members: return every member's prediction instead of the mean.
            chunk_size: rows per forward pass.

        Returns:
            Shape (N,) (mean over members) or (M, N) with ``members=True``; float32.
        """
        x = self._check_rows(x)
        lead = x.shape[:-1]
        flat = x.reshape(-1, self.input_dim)
        if flat.shape[0] <= SMALL_BATCH:
            out = self._predict_small(flat)
        else:
            out = np.empty((self.n_members, flat.shape[0]), dtype=np.float32)
            with th.no_grad():
                for start in range(0, flat.shape[0], chunk_size):
                    rows = th.as_tensor(flat[start : start + chunk_size], device=self.device)
                    out[:, start : start + chunk_size] = self.forward(rows).cpu().numpy()
        out = out.reshape((self.n_members, *lead))
        return out if members else out.mean(axis=0)

    def _stacked_layers(self) -> list[tuple[th.Tensor, th.Tensor] | nn.Module] | None:
        """The members' layers stacked for one batched pass, rebuilt when a weight changed.

        (An optimizer that writes weights without bumping their version, such as fused Adam,
        would need :attr:`_stack_key` reset by hand; the ensemble's own Adam is not fused.)

        Linear layers become (weights (M, in, out), biases (M, 1, out)); parameter-free layers
        (activations) are shared. None when a member has another layer with parameters.
        """
        # the members, and storage and in-place version of every live parameter: catches
        # optimizer steps, load_state_dict (also with assign=True), ``p.data = ...``, copies
        # and replaced members
        nets = tuple(self.members)
        if self._param_owners is None or self._param_owners[0] != nets:
            owners = [mod for mod in self.members.modules() if mod._parameters]
            self._param_owners = (nets, owners)
        key = tuple(
            (id(q), q.data_ptr(), q._version)
            for mod in self._param_owners[1]
            for q in mod._parameters.values()
            if q is not None
        )
        if self._stack_key == key:
            return self._stack
        layers: list[tuple[th.Tensor, th.Tensor] | nn.Module] | None = []
        for parts in zip(*self.members, strict=True):
            if isinstance(parts[0], nn.Linear):
                weights = th.stack([lin.weight.detach().T for lin in parts]).contiguous()
                biases = th.stack([lin.bias.detach() for lin in parts])[:, None, :]
                layers.append((weights, biases.contiguous()))
            elif any(True for _ in parts[0].parameters()):
                layers = None
                break
            else:
                layers.append(parts[0])
        self._stack_key, self._stack = key, layers
        return layers

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        # never carry a cache into a copy
        state["_stack_key"], state["_stack"], state["_param_owners"] = None, None, None
        return state

    def _predict_small(self, rows: np.ndarray) -> np.ndarray:
        """Per-member rewards (M, N) of a few rows in one batched pass over all members.

        A new env step is one row, where calling each member's layers in turn costs more in
        per-call overhead than in arithmetic: this path is about 4x faster for it.
        """
        layers = self._stacked_layers()
        with th.inference_mode():
            h = th.as_tensor(rows, device=self.device)
            if layers is None:
                return self.forward(h).cpu().numpy()
            h = h.expand(self.n_members, -1, -1)
            for layer in layers:
                h = th.baddbmm(layer[1], h, layer[0]) if isinstance(layer, tuple) else layer(h)
            return h[..., 0].cpu().numpy()

    def segment_returns(self, segments: np.ndarray) -> np.ndarray:
        """Per-member predicted returns (sums over time) of segments.

        Args:
            segments: shape (B, T, D).

        Returns:
            Shape (M, B).
        """
        segments = self._check_rows(segments, "segments")
        if segments.ndim != 3:
            raise ValueError(f"segments must have shape (B, T, D), got shape {segments.shape}")
        return self.predict(segments, members=True).sum(axis=-1)

    def preference_probs(self, seg0: np.ndarray, seg1: np.ndarray) -> np.ndarray:
        """Per-member P(seg1 preferred) under Bradley-Terry.

        Args:
            seg0: shape (B, T, D).
            seg1: shape (B, T, D).

        Returns:
            Probabilities, shape (M, B).
        """
        r0, r1 = self.segment_returns(seg0), self.segment_returns(seg1)
        return 1.0 / (1.0 + np.exp(-(r1 - r0).astype(np.float64)))

    __call__ = predict

    # ------------------------------------------------------------------------------- training
    def _autocast(self) -> contextlib.AbstractContextManager[Any]:
        if self.train_dtype == "bfloat16":
            return th.autocast(self.device.type, dtype=th.bfloat16)
        return contextlib.nullcontext()

    def _step_rewards(self, net: nn.Module, rows: th.Tensor) -> th.Tensor:
        """One member's per-step rewards of segments (B, T, D) -> (B, T), float32."""
        with self._autocast():
            out = net(rows)
        return out.squeeze(-1).float()

    def train(
        self,
        seg0: np.ndarray,
        seg1: np.ndarray,
        mu: np.ndarray,
        *,
        batch_size: int = 128,
        max_epochs: int = 50,
        target_accuracy: float = 0.97,
        extra_loss: ExtraLoss | None = None,
        max_minibatches: int | None = None,
        validation_fraction: float = 0.0,
        patience: int = 10,
    ) -> TrainResult:
        """Fit the ensemble to labelled pairs with Adam on the Bradley-Terry loss.

        Each epoch passes once over the data; each member sees its own random permutation
        (as B-Pref does), and the losses of all members are summed before each step. Training
        stops after the first epoch whose accuracy exceeds ``target_accuracy``, after
        ``max_epochs``, or after ``max_minibatches`` steps in all (then the last epoch is cut
        short: its minibatches are a random draw from all pairs, and its loss and accuracy are
        over the pairs it saw); :attr:`TrainResult.stopped` says which.

        With ``validation_fraction`` > 0 and enough pairs that round(fraction N) >=
        :data:`MIN_VALIDATION_ANSWERS`, the pairs are split once, before training, by a
        permutation from the ensemble's rng (so the split is fixed by the seed): round(fraction
        N) of them (at most N - 1) are held out and never trained on. After every epoch the
        validation loss (the Bradley-Terry log-likelihood of all held-out pairs at once, per
        member) is computed; training also stops ("validation") once it has not fallen below
        its lowest value for ``patience`` epochs, and whatever stops it, the members' weights
        of the epoch with the lowest validation loss are restored (the optimizer's state stays
        at the last step). The log-likelihood, not the accuracy, is the criterion: it keeps
        improving while the orders are already right and is not a step function of a few
        pairs. ``max_epochs`` and ``max_minibatches`` stay hard caps. With fewer pairs there is
        no split (the rng is not drawn from: the fit is the one without
        ``validation_fraction``; :attr:`TrainResult.n_validation` is 0).

        Args:
            seg0: first segments, shape (N, T, D).
            seg1: second segments, shape (N, T, D).
            mu: labels, shape (N,), each 0.0, 0.5 or 1.0.
            batch_size: pairs per minibatch (default 128).
            max_epochs: most epochs (default 50, the PEBBLE scripts' ``reward_update`` for
                DeepMind Control; B-Pref's config file says 200, Meta-world runs use 10).
            target_accuracy: early-stopping accuracy (default 0.97).
            extra_loss: an :data:`ExtraLoss` term added to each member's minibatch loss (e.g.
                MOSAIC's highlights); the reported loss and accuracy leave it out. Its indices
                are into the N pairs passed in (training part only).
            max_minibatches: most optimizer steps in all, None for no bound (default). With a
                bound the cost of a call no longer grows with the number of pairs.
            validation_fraction: share of the pairs held out for validation, in [0, 1);
                0 (default) for none: training as before this option existed, bit for bit.
            patience: epochs without a lower validation loss before stopping (default 10);
                used only with a split.

        Returns:
            A :class:`TrainResult`.

        Raises:
            ValueError: for mismatched shapes, labels outside {0, 0.5, 1}, an empty set, a
                non-positive ``batch_size``, ``max_epochs``, ``max_minibatches`` or
                ``patience``, or a ``validation_fraction`` outside [0, 1).
        """
        seg0 = self._check_rows(seg0, "seg0")
        seg1 = self._check_rows(seg1, "seg1")
        mu = np.asarray(mu, dtype=np.float32)
        if seg0.ndim != 3 or seg0.shape != seg1.shape or mu.shape != seg0.shape[:1]:
            raise ValueError(
                f"seg0, seg1 and mu must have shapes (N, T, D), (N, T, D), (N,), got "
                f"{seg0.shape}, {seg1.shape}, {mu.shape}"
            )
        if seg0.shape[0] == 0:
            raise ValueError("cannot train on an empty preference set (N = 0)")
        if not np.isin(mu, (0.0, 0.5, 1.0)).all():
            raise ValueError(f"mu must hold only 0.0, 0.5 and 1.0, got {np.unique(mu)}")
        if batch_size < 1 or max_epochs < 1:
            raise ValueError(
                f"batch_size and max_epochs must be >= 1, got {batch_size} and {max_epochs}"
            )
        if max_minibatches is not None and max_minibatches < 1:
            raise ValueError(f"max_minibatches must be >= 1 or None, got {max_minibatches}")
        _check_stopping(validation_fraction, patience)
        split = _validation_split(self.rng, seg0.shape[0], validation_fraction)
        n = seg0.shape[0] if split is None else len(split[0])  # pairs trained on
        best = None if split is None else _BestEpoch(patience)
        t0 = th.as_tensor(seg0, device=self.device)
        t1 = th.as_tensor(seg1, device=self.device)
        tmu = th.as_tensor(mu, device=self.device)
        strict = tmu != 0.5
        result = TrainResult(0, float("nan"), 0.0)
        steps = 0
        stopped: StopReason = "max_epochs"
        self.members.train()
        for epoch in range(1, max_epochs + 1):
            perms = np.stack([self.rng.permutation(n) for _ in range(self.n_members)])
            if split is not None:
                perms = split[0][perms]  # positions in the training part -> pair indices
            loss_sum = np.zeros(self.n_members)
            correct = np.zeros(self.n_members)
            seen_strict = np.zeros(self.n_members)
            seen = 0
            for start in range(0, n, batch_size):
                if max_minibatches is not None and steps >= max_minibatches:
                    break
                idx = th.as_tensor(perms[:, start : start + batch_size], device=self.device)
                losses = []
                for m, net in enumerate(self.members):
                    steps0 = self._step_rewards(net, t0[idx[m]])
                    steps1 = self._step_rewards(net, t1[idx[m]])
                    r0, r1 = steps0.sum(-1), steps1.sum(-1)
                    target = tmu[idx[m]]
                    loss = bradley_terry_loss(r0, r1, target)
                    loss_sum[m] += loss.item() * len(target)
                    if extra_loss is not None:
                        loss = loss + extra_loss(idx[m], steps0, steps1)
                    losses.append(loss)
                    with th.no_grad():
                        good = ((r1 > r0) == (target > 0.5)) & strict[idx[m]]
                        correct[m] += float(good.sum())
                        seen_strict[m] += float(strict[idx[m]].sum())
                self.optimizer.zero_grad()
                th.stack(losses).sum().backward()
                self.optimizer.step()
                seen += idx.shape[1]
                steps += 1
            if seen == 0:
                stopped = "max_minibatches"
                break
            has_strict = seen_strict > 0
            accuracy = (
                float(np.mean(correct[has_strict] / seen_strict[has_strict]))
                if has_strict.any() else 1.0
            )
            result = TrainResult(epoch, float(loss_sum.mean() / seen), accuracy, steps)
            if best is not None and split is not None:
                val = split[1]
                r0v, r1v = self.segment_returns(seg0[val]), self.segment_returns(seg1[val])
                val_loss = float(bradley_terry_loss(th.as_tensor(r0v), th.as_tensor(r1v),
                                                    th.as_tensor(mu[val]))) / self.n_members
                best.update(self.members, val_loss, epoch=epoch, loss=result.loss,
                            accuracy=accuracy, val_loss=val_loss,
                            val_accuracy=preference_accuracy(r0v, r1v, mu[val]))
            reason = _stop_reason(accuracy, target_accuracy, best, steps, max_minibatches)
            if reason is not None:
                stopped = reason
                break
        self.members.eval()
        if best is None or split is None:
            return TrainResult(result.epochs, result.loss, result.accuracy, steps,
                               stopped=stopped, best_epoch=result.epochs)
        kept = best.restore(self.members)
        return TrainResult(result.epochs, kept["loss"], kept["accuracy"], steps,
                           val_accuracy=kept["val_accuracy"], val_loss=kept["val_loss"],
                           stopped=stopped, best_epoch=kept["epoch"],
                           n_validation=len(split[1]),
                           validation_index=(tuple(int(i) for i in split[1]),))

    def train_feedback(
        self,
        feedback: Sequence[SegmentFeedback],
        *,
        batch_size: int = 128,
        max_epochs: int = 50,
        target_accuracy: float = 0.97,
        max_minibatches: int | None = None,
        validation_fraction: float = 0.0,
        patience: int = 10,
    ) -> TrainResult:
        """Fit the ensemble to answers of several kinds at once (:class:`SegmentFeedback`).

        Each optimizer step sums, over members and kinds, one minibatch loss of every kind
        (its likelihood in :data:`FEEDBACK_LOSSES`); every member draws its own permutation of
        each kind's answers (as :meth:`train` does). An epoch passes once over the largest
        kind; smaller kinds are drawn again from a fresh permutation when used up (a kind
        with fewer than ``batch_size`` answers is a whole minibatch every step). Accuracy is
        the share of the orders the answers imply (chosen over each other shown, ranked
        over each later, higher rating over lower within a minibatch, strict comparisons)
        that the predicted returns get right; early stopping and ``max_minibatches`` work as
        in :meth:`train`. Comparisons alone give the same steps as :meth:`train` only in
        distribution (other random draws); PEBBLE keeps :meth:`train` for them.

        A validation split works as in :meth:`train`, per answer set: each set large enough
        for :data:`MIN_VALIDATION_ANSWERS` held-out answers is split by its own permutation
        from the ensemble's rng (in the order of ``feedback``), smaller sets are trained on
        whole and not validated; with no set split there is no split at all (and no draw). The
        validation loss is the sum over the validated sets of each kind's likelihood over
        all its held-out answers at once (ratings: normalized and bounded over the held-out
        ratings of the set), per member; the validation accuracy counts the same orders as
        the training accuracy (ratings: pairs among the held-out ratings).

        Args:
            feedback: one :class:`SegmentFeedback` per kind (at least one answer in all).
            batch_size: answers of each kind per minibatch.
            max_epochs: most epochs.
            target_accuracy: early-stopping accuracy.
            max_minibatches: most optimizer steps in all, None for no bound.
            validation_fraction: share of each set's answers held out, in [0, 1); 0
                (default): no split, training as before this option existed, bit for bit.
            patience: epochs without a lower validation loss before stopping (default 10).

        Returns:
            A :class:`TrainResult` (loss: summed kinds' losses per member over the epoch
            whose weights are returned, averaged over its minibatches).

        Raises:
            ValueError: for no answers, segments of another width or length, a non-positive
                setting, or a ``validation_fraction`` outside [0, 1).
        """
        sets = [fb for fb in feedback if len(fb)]
        if not sets:
            raise ValueError("cannot train on no feedback (every SegmentFeedback is empty)")
        if batch_size < 1 or max_epochs < 1:
            raise ValueError(
                f"batch_size and max_epochs must be >= 1, got {batch_size} and {max_epochs}"
            )
        if max_minibatches is not None and max_minibatches < 1:
            raise ValueError(f"max_minibatches must be >= 1 or None, got {max_minibatches}")
        _check_stopping(validation_fraction, patience)
        T = sets[0].segments.shape[2]
        for fb in sets:
            self._check_rows(fb.segments, f"{fb.kind} segments")
            if fb.segments.shape[2] != T:
                raise ValueError(f"all segments must have length T = {T}, got "
                                 f"{fb.segments.shape[2]} for {fb.kind}")
        dev = self.device
        data = []
        for fb in sets:
            dtype = th.float32 if fb.kind == "comparison" else th.int64
            data.append((fb, th.as_tensor(fb.segments, device=dev),
                         th.as_tensor(fb.labels, dtype=dtype, device=dev),
                         None if fb.n_ranked is None else th.as_tensor(
                             fb.n_ranked, dtype=th.int64, device=dev)))
        splits = [_validation_split(self.rng, len(fb), validation_fraction) for fb in sets]
        validated = any(s is not None for s in splits)
        sizes = [len(fb) if s is None else len(s[0]) for fb, s in zip(sets, splits, strict=True)]
        per_step = [min(batch_size, size) for size in sizes]
        n_steps = max(-(-size // b) for size, b in zip(sizes, per_step, strict=True))
        best = _BestEpoch(patience) if validated else None
        result = TrainResult(0, float("nan"), 0.0)
        steps = 0
        stopped: StopReason = "max_epochs"
        self.members.train()
        for epoch in range(1, max_epochs + 1):
            orders = []
            for size, b, split in zip(sizes, per_step, splits, strict=True):
                reps = -(-(n_steps * b) // size)
                order = np.stack([np.concatenate([self.rng.permutation(size)
                                                  for _ in range(reps)])
                                  for _ in range(self.n_members)])
                orders.append(order if split is None else split[0][order])
            loss_sum, good, total, done = 0.0, 0.0, 0.0, 0
            for step in range(n_steps):
                if max_minibatches is not None and steps >= max_minibatches:
                    break
                losses = []
                for m, net in enumerate(self.members):
                    for (fb, segs, labels, ranked), order, b in zip(data, orders, per_step,
                                                                     strict=True):
                        idx = th.as_tensor(order[m, step * b:(step + 1) * b], device=dev)
                        returns = self._step_rewards(net, segs[idx]).sum(-1)  # (b, S)
                        loss, g, t = _feedback_terms(fb, returns, labels[idx],
                                                     None if ranked is None else ranked[idx])
                        losses.append(loss)
                        loss_sum += loss.item()
                        good, total = good + g, total + t
                self.optimizer.zero_grad()
                th.stack(losses).sum().backward()
                self.optimizer.step()
                steps += 1
                done += 1
            if done == 0:
                stopped = "max_minibatches"
                break
            accuracy = good / total if total else 1.0
            result = TrainResult(epoch, loss_sum / (done * self.n_members), accuracy, steps)
            if best is not None:
                val_loss, val_acc = self._validation_terms(data, splits)
                best.update(self.members, val_loss, epoch=epoch, loss=result.loss,
                            accuracy=accuracy, val_loss=val_loss, val_accuracy=val_acc)
            reason = _stop_reason(accuracy, target_accuracy, best, steps, max_minibatches)
            if reason is not None:
                stopped = reason
                break
        self.members.eval()
        if best is None:
            return TrainResult(result.epochs, result.loss, result.accuracy, steps,
                               stopped=stopped, best_epoch=result.epochs)
        kept = best.restore(self.members)
        held = iter(() if s is None else tuple(int(i) for i in s[1]) for s in splits)
        return TrainResult(result.epochs, kept["loss"], kept["accuracy"], steps,
                           val_accuracy=kept["val_accuracy"], val_loss=kept["val_loss"],
                           stopped=stopped, best_epoch=kept["epoch"],
                           n_validation=sum(len(s[1]) for s in splits if s is not None),
                           validation_index=tuple(next(held) if len(fb) else ()
                                                  for fb in feedback))

    def _validation_terms(self, data: list[tuple[SegmentFeedback, th.Tensor, th.Tensor,
                                                 th.Tensor | None]],
                          splits: list[tuple[np.ndarray, np.ndarray] | None]
                          ) -> tuple[float, float]:
        """(loss per member, accuracy) of the held-out answers of every split set.

        Predictions in float32 (:meth:`segment_returns`), without gradients.
        """
        loss, good, total = 0.0, 0.0, 0.0
        for (fb, _, labels, ranked), split in zip(data, splits, strict=True):
            if split is None:
                continue
            val = split[1]
            segs = fb.segments[val]  # (B, S, T, D)
            B, S = segs.shape[:2]
            returns = self.segment_returns(segs.reshape(B * S, *segs.shape[2:]))
            returns_t = th.as_tensor(returns.reshape(self.n_members, B, S), device=labels.device)
            tval = th.as_tensor(val, device=labels.device)
            for m in range(self.n_members):
                term, g, t = _feedback_terms(fb, returns_t[m], labels[tval],
                                             None if ranked is None else ranked[tval])
                loss, good, total = loss + float(term), good + g, total + t
        return loss / self.n_members, good / total if total else 1.0

    # --------------------------------------------------------------------------- persistence
    def config(self) -> dict[str, Any]:
        """Constructor arguments that rebuild an ensemble of the same shape."""
        return {
            "input_dim": self.input_dim,
            "n_members": self.n_members,
            "hidden_sizes": list(self.hidden_sizes),
            "activation": self.activation,
            "output_tanh": self.output_tanh,
            "lr": self.lr,
            "precision": self.precision,
            "input_columns": self.input_columns,
        }

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write configuration, weights and optimizer state to ``path`` (``torch.save``)."""
        th.save(
            {
                "config": self.config(),
                "members": self.members.state_dict(),
                "optimizer": self.optimizer.state_dict(),
                "rng": self.rng.bit_generator.state,
            },
            path,
        )

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], device: th.device | str = "cpu"
    ) -> RewardEnsemble:
        """Rebuild an ensemble written by :meth:`save`."""
        state = th.load(path, map_location=device, weights_only=False)
        model = cls(**state["config"], device=device)
        model.members.load_state_dict(state["members"])
        model.optimizer.load_state_dict(state["optimizer"])
        model.rng.bit_generator.state = state["rng"]
        model.members.eval()
        return model

    def __repr__(self) -> str:
        return (
            f"RewardEnsemble(input_dim={self.input_dim}, n_members={self.n_members}, "
            f"hidden_sizes={self.hidden_sizes}"
            + ("" if self.input_columns is None else f", input_columns={self.input_columns}")
            + ")"
        )


# ---------------------------------------------------------------------------------- relabelling
def replay_inputs(buffer: ReplayBuffer, start: int = 0, stop: int | None = None) -> np.ndarray:
    """Reward-model input rows (flattened observation, then action) of buffer slots.

    Args:
        buffer: an SB3 replay buffer with array observations.
        start: first slot (row of ``buffer.observations``).
        stop: one past the last slot; None for the filled size.

    Returns:
        Shape (stop - start, n_envs, obs_dim + act_dim), float32.
    """
    stop = buffer.size() if stop is None else stop
    obs = buffer.observations[start:stop]
    obs = obs.reshape(obs.shape[0], obs.shape[1], -1)
    act = buffer.actions[start:stop].reshape(obs.shape[0], obs.shape[1], -1)
    return np.concatenate([obs, act], axis=-1).astype(np.float32, copy=False)


def relabel_replay_buffer(
    buffer: ReplayBuffer,
    reward_fn: Callable[[np.ndarray], np.ndarray],
    *,
    chunk_size: int = 16384,
) -> int:
    """Overwrite every stored reward with ``reward_fn`` of its (observation, action) row.

    Args:
        buffer: an SB3 replay buffer with array observations.
        reward_fn: maps rows of shape (N, obs_dim + act_dim) to rewards of shape (N,), e.g.
            :meth:`RewardEnsemble.predict`.
        chunk_size: buffer slots per call of ``reward_fn``.

    Returns:
        The number of slots relabelled (times ``n_envs`` transitions each).
    """
    size = buffer.size()
    for start in range(0, size, chunk_size):
        stop = min(size, start + chunk_size)
        rows = replay_inputs(buffer, start, stop)
        rewards = np.asarray(reward_fn(rows.reshape(-1, rows.shape[-1])), dtype=np.float32)
        buffer.rewards[start:stop] = rewards.reshape(stop - start, -1)
    return size

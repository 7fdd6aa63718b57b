"""The likelihoods of segment feedback and the accuracy of predicted returns.

One loss per feedback kind (:data:`~agents.common.reward_models.FEEDBACK_LOSSES`), each of
predicted segment returns R (sums over the segment's steps) against the teacher's labels:
Bradley-Terry for a comparison, Luce's choice axiom for a best-of-k choice, Plackett-Luce for a
ranking and RbRL's multi-class cross-entropy for a rating; the formulas are in
:mod:`agents.common.reward_models`. Pure functions of tensors: leading axes (e.g. the ensemble's
members) are summed over.
"""

from __future__ import annotations

import numpy as np
import torch as th
from torch.nn import functional as F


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
"""Default k of the RbRL rating probability (see :mod:`agents.common.reward_models`). The paper
tunes k per task; this default is ours: with 5 equal classes it gives 0.96 to the class whose
centre R~ sits on and 0.5 / 0.5 on a boundary."""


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
    """RbRL's multi-class cross-entropy of ratings (see :mod:`agents.common.reward_models`).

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

"""Answers of one feedback kind as arrays, and the likelihood each kind is trained with."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch as th

from agents.common.kinds import FEEDBACK_KINDS
from agents.common.reward_models.losses import (
    RATING_SHARPNESS,
    bradley_terry_loss,
    choice_loss,
    plackett_luce_loss,
    rating_loss,
)

__all__ = ["FEEDBACK_LOSSES", "SegmentFeedback"]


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

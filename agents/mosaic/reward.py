"""MOSAIC's reward: one ensemble per objective, the weights Ω_w, and the highlight term."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from torch import nn

from agents.common.query_selection import disagreement_scores
from agents.common.reward_models import RewardEnsemble, TrainResult

__all__ = ["MultiObjectiveReward", "ObjectiveData", "highlight_loss", "highlight_mask",
           "search_highlights", "train_with_highlights"]


class _Optimizers:
    """The Adam optimizers of several ensembles behind one state_dict (for SB3's save)."""

    def __init__(self, optimizers: list[th.optim.Optimizer]) -> None:
        self.optimizers = optimizers

    def state_dict(self) -> dict[str, Any]:
        return {str(i): opt.state_dict() for i, opt in enumerate(self.optimizers)}

    def load_state_dict(self, state: dict[str, Any], strict: bool = True) -> None:
        for i, opt in enumerate(self.optimizers):
            opt.load_state_dict(state[str(i)])


class MultiObjectiveReward:
    """One :class:`~agents.common.reward_models.RewardEnsemble` per objective and the weights Ω_w.

    Args:
        input_dim: width D of an (s, a) row.
        n_objectives: k.
        weights: initial Ω_w, shape (k,), >= 0 (default uniform).
        seed: seed of ensemble i is ``seed + i`` (None: unseeded).
        **ensemble_kwargs: passed to every :class:`RewardEnsemble`.
    """

    def __init__(
        self,
        input_dim: int,
        n_objectives: int,
        weights: Sequence[float] | None = None,
        *,
        seed: int | None = None,
        **ensemble_kwargs: Any,
    ) -> None:
        if n_objectives < 1:
            raise ValueError(f"n_objectives must be >= 1, got {n_objectives}")
        self.ensembles = [
            RewardEnsemble(input_dim, seed=None if seed is None else seed + i, **ensemble_kwargs)
            for i in range(n_objectives)
        ]
        self.members = nn.ModuleList([e.members for e in self.ensembles])
        """All ensembles' networks (one state_dict for saving)."""
        self.optimizer = _Optimizers([e.optimizer for e in self.ensembles])
        """All ensembles' optimizers (one state_dict for saving)."""
        self.weights = np.full(n_objectives, 1.0 / n_objectives)
        if weights is not None:
            self.set_weights(weights)

    @property
    def n_objectives(self) -> int:
        """The number of objectives k."""
        return len(self.ensembles)

    def set_weights(self, weights: Sequence[float]) -> None:
        """Set Ω_w (shape (k,), finite, >= 0, not all 0); they are normalized to sum 1."""
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (self.n_objectives,) or not np.isfinite(w).all() or (w < 0).any():
            raise ValueError(
                f"weights must be {self.n_objectives} finite values >= 0, got {w.tolist()}"
            )
        if w.sum() <= 0:
            raise ValueError(f"weights must not all be 0, got {w.tolist()}")
        self.weights = w / w.sum()

    def objective_rewards(self, rows: np.ndarray) -> np.ndarray:
        """Per-objective predicted rewards (member means), shape (k, N) for rows (N, D)."""
        return np.stack([e.predict(rows) for e in self.ensembles])

    def predict(self, rows: np.ndarray) -> np.ndarray:
        """r_Ω of rows (N, D): Σ_i w_i r_i, shape (N,), float32."""
        return (self.weights @ self.objective_rewards(rows)).astype(np.float32)

    __call__ = predict

    def segment_variance(self, segs: np.ndarray, weights: Sequence[float] | None = None
                         ) -> np.ndarray:
        """The paper's weighted variance of each segment (Sec. IV-A), shape (B,).

        Var(σ) = Σ_i Ω_wi · (1/M) Σ_m (Σ_t r̂_i^m(s_t, a_t) − μ̄_i)², with r̂_i^m member m of
        objective i's ensemble, μ̄_i the members' mean of the segment return. The paper writes
        one sum over "estimators" and one mean μ̄ over all of them; the mean is taken per
        objective here, since the members of one objective estimate the same return and those
        of different objectives do not (their spread would count as disagreement otherwise).

        Args:
            segs: segments, shape (B, T, D).
            weights: Ω_w, shape (k,); None uses :attr:`weights`.
        """
        w = self.weights if weights is None else np.asarray(weights, dtype=float)
        score = np.zeros(segs.shape[0])
        for wi, e in zip(w, self.ensembles, strict=True):
            if wi > 0:
                returns = e.predict(segs, members=True).sum(-1)  # (M, B)
                score += wi * returns.var(axis=0)
        return score

    def literal_segment_variance(self, segs: np.ndarray,
                                 weights: Sequence[float] | None = None) -> np.ndarray:
        """The paper's formula read literally (Sec. IV-A), shape (B,).

        Var(σ) = Σ_i Ω_wi (Σ_t r̂_ψi(s_t, a_t) − μ̄)², μ̄ = (1/n) Σ_i Σ_t r̂_ψi(s_t, a_t), the sum
        over the n objective estimators ψ_i (each objective's member mean here) and μ̄ their
        mean. It measures how far the objectives' predicted returns are apart, which is large
        for a segment good on one objective and bad on another even when every model is
        certain, so it is not the default (:meth:`segment_variance` is: the spread of each
        objective's members, an uncertainty); ``query_sampling="literal_weighted_variance"``.

        Args:
            segs: segments, shape (B, T, D).
            weights: Ω_w, shape (k,); None uses :attr:`weights`.
        """
        w = self.weights if weights is None else np.asarray(weights, dtype=float)
        returns = np.stack([e.segment_returns(segs).mean(axis=0) for e in self.ensembles])
        return w @ np.square(returns - returns.mean(axis=0))  # (k, B) -> (B,)

    def weighted_variance(self, seg0: np.ndarray, seg1: np.ndarray,
                          weights: Sequence[float] | None = None,
                          literal: bool = False) -> np.ndarray:
        """Query score of pairs (B, T, D): the paper's segment variance, summed over the pair.

        ``segment_variance(seg0) + segment_variance(seg1)``, shape (B,): the paper scores one
        segment; a query shows two, and a pair is worth asking when either side is uncertain.
        ``literal=True`` sums :meth:`literal_segment_variance` instead.
        """
        score = self.literal_segment_variance if literal else self.segment_variance
        return score(seg0, weights) + score(seg1, weights)

    def weighted_preference_variance(self, seg0: np.ndarray, seg1: np.ndarray) -> np.ndarray:
        """Σ_i w_i Var_m P_i^m(seg1 ≻ seg0) for pairs (B, T, D); shape (B,).

        PEBBLE's disagreement (variance of the preference probability) weighted per objective:
        the form this library used before the paper's formula; selectable as
        ``query_sampling="weighted_preference_variance"``.
        """
        score = np.zeros(seg0.shape[0])
        for w, e in zip(self.weights, self.ensembles, strict=True):
            if w > 0:
                score += w * disagreement_scores(e.preference_probs(seg0, seg1)) ** 2
        return score


def highlight_mask(
    highlights: Sequence[tuple[int, int, int, bool]], T: int, lam: float,
    weights: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Discount masks and counts of one pair's highlights for one objective.

    A highlight h = σ_{i..j} (``start = i``, ``stop = j + 1``, half-open) weighs step j − l by
    λ^l, l = 0 .. L with L = j − i: backward from the highlight's end, as the paper's
    Σ_{l=0}^{L} λ^l r̂(s_{j−l}, a_{j−l}).

    Args:
        highlights: (segment, start, stop, best) per highlight.
        T: segment length.
        lam: the paper's λ, in [0, 1].
        weights: optional weight per highlight (default 1; text highlights carry the
            statement's intensity).

    Returns:
        ``mask`` of shape (2, 2, T): [0 = positive (best) / 1 = negative (worst), segment, t];
        overlapping highlights add. ``counts`` of shape (2,): the summed weights of the
        positive and negative highlights (the denominators of the paper's expectations).
    """
    if not 0.0 <= lam <= 1.0:
        raise ValueError(f"lam must be in [0, 1], got {lam}")
    mask = np.zeros((2, 2, T), dtype=np.float32)
    counts = np.zeros(2, dtype=np.float32)
    for n, (seg, start, stop, best) in enumerate(highlights):
        if not 0 <= start < stop <= T:
            raise ValueError(f"highlight needs 0 <= start < stop <= {T}, got {start}, {stop}")
        wt = 1.0 if weights is None else float(weights[n])
        kind = 0 if best else 1
        mask[kind, seg, start:stop] += wt * lam ** np.arange(stop - start - 1, -1, -1)
        counts[kind] += wt
    return mask, counts


def highlight_loss(rewards0: th.Tensor, rewards1: th.Tensor, mask: th.Tensor,
                   counts: th.Tensor) -> th.Tensor:
    """The highlight term of L_MOSAIC for one minibatch, with the sign that does its job.

    The paper prints L = L_CE + E_{h+}[Σ_l λ^l r̂(s_{j−l})] − E_{h−}[Σ_l λ^l r̂(s_{j−l})].
    Its gradient with respect to a reward r̂(s_t) inside a positive highlight is +λ^{j−t}/N+,
    so gradient descent lowers the reward of the very stretch the teacher liked, and raises
    it on the disliked one: the opposite of "enforcing regions of high/low reward according
    to sentiment" (Sec. IV-C). The term must raise r̂ on h+ and lower it on h−, so here

        L = L_CE − E_{h+}[Σ_{l=0}^{L} λ^l r̂(s_{j−l}, a_{j−l})]
                 + E_{h−}[Σ_{l=0}^{L} λ^l r̂(s_{j−l}, a_{j−l})],

    with each expectation the mean over the minibatch's highlights of that kind (weighted;
    0 when it has none). Nothing else is added (no extra coefficient, no 1/L).

    Args:
        rewards0: per-step rewards of the minibatch's first segments, shape (b, T).
        rewards1: the same for the second segments, shape (b, T).
        mask: :func:`highlight_mask` rows, shape (b, 2, 2, T).
        counts: their counts, shape (b, 2).

    Returns:
        The scalar term (add it to the cross-entropy).
    """
    pos = (mask[:, 0, 0] * rewards0 + mask[:, 0, 1] * rewards1).sum()
    neg = (mask[:, 1, 0] * rewards0 + mask[:, 1, 1] * rewards1).sum()
    n_pos, n_neg = counts[:, 0].sum(), counts[:, 1].sum()
    return -pos / n_pos.clamp(min=1e-8) * (n_pos > 0) + neg / n_neg.clamp(min=1e-8) * (n_neg > 0)


def train_with_highlights(
    ensemble: RewardEnsemble,
    seg0: np.ndarray,
    seg1: np.ndarray,
    mu: np.ndarray,
    mask: np.ndarray,
    counts: np.ndarray,
    *,
    weight: float = 1.0,
    batch_size: int = 128,
    max_epochs: int = 50,
    target_accuracy: float = 0.97,
    max_minibatches: int | None = None,
) -> TrainResult:
    """Fit an ensemble on L_MOSAIC: cross-entropy plus the highlight term (:func:`highlight_loss`).

    :meth:`RewardEnsemble.train` with ``weight x highlight_loss`` as its ``extra_loss``: each
    member sees its own minibatch order, and training stops after the first epoch whose
    accuracy exceeds ``target_accuracy`` or after ``max_epochs``.

    Args:
        ensemble: the ensemble to train (its optimizer and rng are used).
        seg0: first segments, shape (N, T, D).
        seg1: second segments, shape (N, T, D).
        mu: labels, shape (N,), in {0, 0.5, 1}.
        mask: highlight masks, shape (N, 2, 2, T) (:func:`highlight_mask`; zeros: none).
        counts: highlight counts, shape (N, 2).
        weight: multiplies the highlight term; 1 is the paper's equation (a departure
            knob, ``MOSAIC(highlight_weight=...)``).
        batch_size: pairs per minibatch.
        max_epochs: most passes over the data.
        target_accuracy: stop after an epoch above this training accuracy.
        max_minibatches: stop after this many minibatches in all (bounded reward training,
            ``reward_update="bounded"``); None: no bound.

    Returns:
        A :class:`~agents.common.reward_models.TrainResult` (loss without the highlight term).
    """
    n, T = seg0.shape[0], seg0.shape[1]
    if mask.shape != (n, 2, 2, T):
        raise ValueError(f"mask must have shape ({n}, 2, 2, {T}), got {mask.shape}")
    if counts.shape != (n, 2):
        raise ValueError(f"counts must have shape ({n}, 2), got {counts.shape}")
    if weight < 0:
        raise ValueError(f"weight must be >= 0, got {weight}")
    tmask = th.as_tensor(mask, dtype=th.float32, device=ensemble.device)
    tcounts = th.as_tensor(counts, dtype=th.float32, device=ensemble.device)

    def highlight_term(index: th.Tensor, rewards0: th.Tensor, rewards1: th.Tensor) -> th.Tensor:
        return weight * highlight_loss(rewards0, rewards1, tmask[index], tcounts[index])

    return ensemble.train(seg0, seg1, mu, batch_size=batch_size, max_epochs=max_epochs,
                          target_accuracy=target_accuracy, extra_loss=highlight_term,
                          max_minibatches=max_minibatches)


class ObjectiveData:
    """Labelled pairs of one objective: segments, labels, the teacher's highlights, text cues.

    A text cue is (segment, positive, when, weight): a statement about this objective from
    which a search function g_i makes a highlight at training time (:func:`search_highlights`).
    """

    def __init__(self) -> None:
        self.seg0: list[np.ndarray] = []
        self.seg1: list[np.ndarray] = []
        self.mu: list[float] = []
        self.highlights: list[list[tuple[int, int, int, bool]]] = []
        self.cues: list[list[tuple[int, bool, str | None, float]]] = []

    def __len__(self) -> int:
        return len(self.mu)

    def add(self, seg0: np.ndarray, seg1: np.ndarray, mu: float,
            highlights: Sequence[tuple[int, int, int, bool]] = (),
            cues: Sequence[tuple[int, bool, str | None, float]] = ()) -> None:
        """Add one pair: segments (T, D), label mu, the teacher's highlights, text cues."""
        self.seg0.append(seg0)
        self.seg1.append(seg1)
        self.mu.append(float(mu))
        self.highlights.append(list(highlights))
        self.cues.append(list(cues))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """seg0, seg1 (N, T, D) float32 and mu (N,) float32."""
        return (np.stack(self.seg0).astype(np.float32), np.stack(self.seg1).astype(np.float32),
                np.asarray(self.mu, dtype=np.float32))

    def masks(self, lam: float, length: int, ensemble: RewardEnsemble | None,
              use_teacher: bool = True, use_text: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Highlight masks (N, 2, 2, T) and counts (N, 2) of every pair.

        The teacher's highlights as given; each text cue through :func:`search_highlights`
        with ``ensemble`` (None: cues without a "when" make no highlight).
        """
        seg0, seg1, _ = self.arrays()
        T = seg0.shape[1]
        masks = np.zeros((len(self), 2, 2, T), dtype=np.float32)
        counts = np.zeros((len(self), 2), dtype=np.float32)
        for n in range(len(self)):
            hl = list(self.highlights[n]) if use_teacher else []
            wts = [1.0] * len(hl)
            if use_text and self.cues[n]:
                found = search_highlights(self.cues[n], seg0[n], seg1[n], length, ensemble)
                hl += [h for h, _ in found]
                wts += [w for _, w in found]
            if hl:
                masks[n], counts[n] = highlight_mask(hl, T, lam, wts)
        return masks, counts


def search_highlights(
    cues: Sequence[tuple[int, bool, str | None, float]],
    seg0: np.ndarray,
    seg1: np.ndarray,
    length: int,
    ensemble: RewardEnsemble | None,
) -> list[tuple[tuple[int, int, int, bool], float]]:
    """The search function g_i: (σ⁰, σ¹, μ_i, y_i, v_i) -> (h+, h−) for one objective.

    Each cue (segment, positive, when, weight) comes from a parsed statement: the segment it
    is about, its sentiment y (positive: h+, negative: h−), the part of the segment the text
    points at, and its intensity. The highlight is ``length`` steps long (clipped to T):

    - "start" / "middle" / "end" in the text: the first, central or last ``length`` steps;
    - otherwise, where objective i's current reward model finds the best (for h+) or worst
      (for h−) window of the segment: the stretch that most plausibly made the teacher say it.
      Without a model (the first round) such a cue makes no highlight.

    The value v_i decides nothing here: the reward models measure goodness, so the liked
    stretch is the best one whether the teacher liked a high or a low value.

    Returns:
        ((segment, start, stop, best), weight) per highlight found.
    """
    T = seg0.shape[0]
    L = max(1, min(int(length), T))
    out: list[tuple[tuple[int, int, int, bool], float]] = []
    for seg, positive, when, weight in cues:
        if when == "start":
            start = 0
        elif when == "end":
            start = T - L
        elif when == "middle":
            start = (T - L) // 2
        elif ensemble is not None:
            r = ensemble.predict((seg0, seg1)[seg]).astype(float)
            c = np.concatenate([[0.0], np.cumsum(r)])
            sums = c[L:] - c[:-L]
            start = int(np.argmax(sums) if positive else np.argmin(sums))
        else:
            continue
        out.append(((int(seg), start, start + L, bool(positive)), float(weight)))
    return out

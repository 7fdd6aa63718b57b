"""When a fit stops and what it reports: the validation split, early stopping, TrainResult."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch as th
from torch import nn

__all__ = ["MIN_VALIDATION_ANSWERS", "StopReason", "TrainResult"]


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

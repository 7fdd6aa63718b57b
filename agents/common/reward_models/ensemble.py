"""The reward ensemble: M MLPs over input rows, their predictions, training and persistence.

:meth:`RewardEnsemble.train` and :meth:`~RewardEnsemble.train_feedback` hand over to
:mod:`agents.common.reward_models.training` (their checks, epochs and early stopping); the
ensemble gives it the members, the optimizer, the rng and one member's per-step rewards.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.torch_layers import create_mlp
from torch import nn

from agents.common.reward_models.batched import (
    MEMBER_PASSES,
    MemberPass,
    StackedLayer,
    stack_layers,
    stacked_forward,
)
from agents.common.reward_models.feedback import SegmentFeedback
from agents.common.reward_models.precision import Precision, resolve_precision, training_autocast
from agents.common.reward_models.stopping import TrainResult
from agents.common.reward_models.training import ExtraLoss, train_feedback, train_pairs

__all__ = ["SMALL_BATCH", "LeadingColumns", "RewardEnsemble"]

SMALL_BATCH = 64
"""Inputs of at most this many rows are predicted in one stacked pass over all members."""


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
        member_pass: how a training step runs the members. "sequential" (default): one after
            another, each its own layers. "batched": all in one pass, each linear layer's
            weights stacked over members (:mod:`agents.common.reward_models.batched`). Each
            member still has its own initial weights and draws its own minibatches, in the
            same order, and the same Adam steps the same parameters: a batched fit equals the
            sequential one to float32 rounding (the batched matrix products sum in another
            order), not bit for bit. Weights, optimizer state and ``state_dict`` keys are the
            same either way, so a model saved by one loads into the other. Predictions do not
            depend on it.

    Raises:
        ValueError: for a non-positive ``input_dim`` or ``n_members``, ``input_columns``
            outside 1..input_dim, or a ``member_pass`` outside :data:`MEMBER_PASSES`.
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
        member_pass: MemberPass = "sequential",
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
        if member_pass not in MEMBER_PASSES:
            raise ValueError(f"member_pass must be one of {MEMBER_PASSES}, got {member_pass!r}")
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
        self.member_pass: MemberPass = member_pass
        """How a training step runs the members: "sequential" or "batched"."""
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
        self._stack: list[StackedLayer] | None = None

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

    def _stacked_layers(self) -> list[StackedLayer] | None:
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
        with th.no_grad():
            layers = stack_layers(self.members)
        self._stack_key, self._stack = key, layers
        return layers

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        # never carry a cache into a copy
        state["_stack_key"], state["_stack"], state["_param_owners"] = None, None, None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state.setdefault("member_pass", "sequential")  # pickled before the option existed
        self.__dict__.update(state)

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
            return stacked_forward(layers, h.expand(self.n_members, -1, -1))[..., 0].cpu().numpy()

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
    def _step_rewards(self, net: nn.Module, rows: th.Tensor) -> th.Tensor:
        """One member's per-step rewards of segments (B, T, D) -> (B, T), float32."""
        with training_autocast(self.train_dtype, self.device):
            out = net(rows)
        return out.squeeze(-1).float()

    def _stacked_step_rewards(self, rows: Sequence[th.Tensor]) -> list[th.Tensor]:
        """Every member's per-step rewards of its own rows, one pass over all members each.

        Args:
            rows: tensors of shape (M, ..., D), row block m for member m (e.g. (M, B, S, T, D):
                each member's minibatch of segments); one pass per tensor, with the members'
                weights stacked once.

        Returns:
            One float32 tensor per entry of ``rows``, its shape without the last axis, with
            gradients into every member's parameters.

        Raises:
            RuntimeError: where a member has a layer with parameters other than ``nn.Linear``.
        """
        layers = stack_layers(self.members)
        if layers is None:
            raise RuntimeError("member_pass='batched' needs members of nn.Linear layers and "
                               "parameter-free layers only; use member_pass='sequential'")
        out = []
        with training_autocast(self.train_dtype, self.device):
            for r in rows:
                flat = r.reshape(self.n_members, -1, self.input_dim)
                steps = stacked_forward(layers, flat, output_as_sum=True)[..., 0]
                out.append(steps.reshape(r.shape[:-1]))
        return [steps.float() for steps in out]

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
        return train_pairs(self, seg0, seg1, mu, batch_size=batch_size, max_epochs=max_epochs,
                           target_accuracy=target_accuracy, extra_loss=extra_loss,
                           max_minibatches=max_minibatches,
                           validation_fraction=validation_fraction, patience=patience)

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
        return train_feedback(self, feedback, batch_size=batch_size, max_epochs=max_epochs,
                              target_accuracy=target_accuracy, max_minibatches=max_minibatches,
                              validation_fraction=validation_fraction, patience=patience)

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
            "member_pass": self.member_pass,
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
            + ("" if self.member_pass == "sequential" else f", member_pass={self.member_pass!r}")
            + ")"
        )

"""Checkpoints of learning runs, so that a crashed run resumes and no answer is asked twice.

A checkpoint is a folder ``ckpt-<timestep>/`` holding the SB3 model (``model.zip``: policy,
critic, reward ensemble, counters, labelled pairs), its replay buffer (``buffer.pkl``) and the
runner's own state (``state.json``: evaluation rows so far). ``latest`` names the newest
complete one; it is replaced atomically (``os.replace``) only after that folder is written,
so a crash while saving leaves the previous checkpoint in force. ``done.json`` marks a run
that finished, with its result.

The answers a teacher gave after the last checkpoint are not lost: they are in the run's label
store, and :func:`answered_since` reads them back for :meth:`agents.PEBBLE.resume_round`.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

from oracles.labels.store import LabelStore
from oracles.queries import Comparison, ComparisonAnswer

__all__ = ["LearningCheckpoint", "answered_since", "checkpoint_callback", "start_or_resume",
           "step_checkpoint_callback"]


class LearningCheckpoint:
    """The checkpoints of one learning run (one seed) in ``folder``.

    Args:
        folder: where the checkpoints go (conventionally ``RUN_DIR/checkpoints/seed<S>``).
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)

    @property
    def _pointer(self) -> Path:
        return self.folder / "latest"

    def latest(self) -> Path | None:
        """The newest complete checkpoint folder, or None."""
        if not self._pointer.is_file():
            return None
        path = self.folder / self._pointer.read_text().strip()
        return path if (path / "state.json").is_file() else None

    def save(self, model: Any, state: dict[str, Any]) -> Path:
        """Write a checkpoint of ``model`` (an SB3 off-policy model) and ``state`` (JSON).

        Returns:
            The new checkpoint folder; older ones are removed once it is in force.
        """
        name = f"ckpt-{int(model.num_timesteps):09d}"
        target = self.folder / name
        partial = self.folder / (name + ".partial")
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir(parents=True)
        model.save(partial / "model.zip")
        model.save_replay_buffer(partial / "buffer.pkl")
        (partial / "state.json").write_text(json.dumps(state))
        shutil.rmtree(target, ignore_errors=True)
        partial.rename(target)
        tmp = self._pointer.with_suffix(".tmp")
        tmp.write_text(name)
        os.replace(tmp, self._pointer)
        for old in self.folder.glob("ckpt-*"):
            if old.name != name:
                shutil.rmtree(old, ignore_errors=True)
        return target

    def load(self, cls: Any, env: Any, teacher: Any = None, **load_kwargs: Any
             ) -> tuple[Any, dict[str, Any]]:
        """The model of the newest checkpoint (with its replay buffer) and the runner state.

        ``teacher`` is attached to a learner that asks one (PEBBLE, MOSAIC); None for plain
        SAC. ``load_kwargs`` go to ``cls.load`` (e.g. ``device``).

        Raises:
            FileNotFoundError: if there is no complete checkpoint.
        """
        path = self.latest()
        if path is None:
            raise FileNotFoundError(f"no complete checkpoint in {self.folder}")
        if teacher is not None:
            load_kwargs["teacher"] = teacher
        model = cls.load(path / "model.zip", env=env, **load_kwargs)
        model.load_replay_buffer(path / "buffer.pkl")
        return model, json.loads((path / "state.json").read_text())

    def finish(self, result: dict[str, Any]) -> None:
        """Mark the run finished with its result (JSON); later re-runs return it as it is."""
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = self.folder / "done.tmp"
        tmp.write_text(json.dumps(result))
        os.replace(tmp, self.folder / "done.json")

    def result(self) -> dict[str, Any] | None:
        """The result of a finished run, or None."""
        done = self.folder / "done.json"
        return json.loads(done.read_text()) if done.is_file() else None


def answered_since(store: str | Path, session: str, round_index: int,
                   kind: str | None = "comparison") -> list[tuple[Comparison, ComparisonAnswer]]:
    """The queries of ``session`` asked in round ``round_index`` or later, with answers.

    Queries carry their round in ``context["round"]`` (PEBBLE and MOSAIC put it there). The
    latest answer of each is returned, in the order the queries were stored; a query that was
    never answered (the crash came first) is left out.

    Args:
        store: the run's label store.
        session: the session its queries were recorded under (``seed-<S>``).
        round_index: the first round that the checkpoint does not contain.
        kind: only queries of this kind (default "comparison"); None for every kind (a
            learner asking ratings or choices, :mod:`prefenvs.experiments.feedback_kinds`).
    """
    path = Path(store)
    if not path.is_file():
        return []
    out = []
    with LabelStore(path, create=False) as labels:
        for query in labels.queries(kind=kind, session=session):
            if int(query.context.get("round", -1)) < round_index:
                continue
            stored = labels.latest_answer(query.query_id)
            if stored is not None:
                out.append((query, stored.answer))
    return out


def start_or_resume(checkpoint: LearningCheckpoint, cls: Any, env: Any, teacher: Any,
                    store: str | Path, session: str, build: Any,
                    kind: str | None = "comparison", **load_kwargs: Any
                    ) -> tuple[Any, dict[str, Any]]:
    """The model of a learning run: resumed from its last checkpoint, or new.

    A resumed model gets the answers given since its checkpoint
    (:meth:`agents.PEBBLE.resume_round`), so the teacher is asked nothing twice.

    Args:
        checkpoint: the run's checkpoints.
        cls: the learner class (PEBBLE, MOSAIC), for ``cls.load``.
        env: the environment to attach.
        teacher: the (recording) teacher to attach.
        store: the run's label store.
        session: the session the run's queries are recorded under.
        build: ``build() -> model``, called for a new run.
        kind: the query kind the run asks (:func:`answered_since`; None: every kind).
        **load_kwargs: passed to ``cls.load`` (e.g. ``device``).

    Returns:
        ``(model, state)``: state is the runner state saved with the checkpoint (``{}`` new).
    """
    if checkpoint.latest() is None:
        return build(), {}
    model, state = checkpoint.load(cls, env, teacher, **load_kwargs)
    model.resume_round(answered_since(store, session, model.rounds, kind))
    return model, state


def _saving_callback(checkpoint: LearningCheckpoint, state: Any, progress: Any,
                     every: int) -> Any:
    """An SB3 callback that checkpoints as ``progress(model)`` advances.

    It saves whenever ``progress(model)`` has grown by ``every`` since the last save (or since
    training started).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class SaveCheckpoint(BaseCallback):
        def _on_training_start(self) -> None:
            self.saved_at = progress(self.model)

        def _on_step(self) -> bool:
            if progress(self.model) >= self.saved_at + every:
                checkpoint.save(self.model, state())
                self.saved_at = progress(self.model)
            return True

    return SaveCheckpoint()


def step_checkpoint_callback(checkpoint: LearningCheckpoint, every_steps: int,
                             state: Any) -> Any:
    """An SB3 callback that checkpoints every ``every_steps`` env steps.

    For a learner without feedback rounds, e.g. SAC on the true reward.

    Args:
        checkpoint: where to save.
        every_steps: env steps between checkpoints (>= 1).
        state: ``state() -> dict``, the runner state to save with the model (JSON).
    """
    return _saving_callback(checkpoint, state, lambda model: model.num_timesteps, every_steps)


def checkpoint_callback(checkpoint: LearningCheckpoint, every_rounds: int,
                        state: Any) -> Any:
    """An SB3 callback that checkpoints after every ``every_rounds`` feedback rounds.

    Args:
        checkpoint: where to save.
        every_rounds: feedback rounds between checkpoints (>= 1).
        state: ``state() -> dict``, the runner state to save with the model (JSON).
    """
    return _saving_callback(checkpoint, state, lambda model: model.rounds, every_rounds)

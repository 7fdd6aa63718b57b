"""Checkpoints of learning runs, so that a crashed run resumes where an uninterrupted one would be.

A checkpoint is a folder ``ckpt-<timestep>/`` holding the SB3 model (``model.zip``: policy,
critic, reward ensemble, counters, labelled pairs, the last observation), its replay buffer
(``buffer.pkl``), the random states and the training env (``runtime.pkl``,
:mod:`prefenvs.experiments.random_state`) and the runner's own state (``state.json``:
evaluation rows so far). It is written between two env steps (at the start of SB3's next
rollout, after the gradient steps of the last one), so that nothing of a step is half in it.
``latest`` names the newest complete one; it is replaced atomically (``os.replace``) only
after that folder is written, so a crash while saving leaves the previous checkpoint in force.
Every file is written through :mod:`prefenvs.experiments.runs` (``open_output``), so a link
planted in the run folder while it learns is never written through.
``done.json`` marks a run that finished, with its result.

The answers a teacher gave after the last checkpoint (or before the first) are not lost: they
are in the run's label store. The resumed run replays the steps from its checkpoint, asks the
very queries it asked before, and its teacher, a :class:`~oracles.RecordingTeacher` with
``reuse_answers=True``, answers them from the store: no query is asked twice, no round is
skipped or cut short, and the run ends as an uninterrupted one ends
(``tests/experiments/test_resume.py``).
"""

from __future__ import annotations

import json
import pickle
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from prefenvs.experiments import random_state
from prefenvs.experiments.runs import (
    make_folder,
    open_output,
    remove_tree,
    rename_within,
    write_text,
)

__all__ = ["LearningCheckpoint", "checkpoint_callback", "reached_step", "start_or_resume",
           "step_checkpoint_callback"]

_REACHED: list[int] = []
"""The env step the latest learning run of this process has reached (a one-element list)."""


def reached_step() -> int | None:
    """The env step that the learning run of this process got to last (None: none ran here).

    For the message of an interrupted run; runs in worker processes are not seen.
    """
    return _REACHED[0] if _REACHED else None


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

    def save(self, model: Any, state: dict[str, Any], teacher: Any = None,
             envs: Sequence[Any] = ()) -> Path:
        """Write a checkpoint of ``model`` (an SB3 off-policy model) and ``state`` (JSON).

        Call it between env steps (:func:`checkpoint_callback` does). ``teacher`` and ``envs``
        (evaluation envs) have their random generators saved too
        (:func:`prefenvs.experiments.random_state.capture`).

        Returns:
            The new checkpoint folder; older ones are removed once it is in force.
        """
        name = f"ckpt-{int(model.num_timesteps):09d}"
        partial = self.folder / (name + ".partial")
        remove_tree(partial)  # every write follows no link (prefenvs.experiments.runs)
        make_folder(partial)
        with open_output(partial / "model.zip", "wb") as fh:
            model.save(fh)
        with open_output(partial / "buffer.pkl", "wb") as fh:
            model.save_replay_buffer(fh)
        import cloudpickle

        with open_output(partial / "runtime.pkl", "wb") as fh:
            cloudpickle.dump(random_state.capture(model, teacher, envs), fh)
        write_text(partial / "state.json", json.dumps(state))
        target = rename_within(partial, name)
        write_text(self._pointer, name)  # a new file replacing the old: atomic
        for old in self.folder.glob("ckpt-*"):
            if old.name != name:
                remove_tree(old)
        return target

    def load(self, cls: Any, env: Any, teacher: Any = None, envs: Sequence[Any] = (),
             **load_kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """The model of the newest checkpoint (with its replay buffer) and the runner state.

        ``teacher`` is attached to a learner that asks one (PEBBLE, MOSAIC); None for plain
        SAC. The model gets the training env saved with the checkpoint, mid-episode as it was
        (``env`` is closed then), or ``env`` when none could be saved; the random states of the
        model, ``teacher`` and ``envs`` are put back as they were saved. ``load_kwargs`` go to
        ``cls.load`` (e.g. ``device``).

        Raises:
            FileNotFoundError: if there is no complete checkpoint.
        """
        path = self.latest()
        if path is None:
            raise FileNotFoundError(f"no complete checkpoint in {self.folder}")
        if teacher is not None:
            load_kwargs["teacher"] = teacher
        runtime = None
        if (path / "runtime.pkl").is_file():
            with (path / "runtime.pkl").open("rb") as fh:
                runtime = pickle.load(fh)
        else:
            warnings.warn(f"{path} holds no random states (written by an older prefenvs): the "
                          "run resumes, but not exactly as it would have gone on",
                          RuntimeWarning, stacklevel=2)
        if runtime is not None and runtime["env"] is not None:
            env.close()
            env = pickle.loads(runtime["env"])
            load_kwargs["force_reset"] = False  # go on with the episode where it was
        model = cls.load(path / "model.zip", env=env, **load_kwargs)
        model.load_replay_buffer(path / "buffer.pkl")
        if runtime is not None:
            random_state.restore(runtime, model, teacher, envs)
        return model, json.loads((path / "state.json").read_text())

    def finish(self, result: dict[str, Any]) -> None:
        """Mark the run finished with its result (JSON); later re-runs return it as it is."""
        write_text(self.folder / "done.json", json.dumps(result))  # atomic, follows no link

    def result(self) -> dict[str, Any] | None:
        """The result of a finished run, or None."""
        done = self.folder / "done.json"
        return json.loads(done.read_text()) if done.is_file() else None


def start_or_resume(checkpoint: LearningCheckpoint, cls: Any, env: Any, teacher: Any,
                    build: Any, envs: Sequence[Any] = (), **load_kwargs: Any
                    ) -> tuple[Any, dict[str, Any]]:
    """The model of a learning run: resumed from its last checkpoint, or new.

    Either way the run asks again, from its checkpoint (or from its start), the queries it
    asked before it was stopped; ``teacher`` must answer them from the run's store (a
    :class:`~oracles.RecordingTeacher` with ``reuse_answers=True``), so that nobody is asked
    twice.

    Args:
        checkpoint: the run's checkpoints.
        cls: the learner class (PEBBLE, MOSAIC), for ``cls.load``.
        env: the environment to attach (replaced by the checkpoint's own when it has one).
        teacher: the (recording) teacher to attach.
        build: ``build() -> model``, called for a new run.
        envs: other envs whose random generators the checkpoint keeps (evaluation envs).
        **load_kwargs: passed to ``cls.load`` (e.g. ``device``).

    Returns:
        ``(model, state)``: state is the runner state saved with the checkpoint (``{}`` new).
    """
    if checkpoint.latest() is None:
        return build(), {}
    return checkpoint.load(cls, env, teacher, envs, **load_kwargs)


def _saving_callback(checkpoint: LearningCheckpoint, state: Any, progress: Any,
                     every: int, teacher: Any, envs: Sequence[Any]) -> Any:
    """An SB3 callback that checkpoints whenever ``progress(model)`` passes a multiple of every.

    It saves at the start of a rollout, i.e. between env steps and after the gradient steps of
    the last one, so that a checkpoint holds whole steps only; a run resumed from it saves at
    the same steps as an uninterrupted one.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class SaveCheckpoint(BaseCallback):
        def _on_training_start(self) -> None:
            self.saved_at = progress(self.model) // every

        def _on_rollout_start(self) -> None:
            if progress(self.model) // every > self.saved_at:
                checkpoint.save(self.model, state(), teacher, envs)
                self.saved_at = progress(self.model) // every

        def _on_step(self) -> bool:
            _REACHED[:] = [int(self.model.num_timesteps)]
            return True

    return SaveCheckpoint()


def step_checkpoint_callback(checkpoint: LearningCheckpoint, every_steps: int,
                             state: Any, teacher: Any = None, envs: Sequence[Any] = ()) -> Any:
    """An SB3 callback that checkpoints every ``every_steps`` env steps.

    For a learner without feedback rounds, e.g. SAC on the true reward.

    Args:
        checkpoint: where to save.
        every_steps: env steps between checkpoints (>= 1).
        state: ``state() -> dict``, the runner state to save with the model (JSON).
        teacher: the teacher whose generators are saved (None: none).
        envs: other envs whose generators are saved (evaluation envs).
    """
    return _saving_callback(checkpoint, state, lambda model: model.num_timesteps, every_steps,
                            teacher, envs)


def checkpoint_callback(checkpoint: LearningCheckpoint, every_rounds: int,
                        state: Any, teacher: Any = None, envs: Sequence[Any] = ()) -> Any:
    """An SB3 callback that checkpoints after every ``every_rounds`` feedback rounds.

    Args:
        checkpoint: where to save.
        every_rounds: feedback rounds between checkpoints (>= 1).
        state: ``state() -> dict``, the runner state to save with the model (JSON).
        teacher: the teacher whose generators are saved (None: none).
        envs: other envs whose generators are saved (evaluation envs).
    """
    return _saving_callback(checkpoint, state, lambda model: model.rounds, every_rounds,
                            teacher, envs)

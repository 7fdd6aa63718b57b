"""The state a checkpoint keeps beyond SB3's files, so that a resumed run goes on exactly.

With it a resumed run takes the very steps an uninterrupted one takes.

SB3's ``model.zip`` holds the networks, optimizers, counters and the last observation, and its
replay-buffer pickle the transitions; neither holds the random generators that the next steps
draw from, and SB3's ``load`` reseeds some of them. :func:`capture` takes, and :func:`restore`
puts back:

- Python's ``random``, NumPy's global generator (SB3's replay-buffer sampling draws from it),
  torch's CPU generator (and CUDA's, where torch sees a GPU);
- the model's action and observation spaces (random actions of the warm-up steps);
- the training env, whole (:func:`dump_env`: it is mid-episode, with its ``np_random``, its
  spaces' generators, its time-limit counter and its physics); an env that cannot be pickled
  is reset on resume instead, with a warning that the resume is then not exact;
- other envs' generators (``np_random`` and spaces; an evaluation env restarts its episodes at
  every evaluation, so its generators are all of its state that carries over);
- the teacher's: ``rng`` of the teacher and of each teacher it wraps (``inner``).

The learner's own generators (PEBBLE's ``query_rng`` and its reward ensemble's) are saved with
the model by the learner.
"""

from __future__ import annotations

import copyreg
import io
import random
import warnings
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

__all__ = ["capture", "dump_env", "restore"]


def _set_dict(obj: Any, state: dict[str, Any]) -> None:
    obj.__dict__.update(state)


def dump_env(env: Any) -> bytes:
    """``env`` pickled with its state, for ``pickle.loads``.

    As ``cloudpickle.dumps``, except that an object pickled by
    :class:`gymnasium.utils.EzPickle` (MuJoCo's envs, Box2D's, ...), which pickles only its
    constructor's arguments and so comes back freshly reset, is pickled by its ``__dict__``
    instead (for MuJoCo: its ``MjModel`` and ``MjData``), so that it comes back mid-episode.

    Raises:
        Exception: whatever pickling raises for an env holding something unpicklable.
    """
    import cloudpickle
    from gymnasium.utils import EzPickle

    class StatePickler(cloudpickle.Pickler):
        def reducer_override(self, obj: Any) -> Any:
            if isinstance(obj, EzPickle):
                return copyreg.__newobj__, (type(obj),), obj.__dict__.copy(), None, None, \
                    _set_dict
            return super().reducer_override(obj)

    buffer = io.BytesIO()
    StatePickler(buffer, protocol=5).dump(env)
    return buffer.getvalue()


def _space_generators(space: Any) -> Iterator[np.random.Generator]:
    """The generators of a gymnasium space and of its subspaces (Dict, Tuple), in order."""
    if space is None:
        return
    yield space.np_random
    subspaces = getattr(space, "spaces", None)
    if isinstance(subspaces, dict):
        subspaces = list(subspaces.values())
    for sub in subspaces or ():
        yield from _space_generators(sub)


def _env_generators(env: Any) -> list[np.random.Generator]:
    """An env's ``np_random`` and its spaces' generators (a VecEnv: every sub-env's)."""
    subs = getattr(env, "envs", None)
    if subs is not None:  # a DummyVecEnv
        return [g for sub in subs for g in _env_generators(sub)]
    return [env.unwrapped.np_random, *_space_generators(env.action_space),
            *_space_generators(env.observation_space)]


def _teacher_generators(teacher: Any) -> list[np.random.Generator]:
    """``rng`` of ``teacher`` and of the teachers it wraps (``inner``), outermost first."""
    found, seen = [], set()
    while teacher is not None and id(teacher) not in seen:
        seen.add(id(teacher))
        rng = getattr(teacher, "rng", None)
        if isinstance(rng, np.random.Generator):
            found.append(rng)
        teacher = getattr(teacher, "inner", None)
    return found


def _states(generators: Sequence[np.random.Generator]) -> list[dict[str, Any]]:
    return [g.bit_generator.state for g in generators]


def _put(generators: Sequence[np.random.Generator], states: Sequence[dict[str, Any]],
         what: str) -> None:
    if len(generators) != len(states):
        raise ValueError(f"the checkpoint holds {len(states)} generator states of the {what}, "
                         f"but it has {len(generators)}")
    for g, state in zip(generators, states, strict=True):
        g.bit_generator.state = state


def capture(model: Any, teacher: Any = None, envs: Sequence[Any] = ()) -> dict[str, Any]:
    """Everything random (and the training env) that :func:`restore` puts back.

    Args:
        model: an SB3 model; ``model.env`` is pickled whole when it can be.
        teacher: the teacher the model asks (None for none).
        envs: other envs the run draws from (evaluation envs), whose generators are taken.

    Returns:
        A dict for ``cloudpickle``.
    """
    import torch as th

    try:
        env = dump_env(model.env)
    except Exception as exc:  # an env holding a handle, a lock, a simulator without pickling
        warnings.warn(f"the training env cannot be pickled ({type(exc).__name__}: {exc}); a run "
                      "resumed from this checkpoint restarts its episode and is not exact",
                      RuntimeWarning, stacklevel=2)
        env = None
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": th.get_rng_state(),
        "cuda": th.cuda.get_rng_state_all() if th.cuda.is_available() else None,
        "spaces": _states([*_space_generators(model.action_space),
                           *_space_generators(model.observation_space)]),
        "env": env,
        "envs": [_states(_env_generators(e)) for e in envs],
        "teacher": _states(_teacher_generators(teacher)),
    }


def restore(saved: dict[str, Any], model: Any, teacher: Any = None,
            envs: Sequence[Any] = ()) -> None:
    """Put back the states of :func:`capture` (after ``load``, which reseeds some of them).

    The training env is not handled here: pass ``pickle.loads(saved["env"])`` to ``load``.

    Raises:
        ValueError: if the model, teacher or envs do not have the generators saved (another
            config's run).
    """
    import torch as th

    random.setstate(saved["python"])
    np.random.set_state(saved["numpy"])
    th.set_rng_state(saved["torch"])
    if saved["cuda"] is not None and th.cuda.is_available():
        th.cuda.set_rng_state_all(saved["cuda"])
    _put([*_space_generators(model.action_space), *_space_generators(model.observation_space)],
         saved["spaces"], "model's spaces")
    if len(envs) != len(saved["envs"]):
        raise ValueError(f"the checkpoint holds the generators of {len(saved['envs'])} envs, "
                         f"got {len(envs)}")
    for env, states in zip(envs, saved["envs"], strict=True):
        _put(_env_generators(env), states, "env")
    _put(_teacher_generators(teacher), saved["teacher"], "teacher")

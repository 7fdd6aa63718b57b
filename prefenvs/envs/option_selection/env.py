"""Option selection: a user chooses among elastic-map reproductions of a demonstration.

The preference space is the demonstration's Pareto front over (SSE, angular, jerk), min-max
normalized to the unit cube (lower is better). Each interaction shows three options on a broad
screen; picking one opens a refined screen with that option and two close ones; picking there
executes that reproduction, which updates the preference estimate. A session (one episode) is
``executions`` executions; the estimate carries over to the next task (the next reset) unless
``reset(options={"forget": True})``. A task may move the start and end
(``reset(options={"start": p, "end": q})``): the front's weights are reused and the shown and
executed reproductions are generalized to the new key points.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from oracles.queries import Choice, Option
from prefenvs.elmap.demos import (
    load_demonstration,
    load_demonstration_and_gripper,
    validate_demonstration,
)
from prefenvs.elmap.front import ParetoFront, check_front, pareto_front
from prefenvs.elmap.generalize import generalization_targets
from prefenvs.elmap.keypoints import (
    DEFAULT_KEY_POINTS,
    check_key_point_set,
    gripper_events,
    named_key_points,
)
from prefenvs.elmap.separation import DEFAULT_MIN_POINTS, DEFAULT_MIN_SEPARATION, thin_front
from prefenvs.elmap.synthetic import synthetic_demo
from prefenvs.envs.actions import discrete_action, reset_options
from prefenvs.envs.option_selection.presenters import OPTIONS_PER_SCREEN, Presenter, make_presenter

BROAD, REFINED = 0, 1
SCREEN_NAMES = ("broad", "refined")
BACK = OPTIONS_PER_SCREEN  # action index of "back"
RESET_OPTIONS = ("demonstration", "gripper", "front", "task", "start", "end", "targets",
                 "forget")
"""The keys ``OptionSelectionEnv.reset(options=...)`` takes."""


class OptionSelectionEnv(gym.Env):
    """Multi-objective option-selection environment (MO-Gymnasium conventions).

    ## Observation Space
    ``Dict``: ``options`` Box(0, 1, (3, 3), float32), the preference coordinates of the three
    options shown (rows: options; columns: SSE, angular, jerk, normalized over the front);
    ``screen`` Discrete(2) (0 broad, 1 refined); ``estimate`` Box(0, 1, (3,), float32), the
    current preference estimate (the cube's centre until there is one, see
    ``info["has_estimate"]``); ``executions`` Discrete(executions + 1), executions so far.

    ## Action Space
    Discrete(4): 0..2 choose that option; 3 go back from the refined screen to the broad one
    (on the broad screen "back" does nothing and ``info["invalid_action"]`` is True;
    ``info["action_mask"]`` tells which actions are valid). A bool is refused (``True`` is
    not option 1).

    ## Rewards
    A vector (3,): the negated normalized objectives of the executed reproduction, zeros on
    screen changes; ``reward_space`` is Box(-1, 0, (3,)).

    ## Episode End
    Terminates after ``executions`` executions; stepping afterwards raises until reset.

    ## Info
    ``query`` (an :class:`oracles.Choice` for teachers), ``front_indices`` (3,), ``weights``
    (3, 5), ``objectives`` (3, 3) raw, ``preference`` (3, 3), ``reproductions`` (3, n, d),
    ``demonstration`` (n, d), ``screen`` name, ``estimate`` (or None), ``executed`` (front
    index, on executions), ``task``, ``key_points`` (k,) and ``targets`` (k, d), where the
    key points are held (the demonstration's unless the task moved them).

    ## Arguments
    demonstration: (n, d) array, a demonstration file path, or ``None`` for the bundled
    generated reaching demonstration. presenter: ``"infogain"`` (default: no worse than the
    paper's on every kind of simulated user, see ``bench/preference_recovery.py``), ``"paper"``
    (the paper's) or a :class:`prefenvs.envs.option_selection.presenters.Presenter`.
    executions: executions per session (5).
    front_kwargs: keyword arguments of :func:`prefenvs.elmap.pareto_front` (defaults:
    n_evals=1000, pop_size=100, seed=0). cache_dir: folder where fronts are cached as .npz
    (fronts are always cached in memory). presenter_kwargs: passed to the presenter by name.
    key_points: ``"paper"`` (start, end and per-axis extrema in Cartesian space, the paper's
    set, default), ``"ends"`` (start and end only, our departure) or node indices, see
    :func:`prefenvs.elmap.keypoints.named_key_points`. min_separation: floor of the visible
    difference between any two options of the front the user chooses in (fraction of the
    demonstration's extent, default 0.02; 0 shows the whole front as the paper does) and
    min_points: fewest front points kept by that thinning, see
    :func:`prefenvs.elmap.separation.thin_front`. Every screen then shows options that differ
    by at least ``front.min_separation``. gripper: the demonstration's gripper signal, an
    array (n,), or, when ``demonstration`` is a file, its channel (a column, or an array /
    dataset / struct field name, see :func:`prefenvs.elmap.load_gripper`); its open/close
    events become key points, which also move with a new start and end. front: a
    precomputed front (a :class:`prefenvs.elmap.ParetoFront`, or the path of the ``front.npz``
    that ``prefenvs front`` writes), used instead of computing one; its demonstration is the
    env's (``demonstration`` may then be left out, and when given must be the same) and its
    key points are the front's; it is thinned to ``min_separation`` as a computed one is.
    ``front_kwargs`` and ``key_points`` then apply only to other demonstrations.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        demonstration: np.ndarray | str | Path | None = None,
        presenter: str | Presenter = "infogain",
        executions: int = 5,
        front_kwargs: dict[str, Any] | None = None,
        cache_dir: str | Path | None = None,
        task: str = "task-0",
        render_mode: str | None = None,
        presenter_kwargs: dict[str, Any] | None = None,
        key_points: str | Sequence[int] = DEFAULT_KEY_POINTS,
        min_separation: float = DEFAULT_MIN_SEPARATION,
        min_points: int = DEFAULT_MIN_POINTS,
        gripper: np.ndarray | int | str | None = None,
        front: ParetoFront | str | Path | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if int(executions) != executions or executions < 1:
            raise ValueError(f"executions must be a positive integer, got {executions}")
        if not (np.isfinite(min_separation) and min_separation >= 0):
            raise ValueError(f"min_separation must be a finite number >= 0, got {min_separation}")
        if int(min_points) != min_points or min_points < OPTIONS_PER_SCREEN:
            raise ValueError(f"min_points must be an integer >= 3, got {min_points}")
        check_key_point_set(key_points, "key_points")
        self.key_points = key_points if isinstance(key_points, str) else tuple(
            int(k) for k in key_points)
        self.min_separation = float(min_separation)
        self.min_points = int(min_points)
        self.render_mode = render_mode
        self.presenter = make_presenter(presenter, **(presenter_kwargs or {}))
        self.n_executions = int(executions)
        self.front_kwargs = {"n_evals": 1000, "pop_size": 100, "seed": 0, **(front_kwargs or {})}
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        self._fronts: dict[str, ParetoFront] = {}
        self.observation_space = spaces.Dict(
            {
                "options": spaces.Box(0.0, 1.0, (OPTIONS_PER_SCREEN, 3), np.float32),
                "screen": spaces.Discrete(2),
                "estimate": spaces.Box(0.0, 1.0, (3,), np.float32),
                "executions": spaces.Discrete(self.n_executions + 1),
            }
        )
        self.action_space = spaces.Discrete(OPTIONS_PER_SCREEN + 1)
        self.reward_space = spaces.Box(-1.0, 0.0, (3,), np.float32)
        self.reward_dim = 3
        self.task = task
        # precomputed fronts, each with its thinned version once one was needed
        self._given: list[list[ParetoFront | None]] = []
        given = self._given_front(front, demonstration)
        self.demo, self.gripper = self._load(
            given.demo if given is not None and demonstration is None else demonstration, gripper)
        if given is not None:
            check_front(given, self.demo)
            self.demo = given.demo  # the same points (within 1e-9 of the extent), exactly
        self.front: ParetoFront | None = None
        self.targets: np.ndarray | None = None
        self._done = True

    # ----------------------------------------------------------------- set-up
    @staticmethod
    def _load(demonstration: np.ndarray | str | Path | None,
              gripper: np.ndarray | int | str | None) -> tuple[np.ndarray, np.ndarray | None]:
        """The demonstration (n, d) and its gripper signal (n,) or None."""
        if isinstance(gripper, (int, np.integer, str)) and not isinstance(gripper, bool):
            if not isinstance(demonstration, (str, Path)):
                raise ValueError("gripper names a channel of a demonstration file; with an "
                                 "array demonstration pass the gripper signal as an array (n,)")
            return load_demonstration_and_gripper(demonstration, gripper)
        if demonstration is None:
            demo = synthetic_demo("reach", n=200, noise=0.002, seed=0)
        elif isinstance(demonstration, (str, Path)):
            demo = load_demonstration(demonstration)
        else:
            demo = validate_demonstration(demonstration)
        if gripper is None:
            return demo, None
        signal = np.asarray(gripper, dtype=np.float64)
        if signal.shape != (demo.shape[0],):
            raise ValueError(f"gripper must hold one value per demonstration point, shape "
                             f"({demo.shape[0]},), got {signal.shape}")
        if not np.all(np.isfinite(signal)):
            raise ValueError("gripper must be finite (no NaN or inf)")
        return demo, signal

    def _given_front(self, front: ParetoFront | str | Path | None,
                     demonstration: Any) -> ParetoFront | None:
        """A precomputed front, loaded and checked, remembered for its demonstration."""
        if front is None:
            return None
        if isinstance(front, (str, Path)):
            front = ParetoFront.load(front)  # checks the file (format, objectives, NaN)
        elif isinstance(front, ParetoFront):
            check_front(front)
        else:
            raise ValueError(f"front must be a ParetoFront, a front.npz path or None, got "
                             f"{type(front).__name__}")
        if len(front) < OPTIONS_PER_SCREEN:
            raise ValueError(f"front has {len(front)} points; at least 3 are needed for a screen")
        if not any(entry[0] is front for entry in self._given):
            self._given = [e for e in self._given if not np.array_equal(e[0].demo, front.demo)]
            self._given.append([front, None])
        return front

    def raw_front(self, demo: np.ndarray, gripper: np.ndarray | None = None) -> ParetoFront:
        """The front this env computes for ``demo`` before thinning (``front_kwargs``).

        Args:
            demo: a demonstration, shape (n, d).
            gripper: its gripper signal, shape (n,), or None.

        Returns:
            The front, unthinned (:meth:`front_for` thins it).
        """
        demo = validate_demonstration(demo)
        events = np.zeros(0, np.int64) if gripper is None else gripper_events(gripper)
        keys = named_key_points(demo, self.key_points, gripper=gripper)
        if not isinstance(self.key_points, str):
            keys = np.union1d(keys, events)
        return pareto_front(demo, key_points=keys, gripper_key_points=events,
                            **self.front_kwargs)

    def front_for(self, demo: np.ndarray) -> ParetoFront:
        """The front this env lets a user choose in for ``demo``, thinned to ``min_separation``.

        A precomputed front of ``demo`` (``front``) if there is one, else computed (and cached).
        Pass it as ``front`` to other envs of the same settings (the presenters of one study)
        to compute and thin it once.
        """
        for entry in self._given:
            given = entry[0]
            assert given is not None
            if given.demo.shape == demo.shape and np.array_equal(given.demo, demo):
                if given.min_separation >= self.min_separation or (
                        given.min_separation > 0 and len(given) <= self.min_points):
                    # thinned already: to this floor, or to the fewest points thinning keeps
                    # (thinning it again would keep every point)
                    return given
                if entry[1] is None:
                    entry[1] = thin_front(given, self.min_separation, self.min_points)
                return entry[1]
        events = np.zeros(0, np.int64) if self.gripper is None else gripper_events(self.gripper)
        h = hashlib.sha256(np.ascontiguousarray(demo).tobytes())
        h.update(repr((demo.shape, sorted(self.front_kwargs.items()), self.key_points,
                       self.min_separation, self.min_points, events.tolist())).encode())
        key = h.hexdigest()[:16]
        if key in self._fronts:
            return self._fronts[key]
        path = self.cache_dir / f"front-{key}.npz" if self.cache_dir is not None else None
        if path is not None and path.is_file():
            front = ParetoFront.load(path)
        else:
            front = self.raw_front(demo, self.gripper)
            if self.min_separation > 0:
                front = thin_front(front, self.min_separation, self.min_points)
            if path is not None:
                front.save(path)
        if len(front) < OPTIONS_PER_SCREEN:
            raise ValueError(
                f"the Pareto front has {len(front)} points; at least 3 are needed for a screen"
            )
        self._fronts[key] = front
        return front

    # ------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start a session (a task).

        Args:
            seed: seeds the environment (and, when the estimate is forgotten, the estimator).
            options: ``front`` (a precomputed front or its file, as in the constructor: its
                demonstration becomes the env's) or ``demonstration`` (array or path;
                default: keep the current one; with ``front``, the same one) and
                ``gripper`` (its signal or channel, as in the constructor; default: none for a
                new demonstration), ``task`` (a name), ``start`` and ``end`` (new positions,
                shape (d,), that the reproductions generalize to with the front's weights; see
                :func:`prefenvs.elmap.generalization_targets`) or ``targets`` (one position
                per key point, shape (k, d)); unset, the key points stay at the
                demonstration for this task. ``forget`` (drop the estimate: a new user). ``forget``
                defaults to True when ``seed`` is given, so that a seeded reset is fully
                reproducible, and to False otherwise, so that the estimate carries over to the
                next task as in the study.

        Raises:
            ValueError: ``options`` is not None or a dict or holds a key not in
                :data:`RESET_OPTIONS`; or a demonstration, gripper, front, start, end or
                targets option is refused (wrong shape, not finite, a front built for another
                demonstration).
        """
        options = reset_options(options, RESET_OPTIONS, "OptionSelection-v0")
        super().reset(seed=seed)
        given = self._given_front(options.get("front"), options.get("demonstration"))
        demonstration = options.get("demonstration")
        if given is not None and demonstration is None:
            demonstration = given.demo  # a front brings its demonstration
        if demonstration is not None:
            self.demo, self.gripper = self._load(demonstration, options.get("gripper"))
        elif options.get("gripper") is not None:
            raise ValueError("the gripper option comes with a new demonstration")
        if given is not None:
            check_front(given, self.demo)
            self.demo = given.demo
        self.task = str(options.get("task", self.task))
        if options.get("forget", seed is not None):
            self.presenter.forget(np.random.default_rng(self.np_random.integers(2**63)))
        self.front = self.front_for(self.demo)
        self.targets = self._task_targets(options)
        self._preference = self.front.preference
        self.presenter.new_task(self._preference)
        self.executions = 0
        self._done = False
        self._show(BROAD, self.presenter.broad(self.np_random))
        return self._obs(), self._info()

    def step(self, action):
        """Choose an option (0..2) or go back (3); see the class docstring.

        Raises:
            RuntimeError: before :meth:`reset`, or after the session ended.
            ValueError: ``action`` is not an integer in [0, 3] (a bool, float, complex, NaN,
                text, an array of shape other than ()).
        """
        if self.front is None:
            raise RuntimeError("call reset() before step()")
        if self._done:
            raise RuntimeError("the session has ended (terminated); call reset() to start anew")
        action = discrete_action(action, BACK + 1, "OptionSelection-v0")
        reward = np.zeros(3, dtype=np.float32)
        extra: dict[str, Any] = {}
        if action == BACK:
            if self.screen == REFINED:
                self._show(BROAD, self._broad_shown)
            else:
                extra["invalid_action"] = True
        elif self.screen == BROAD:
            self.presenter.observe_choice(self.shown, action)
            self._broad_shown = self.shown
            pick = int(self.shown[action])
            self._show(REFINED, self.presenter.refined(pick, self.np_random))
        else:
            self.presenter.observe_choice(self.shown, action)
            executed = int(self.shown[action])
            self.presenter.observe_execution(executed)
            self.executions += 1
            reward = -self._preference[executed].astype(np.float32)
            extra["executed"] = executed
            self._done = self.executions >= self.n_executions
            self._show(BROAD, self.presenter.broad(self.np_random))
        info = self._info()
        info.update(extra)
        return self._obs(), reward, self._done, False, info

    def render(self) -> np.ndarray | None:
        """RGB frame (H, W, 3) of the options' reproductions against the demonstration."""
        if self.render_mode != "rgb_array" or self.front is None:
            return None
        from prefenvs.envs.option_selection.render import render_options

        return render_options(self.demo, self.front.reproductions(self.shown, self.targets),
                              self._preference[self.shown], SCREEN_NAMES[self.screen])

    # ------------------------------------------------------------- helpers
    def _task_targets(self, options: dict[str, Any]) -> np.ndarray | None:
        assert self.front is not None
        keys = self.front.key_points
        if options.get("targets") is not None:
            if options.get("start") is not None or options.get("end") is not None:
                raise ValueError("give targets or start/end, not both")
            targets = np.asarray(options["targets"], dtype=np.float64)
            if targets.shape != (keys.size, self.demo.shape[1]):
                raise ValueError(f"targets must hold one position per key point, shape "
                                 f"({keys.size}, {self.demo.shape[1]}), got {targets.shape}")
            if not np.all(np.isfinite(targets)):
                raise ValueError("targets must be finite (no NaN or inf)")
            return targets
        if options.get("start") is None and options.get("end") is None:
            return None
        return generalization_targets(self.demo, keys, options.get("start"), options.get("end"))

    def _show(self, screen: int, indices: np.ndarray) -> None:
        indices = np.asarray(indices, dtype=np.int64)
        if len(np.unique(indices)) != OPTIONS_PER_SCREEN:
            raise RuntimeError(f"presenter returned a screen with repeats: {indices.tolist()}")
        self.screen = screen
        self.shown = indices

    def _obs(self) -> dict[str, Any]:
        estimate = self.presenter.estimate
        est = np.full(3, 0.5) if estimate is None else np.clip(estimate, 0.0, 1.0)
        return {
            "options": self._preference[self.shown].astype(np.float32),
            "screen": self.screen,
            "estimate": est.astype(np.float32),
            "executions": self.executions,
        }

    def _info(self) -> dict[str, Any]:
        front = self.front
        assert front is not None  # reset() ran
        reproductions = front.reproductions(self.shown, self.targets)
        pref = self._preference[self.shown]
        query = Choice(
            options=tuple(
                Option(trajectory=y, objectives=front.objectives[i], preference=p,
                       weights=front.weights[i], meta={"front_index": int(i)})
                for y, i, p in zip(reproductions, self.shown, pref, strict=True)
            ),
            screen=SCREEN_NAMES[self.screen],
            allow_back=self.screen == REFINED,
            # the demonstration travels with the query so a person can judge options against it
            context={"task": self.task, "executions": self.executions,
                     "demonstration": self.demo.tolist()},
        )
        estimate = self.presenter.estimate
        return {
            "query": query,
            "screen": SCREEN_NAMES[self.screen],
            "front_indices": self.shown.copy(),
            "weights": front.weights[self.shown],
            "objectives": front.objectives[self.shown],
            "preference": pref,
            "reproductions": reproductions,
            "demonstration": self.demo.copy(),
            "estimate": None if estimate is None else estimate.copy(),
            "has_estimate": estimate is not None,
            "action_mask": np.array([1, 1, 1, int(self.screen == REFINED)], dtype=np.int8),
            "task": self.task,
            "key_points": front.key_points.copy(),
            "targets": front.demo[front.key_points] if self.targets is None
            else self.targets.copy(),
        }


def action_for(answer) -> int:
    """The environment action of a :class:`oracles.ChoiceAnswer` (its index, or back)."""
    return BACK if answer.back else int(answer.index)

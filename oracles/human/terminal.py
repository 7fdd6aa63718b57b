"""A terminal teacher: prompts for each query kind, opens the rendered clips, reads keys."""

from __future__ import annotations

import os
import sys
import tempfile
import webbrowser
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np

from oracles.human.ids import check_labeller, teacher_id
from oracles.human.objectives import format_objectives, objective_rows
from oracles.human.render import Renderer, ensure_media
from oracles.queries import (
    Choice,
    ChoiceAnswer,
    Comparison,
    ComparisonAnswer,
    Ranking,
    RankingAnswer,
    Rating,
    RatingAnswer,
    check_answer,
    shows_segments,
)

__all__ = ["TerminalTeacher", "open_in_browser", "plot_choice"]

_SCALE = ("each objective on the front's scale, 0 = the best option on the front, 1 = the worst "
          "(lower is better), its raw value in brackets")
_COMPARISON_KEYS = {"1": 0.0, "l": 0.0, "2": 1.0, "r": 1.0, "=": 0.5, "e": 0.5, "s": None}


def open_in_browser(path: Path) -> None:
    """Open a file with the desktop's default viewer (through :mod:`webbrowser`)."""
    webbrowser.open(path.resolve().as_uri())


def plot_choice(query: Choice | Ranking, path: str | os.PathLike[str]) -> Path:
    """Save a PNG of a choice's (or ranking's) options against the demonstration.

    The plot is 3-D when d >= 3.

    Args:
        query: the choice; ``context["demonstration"]`` (a list of (n, d) points), when given,
            is drawn as a dashed black line.
        path: the PNG to write.

    Returns:
        The path written.
    """
    from matplotlib.figure import Figure

    d = query.options[0].trajectory.shape[1]
    fig = Figure(figsize=(6, 5), dpi=100)
    ax = fig.add_subplot(projection="3d" if d >= 3 else None)
    lines = [(f"option {i + 1}", opt.trajectory, {}) for i, opt in enumerate(query.options)]
    demo = query.context.get("demonstration")
    if isinstance(demo, list) and demo:
        lines.insert(0, ("demonstration", np.asarray(demo, float), {"color": "k", "ls": "--"}))
    for name, traj, style in lines:
        if d >= 2:
            cols = [traj[:, j] for j in range(min(d, 3))]
        else:
            cols = [np.arange(len(traj)), traj[:, 0]]
        ax.plot(*cols, label=name, **style)
    ax.legend(fontsize=7)
    ax.set_title(f"{query.screen} screen" if isinstance(query, Choice) else "rank the options",
                 fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


class TerminalTeacher:
    """A person answering at a terminal: one prompt per query, one key (and Enter) per answer.

    Implements :class:`~oracles.protocols.ChoiceTeacher`, :class:`~oracles.protocols.RatingTeacher`,
    :class:`~oracles.protocols.ComparisonTeacher` and :class:`~oracles.protocols.RankingTeacher`.
    ``o`` writes the query's clips (videos, or a plot of the options) and opens them; ``o``
    again replays. Invalid keys are explained and asked again. Put it behind
    :class:`~oracles.labels.recording.RecordingTeacher` so that every answer is committed to a
    label store before the learner sees it.

    Args:
        input: where keys are read from (default ``sys.stdin``).
        output: where prompts go (default ``sys.stdout``).
        media_root: folder for the rendered clips; None makes a temporary one.
        render: real frames for the clips (see :func:`oracles.human.render.ensure_media`);
            None draws trajectory plots.
        open_media: called with each clip's path on ``o``; the default opens it in the desktop's
            viewer; None only prints the paths.
        ask_reason: after a comparison, also ask for an optional reason (MOSAIC uses it).
        labeller: who answers (1-64 letters, digits or ``_.@+-``); recorded as
            :attr:`teacher_id` ``human:<labeller>`` by a
            :class:`~oracles.labels.recording.RecordingTeacher` around this teacher.

    Raises:
        ValueError: if ``labeller`` is not a valid labeller id.
    """

    def __init__(
        self,
        *,
        input: IO[str] | None = None,
        output: IO[str] | None = None,
        media_root: str | os.PathLike[str] | None = None,
        render: Renderer | None = None,
        open_media: Callable[[Path], None] | None = open_in_browser,
        ask_reason: bool = True,
        labeller: str = "terminal",
    ):
        self.labeller = check_labeller(labeller)
        """The person's labeller id."""
        self.input = input
        self.output = output
        self.media_root = Path(media_root) if media_root is not None else None
        self.render = render
        self.open_media = open_media
        self.ask_reason = ask_reason

    @property
    def teacher_id(self) -> str:
        """The id the answers are recorded under: ``human:<labeller>``."""
        return teacher_id(self.labeller)

    # ------------------------------------------------------------------------------- i/o
    def _write(self, text: str) -> None:
        out = self.output if self.output is not None else sys.stdout
        out.write(text)
        out.flush()

    def _read(self, prompt: str) -> str:
        self._write(prompt)
        line = (self.input if self.input is not None else sys.stdin).readline()
        if not line:
            raise EOFError("the terminal closed before the teacher answered")
        return line.strip()

    def _media_base(self) -> Path:
        if self.media_root is None:
            self.media_root = Path(tempfile.mkdtemp(prefix="prefenvs-terminal-"))
        return self.media_root / "terminal"

    def _open(self, query: Choice | Rating | Comparison | Ranking) -> None:
        if isinstance(query, (Choice, Ranking)) and not shows_segments(query):
            png = Path(f"{self._media_base()}.media") / f"{query.query_id}.png"
            paths = [plot_choice(query, png)]
        else:
            paths = list(ensure_media(self._media_base(), query, self.render).values())
        for path in paths:
            self._write(f"  clip: {path}\n")
            if self.open_media is not None:
                self.open_media(path)

    # --------------------------------------------------------------------------- queries
    def compare(self, query: Comparison) -> ComparisonAnswer:
        """Ask which of two segments is better: 1 left, 2 right, = equal, s skip."""
        T, d = query.seg0.shape
        self._write(
            f"\nComparison {query.query_id}: two segments of {T} steps x {d}\n"
            "  [1] left better  [2] right better  [=] equal  [s] skip  [o] open/replay clips\n"
        )
        while True:
            key = self._read("comparison> ").lower()
            if key == "o":
                self._open(query)
            elif key in _COMPARISON_KEYS:
                break
            else:
                self._write(f"  unknown key {key!r}: type 1, 2, =, s or o, then Enter\n")
        text = self._read("reason (optional, Enter for none)> ") if self.ask_reason else ""
        return ComparisonAnswer(_COMPARISON_KEYS[key], text=text or None)

    def rate(self, query: Rating) -> RatingAnswer:
        """Ask for stars on the query's scale."""
        lo, hi = query.scale
        T, d = query.rollout.shape
        self._write(
            f"\nRating {query.query_id}: one roll-out of {T} steps x {d}\n"
            f"  [{lo}-{hi}] stars  [o] open/replay clip\n"
        )
        while True:
            key = self._read("stars> ").lower()
            if key == "o":
                self._open(query)
                continue
            try:
                stars = int(key)
            except ValueError:
                stars = None
            if stars is not None and lo <= stars <= hi:
                return RatingAnswer(stars)
            self._write(
                f"  {key!r} is not a number of stars: type a whole number from {lo} to {hi}\n"
            )

    def _list_options(self, query: Choice | Ranking) -> str:
        """Write one line per option; return what ``o`` opens."""
        for i, opt in enumerate(query.options):
            if shows_segments(query):
                T, d = opt.trajectory.shape
                title = f'"Option {i + 1}"'  # the clip's own title: one numbering
                self._write(f"  [{i + 1}] segment of {T} steps x {d} (clip titled {title})\n")
            else:  # named and on the front's scale, as the page shows them
                self._write(f"  [{i + 1}] {format_objectives(objective_rows(query, opt))}\n")
        return "open/replay the clips" if shows_segments(query) else "open a plot of the options"

    def choose(self, query: Choice) -> ChoiceAnswer:
        """Ask for an option (1..k), or b to go back when allowed."""
        k = len(query.options)
        what = "the segment you like best" if shows_segments(query) else _SCALE
        self._write(f"\nChoice {query.query_id} ({query.screen} screen), {what}:\n")
        opens = self._list_options(query)
        back = "  [b] back" if query.allow_back else ""
        self._write(f"  [1-{k}] choose{back}  [o] {opens}\n")
        while True:
            key = self._read("choice> ").lower()
            if key == "o":
                self._open(query)
                continue
            if key == "b" and query.allow_back:
                return ChoiceAnswer(None, back=True)
            if key.isdigit() and 1 <= int(key) <= k:
                return ChoiceAnswer(int(key) - 1)
            hint = ", or b to go back" if query.allow_back else ""
            self._write(f"  {key!r} is not an option: type a number from 1 to {k}{hint}\n")

    def rank(self, query: Ranking) -> RankingAnswer:
        """Ask for an order of the options, best first: ``3 1 2`` (``3=1 2`` ties 3 and 1).

        A partial ranking (``query.complete`` False) may stop early (``3``: 3 best, the rest
        tied below); ties only where ``query.ties``.
        """
        k = len(query.options)
        what = "segments" if shows_segments(query) else f"options; {_SCALE}"
        self._write(f"\nRanking {query.query_id}: order {k} {what}, best first:\n")
        opens = self._list_options(query)
        rules = ("every option" if query.complete else "at least the best option") + (
            ", '=' between tied options" if query.ties else ", no ties")
        self._write(f"  type the option numbers best first ({rules}), e.g. "
                    f"{' '.join(str(i) for i in range(k, 0, -1))}  [o] {opens}\n")
        while True:
            key = self._read("ranking> ").strip().lower()
            if key == "o":
                self._open(query)
                continue
            try:
                tiers = [[int(x) - 1 for x in tier.split("=")]
                         for tier in key.replace(",", " ").split()]
                answer = RankingAnswer(tiers=tiers)
                check_answer(query, answer)
                return answer
            except ValueError as exc:
                self._write(f"  {key!r} is not an order of options 1..{k}: {exc}\n")

    def __repr__(self) -> str:
        return f"TerminalTeacher(labeller={self.labeller!r}, media_root={self.media_root!r})"

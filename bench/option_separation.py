"""Benchmark: can a person tell the options of a screen apart?

Run: ``nice python bench/option_separation.py [--users 20] [--rail ../shared/data/rail]
[--variants ...] [--csv bench/results/option_separation.csv]``.

For the bundled reaching demonstration and RAIL REACHING, PUSHING and PRESSING demonstrations
(file 1, user 0), and for each preference-space variant, it runs sessions of simulated users
(p* uniform in the cube, Luce temperature 0.05) with both presenters and measures, on every
screen shown, the smallest visible difference between its three options (largest node-wise gap
as a fraction of the demonstration's bounding-box diagonal, see
:mod:`prefenvs.elmap.separation`). Also the front's size and its largest deviation from the
demonstration. Variants:

- ``paper-whole``: the paper's key points (start, end, per-axis extrema), log10 weights in
  [1e-6, 1e6], whole front (the environment before issue 14);
- ``paper-box``: the paper's key points, the paper's linear box [0, 1e10], whole front;
- ``ends-whole``: start and end only (our departure), log10 box, whole front;
- ``ends-thinned``: start and end only, log10 box, front thinned to a 0.02 floor;
- ``default``: the paper's key points, log10 box, front thinned to a 0.02 floor (the default).

Each row is printed as a markdown table row and written to ``--csv`` (``tools/results_tables.py``
makes the docs' table from it).
"""

from __future__ import annotations

import argparse
import csv
import time
import warnings
from pathlib import Path

import numpy as np

from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.elmap.demos import load_demonstration
from prefenvs.elmap.separation import demo_extent, min_pairwise_difference, visible_difference
from prefenvs.elmap.synthetic import synthetic_demo
from prefenvs.envs.option_selection.env import OptionSelectionEnv, action_for
from prefenvs.envs.option_selection.presenters import make_presenter

RAIL = Path(__file__).resolve().parents[2] / "shared" / "data" / "rail"
VARIANTS = {
    "paper-whole": {"key_points": "paper", "min_separation": 0.0, "front_kwargs": {}},
    "paper-box": {"key_points": "paper", "min_separation": 0.0,
                  "front_kwargs": {"weight_scale": "linear"}},
    "ends-whole": {"key_points": "ends", "min_separation": 0.0, "front_kwargs": {}},
    "ends-thinned": {"key_points": "ends", "min_separation": 0.02, "front_kwargs": {}},
    "default": {"key_points": "paper", "min_separation": 0.02, "front_kwargs": {}},
}
PRESENTERS = ("paper", "infogain")


def screens_separation(demo: np.ndarray, variant: dict, users: int,
                       seed: int = 0) -> tuple[dict[str, np.ndarray], object]:
    """Per presenter, the smallest option difference of every screen of ``users`` sessions;
    and the front (computed once, shared by the presenters)."""
    env = OptionSelectionEnv(demo, key_points=variant["key_points"],
                             min_separation=variant["min_separation"],
                             front_kwargs=variant["front_kwargs"])
    extent = demo_extent(demo)
    out = {}
    for presenter in PRESENTERS:
        env.presenter = make_presenter(presenter)
        rng = np.random.default_rng(seed)
        seps = []
        for u in range(users):
            user = PreferenceSpaceUser(rng.uniform(0, 1, 3), temperature=0.05, seed=u)
            _, info = env.reset(seed=seed * 1000 + u)
            done = False
            while not done:
                seps.append(min_pairwise_difference(info["reproductions"], extent))
                _, _, done, _, info = env.step(action_for(user.choose(info["query"])))
        out[presenter] = np.array(seps)
    return out, env.front


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--users", type=int, default=20)
    parser.add_argument("--rail", type=Path, default=RAIL)
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--demos", nargs="+", default=None,
                        help="only these demonstrations (e.g. 'bundled reach' 'RAIL PUSHING/1')")
    parser.add_argument("--csv", type=Path, default=None,
                        help="also write the rows here (appended to an existing file)")
    args = parser.parse_args()
    demos = {"bundled reach": synthetic_demo("reach", n=200, noise=0.002, seed=0)}
    for task in ("REACHING", "PUSHING", "PRESSING"):
        path = args.rail / task / "1.mat"
        if path.is_file():
            demos[f"RAIL {task}/1"] = load_demonstration(path, n=200)
    if args.demos is not None:
        demos = {k: v for k, v in demos.items() if k in args.demos}
    start = time.perf_counter()
    print("| demo | variant | front points | floor | front's max deviation | presenter | "
          "screens | min | 5th pct | median | screens < 0.02 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    if args.csv is not None and args.csv.is_file():
        with open(args.csv, newline="") as f:
            rows = list(csv.DictReader(f))
    for name, demo in demos.items():
        for vname in args.variants:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                by_presenter, front = screens_separation(demo, VARIANTS[vname], args.users)
            dev = visible_difference(front.reproductions(), demo, demo_extent(demo)).max()
            for presenter, seps in by_presenter.items():
                row = {"demo": name, "variant": vname, "key_points": VARIANTS[vname]["key_points"],
                       "front_points": len(front), "floor": float(front.min_separation),
                       "max_deviation": float(dev), "presenter": presenter,
                       "screens": len(seps), "min": float(seps.min()),
                       "p5": float(np.percentile(seps, 5)), "median": float(np.median(seps)),
                       "below_0.02": float(np.mean(seps < 0.02)), "users": args.users}
                rows.append(row)
                print(f"| {name} | {vname} | {len(front)} | {row['floor']:.4f} | {dev:.3f} | "
                      f"{presenter} | {len(seps)} | {row['min']:.4f} | {row['p5']:.4f} | "
                      f"{row['median']:.4f} | {row['below_0.02']:.2f} |", flush=True)
                if args.csv is not None:
                    args.csv.parent.mkdir(parents=True, exist_ok=True)
                    with open(args.csv, "w", newline="") as f:
                        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
                        writer.writeheader()
                        writer.writerows(rows)
    print(f"wall time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()

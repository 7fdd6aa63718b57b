#!/usr/bin/env python
"""Where one SAC training step's time goes: torch.profiler over FastSAC's step and SB3's.

    taskset -c 0 python bench/sac_step_profile.py [--tasks buttonpress pendulum] [--steps 20]
        [--out bench/results/sac_step_profile.csv]

For each case of ``bench/sac_step_speed.py`` (the same models: B-Pref's SAC on button-press,
SB3's on Pendulum), ``--steps`` one-update ``train`` calls per path run under
``torch.profiler`` (CPU, one thread). Each ATen operator's self time is put in a group: under
an optimizer step, Adam (its kernels; the ``Optimizer.step`` record's own time is its Python);
under autograd's backward nodes, autograd (SB3's step); else by name (matrix products, fused
linear + ReLU, copies and allocation, random draws, element-wise and the rest). What the
operators do not account for is Python (the step's own code, SB3's replay sampling, the
logger) plus the profiler's own cost per operator, measured beside it. The operator calls per
step are its dispatches from Python (kernel launches). Also printed: the step's wall time
without the profiler.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from collections import Counter, defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

GROUPS = (
    ("matrix products", ("aten::mm", "aten::addmm", "aten::bmm", "aten::matmul",
                         "aten::linear", "aten::baddbmm")),
    ("fused linear + ReLU (oneDNN)", ("mkldnn::_linear_pointwise",)),
    ("copies, casts, allocation", ("aten::copy_", "aten::to", "aten::_to_copy", "aten::empty",
                                   "aten::empty_like", "aten::zeros", "aten::zeros_like",
                                   "aten::cat", "aten::stack", "aten::clone", "aten::as_strided",
                                   "aten::resize_", "aten::fill_", "aten::zero_",
                                   "aten::lift_fresh", "aten::detach", "aten::alias",
                                   "aten::t", "aten::transpose", "aten::slice",
                                   "aten::select", "aten::view", "aten::reshape",
                                   "aten::expand", "aten::split", "aten::chunk",
                                   "aten::unsqueeze", "aten::squeeze", "aten::index",
                                   "aten::_reshape_alias", "aten::narrow")),
    ("random draws", ("aten::normal_",)),
)


def _is_backward_node(name: str) -> bool:
    return name.endswith(("Backward0", "Backward1", "Backward2")) or name.startswith(
        "autograd::engine")


def group_of(event) -> str:
    """The group of a profiler event: by its ancestors (inside an optimizer step, inside
    autograd's backward), else by its operator's name."""
    name = event.name
    if name.startswith("Optimizer."):
        return "Adam: Python of Optimizer.step (3 optimizers)"
    if _is_backward_node(name):
        return "autograd: backward nodes' own time"
    parent = event.cpu_parent
    while parent is not None:
        if parent.name.startswith("Optimizer."):
            return "Adam: kernels"
        if _is_backward_node(parent.name):
            return "autograd: operators of the backward pass"
        parent = parent.cpu_parent
    for group, prefixes in GROUPS:
        if any(name == p or name.startswith(p) for p in prefixes):
            return group
    if name.startswith("aten::"):
        return "element-wise, reductions, other ATen"
    return "other (" + name.split("::")[0] + ")"


def profile_path(model, steps: int) -> tuple[dict[str, float], int, float, Counter]:
    """Self time per group (s), operator calls, wall time (s) of ``steps`` profiled steps."""
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU]) as prof:
        start = time.perf_counter()
        for _ in range(steps):
            model.train(1, model.batch_size)
        wall = time.perf_counter() - start
    groups: dict[str, float] = defaultdict(float)
    calls = 0
    top: Counter = Counter()
    for event in prof.events():
        if event.name.startswith("ProfilerStep"):
            continue
        groups[group_of(event)] += event.self_cpu_time_total * 1e-6
        top[event.name] += event.self_cpu_time_total * 1e-6
        if event.cpu_parent is None:
            calls += 1  # a dispatch from Python (nested ones run inside it)
    return groups, calls, wall, top


def profiler_cost(n: int = 20000) -> float:
    """Seconds the profiler adds per operator call (tiny adds, with and without it)."""
    import torch
    from torch.profiler import ProfilerActivity, profile

    x = torch.zeros(4)

    def run() -> float:
        start = time.perf_counter()
        for _ in range(n):
            x.add_(1.0)
        return time.perf_counter() - start

    run()
    bare = run()
    with profile(activities=[ProfilerActivity.CPU]):
        profiled = run()
    return max(profiled - bare, 0.0) / n


def main() -> None:
    from sac_step_speed import build, cases, networks, write_csv

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    all_cases = cases()
    parser.add_argument("--tasks", nargs="+", choices=sorted(all_cases),
                        default=["buttonpress", "pendulum"])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--out", type=Path, default=HERE / "results" / "sac_step_profile.csv")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    warnings.filterwarnings("ignore")
    per_op = profiler_cost()
    print(f"torch {torch.__version__}, 1 thread, load {os.getloadavg()[0]:.2f}; profiler cost "
          f"{per_op * 1e6:.1f} us per operator call\n")
    rows = []
    for name in args.tasks:
        case = all_cases[name]
        models = {"SB3 step": build(case, "sb3"), "FastSAC float32": build(case, "fast")}
        arch = networks(models["SB3 step"])
        for path, model in models.items():
            unprofiled = time.perf_counter()
            for _ in range(args.steps):
                model.train(1, model.batch_size)
            unprofiled = (time.perf_counter() - unprofiled) / args.steps
            groups, calls, wall, top = profile_path(model, args.steps)
            ms = {g: v / args.steps * 1e3 for g, v in groups.items()}
            step_ms = wall / args.steps * 1e3
            ops_ms = sum(ms.values())
            ms["Python and the profiler (wall - operators)"] = step_ms - ops_ms
            print(f"{case.task}, {case.policy}, {arch}, batch {model.batch_size}, {path}: "
                  f"{unprofiled * 1e3:.1f} ms per step unprofiled, {step_ms:.1f} ms profiled, "
                  f"{calls / args.steps:.0f} operator calls per step (profiler cost about "
                  f"{calls / args.steps * per_op * 1e3:.1f} ms of it)\n")
            print("| group | ms per step | share of the profiled step |")
            print("|---|---|---|")
            for g, v in sorted(ms.items(), key=lambda kv: -kv[1]):
                print(f"| {g} | {v:.2f} | {v / step_ms:.1%} |")
                rows.append({"task": case.task, "policy": case.policy, "networks": arch,
                             "batch": model.batch_size, "path": path, "group": g,
                             "ms_per_step": v, "share": v / step_ms,
                             "step_ms_profiled": step_ms, "step_ms_unprofiled": unprofiled * 1e3,
                             "calls_per_step": calls / args.steps})
            print("\ntop operators (self ms per step): " + ", ".join(
                f"{k} {v / args.steps * 1e3:.2f}" for k, v in top.most_common(8)) + "\n")
    write_csv(args.out, rows)


if __name__ == "__main__":
    main()

"""Memory a Pareto-front search needs, estimated before it starts.

A population too large for the machine is refused with the number instead of failing mid-run.

The estimate was fitted to the peak traced allocation (``tracemalloc``, NumPy's buffers
included) of :func:`prefenvs.elmap.front.pareto_front` with ``n_evals = 2 * pop_size`` on the
bundled reaching demonstration, and bounds it from above: 26 / 176 / 389 MiB measured at
``pop_size`` 800 / 3,200 / 4,800 (n = 200 points) against 33 / 221 / 419 MiB estimated. The
quadratic term is pymoo's duplicate elimination, which compares every offspring with every
member of the population (a ``pop_size`` x ``pop_size`` float64 distance matrix and its
temporaries); the linear term is the batched elastic-map solves.
"""

from __future__ import annotations

import os

__all__ = ["available_memory_bytes", "check_front_memory", "front_memory_bytes"]

BYTES_PER_PAIR = 12.0
"""Peak bytes per (population member, offspring) pair."""
BYTES_PER_MEMBER_POINT = 170.0
"""Peak bytes per population member and demonstration point."""


def front_memory_bytes(pop_size: int, n_points: int) -> float:
    """Estimated peak memory [bytes] of a front search (``n_points``: the demo's points)."""
    return BYTES_PER_PAIR * pop_size**2 + BYTES_PER_MEMBER_POINT * n_points * pop_size


def available_memory_bytes() -> int | None:
    """Memory this process may still take [bytes], None when it cannot be read.

    Linux's ``MemAvailable``, else the physical memory.
    """
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_front_memory(pop_size: int, n_points: int, available: int | None = None) -> None:
    """Raise ValueError if a front search would need more memory than is available.

    Args:
        pop_size: population size of the meta-optimizer.
        n_points: points of the demonstration (0 to count only the population's pairs).
        available: memory to compare with [bytes]; None: :func:`available_memory_bytes`.

    Raises:
        ValueError: the estimate exceeds the available memory; the message gives both.
    """
    need = front_memory_bytes(pop_size, n_points)
    have = available_memory_bytes() if available is None else available
    if have is not None and need > have:
        raise ValueError(
            f"pop_size {pop_size} needs about {need / 2**30:.1f} GiB of memory (pymoo compares "
            f"every pair of a population: {BYTES_PER_PAIR:g} bytes x pop_size**2), more than "
            f"the {have / 2**30:.1f} GiB available; use a smaller pop_size"
        )

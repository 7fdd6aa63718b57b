"""Loading, checking and resampling demonstrations for the elastic-map skill model.

A demonstration is a float64 array of shape ``(n, d)``: ``n >= 5`` waypoints in ``d >= 1``
dimensions (positions in metres for the bundled and RAIL demonstrations). Files are read by
suffix:

========================  =====================================================================
suffix                    content
========================  =====================================================================
``.npy``                  a 2-D ``(n, d)`` array; a 3-D ``(k, n, d)`` array or a 1-D object
                          array of ``(n_i, d)`` arrays holds ``k`` demonstrations (``index``)
``.npz``                  ``key`` names the array (default: the only, or else the first one)
``.csv``, ``.txt``        numbers separated by commas or whitespace; an optional header row is
                          skipped (its names may be used in ``columns``); ``#`` lines are
                          comments
``.h5``, ``.hdf5``        ``key`` is the path of a dataset inside the file (``"demos/0/pos"``);
                          a 3-D dataset holds ``k`` demonstrations (``index``)
``.mat``                  MATLAB (``scipy.io.loadmat``, files up to v7): a struct array such as
                          the RAIL dataset's ``dataset`` (``index`` picks the element, ``key``
                          the field, default ``"pos"``), a cell array of demonstrations, or a
                          plain 2-D/3-D numeric variable
========================  =====================================================================

Every problem raises :class:`oracles.errors.DemonstrationError` with a message that names the
source (the file path, or ``"demonstration"`` for an array passed directly) and the problem.

The package's modules, one job each: :mod:`~prefenvs.elmap.demos.validation` (checking an
array), :mod:`~prefenvs.elmap.demos.resampling` (arc-length resampling),
:mod:`~prefenvs.elmap.demos.readers` (the five file readers),
:mod:`~prefenvs.elmap.demos.loading` (opening a file, picking a demonstration and columns) and
:mod:`~prefenvs.elmap.demos.gripper` (gripper channels). Import from here:
``from prefenvs.elmap.demos import load_demonstration``.
"""

from prefenvs.elmap.demos.gripper import load_demonstration_and_gripper, load_gripper
from prefenvs.elmap.demos.loading import count_demonstrations, load_demonstration
from prefenvs.elmap.demos.readers import SUPPORTED_SUFFIXES
from prefenvs.elmap.demos.resampling import resample, resample_signal
from prefenvs.elmap.demos.validation import (
    MAX_MAGNITUDE,
    MIN_EXTENT,
    MIN_POINTS,
    validate_demonstration,
)

__all__ = [
    "MAX_MAGNITUDE",
    "MIN_EXTENT",
    "MIN_POINTS",
    "SUPPORTED_SUFFIXES",
    "count_demonstrations",
    "load_demonstration",
    "load_demonstration_and_gripper",
    "load_gripper",
    "resample",
    "resample_signal",
    "validate_demonstration",
]

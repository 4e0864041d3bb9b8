"""wingbeat: the power-optimal wingbeat of a flapping bird (after Parslew 2015), from Python.

The model, the optimiser and the sweep runner of the ``wingbeat`` command, called directly (no
subprocess), with one vocabulary: every keyword is the key the results carry, units in the
name (``speed_mps``, ``climb_deg``, ``frequency_hz``, ``elevation_amplitude_deg``, ...), so a
result feeds back with no renaming:

    >>> import wingbeat
    >>> r = wingbeat.evaluate(speed_mps=13.6, frequency_hz=5.1, elevation_amplitude_deg=36,
    ...                       pronation_amplitude_deg=20, stroke_plane_deg=-10,
    ...                       extension_amplitude=1)
    >>> round(r["power_w"], 3)
    7.666
    >>> again = wingbeat.evaluate(**{k: r[k] for k in ("speed_mps", *wingbeat.KINEMATICS)})
    >>> again["power_w"] == r["power_w"]
    True

Any argument of ``evaluate``, ``trace`` and ``solve`` may be a NumPy array or a pandas column;
they broadcast and the batch is computed in Rust, in parallel, without the GIL. The model's,
the problem's and the solver's options are keywords named as in a sweep file
(``wingbeat.OPTIONS``). Bad input raises :class:`InputError` (a ``ValueError``) naming the
argument and the allowed range. Ctrl-C interrupts any call within a second.
"""

from __future__ import annotations

from ._errors import ConflictError, DatabaseError, Error, InputError
from ._common import (
    ASYMMETRY,
    DEPRECATED_NAMES,
    KINEMATICS,
    OPTIONS,
    OUTPUT_KEYS,
    PAPER_ASYMMETRY,
    TRACE_COLUMNS,
    Bird,
    Polar,
    Result,
    Table,
    __version__,
)
from .compute import SVG, Solution, Solutions, draw, evaluate, settings, solve, trace
from .sweeps import Sweep, retry, run_sweep
from .store import check, plot, pull, query, report, status, upgrade

__all__ = [
    "ASYMMETRY",
    "Bird",
    "ConflictError",
    "DatabaseError",
    "Error",
    "InputError",
    "KINEMATICS",
    "OPTIONS",
    "OUTPUT_KEYS",
    "PAPER_ASYMMETRY",
    "Polar",
    "SVG",
    "Sweep",
    "TRACE_COLUMNS",
    "check",
    "draw",
    "evaluate",
    "plot",
    "pull",
    "query",
    "report",
    "retry",
    "run_sweep",
    "settings",
    "solve",
    "status",
    "trace",
    "upgrade",
]

# The public names are the package's, wherever they are defined (tracebacks, reprs, pickles).
for _name in __all__:
    _object = globals()[_name]
    if getattr(_object, "__module__", "").startswith("wingbeat."):
        try:
            _object.__module__ = "wingbeat"
        except (AttributeError, TypeError):
            pass
for _name in ("Result", "Table", "Solution", "Solutions"):
    globals()[_name].__module__ = "wingbeat"
del _name, _object

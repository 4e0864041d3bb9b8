"""wingbeat: the power-optimal wingbeat of a flapping bird (after Parslew 2015), from Python.

The model, the optimiser and the sweep runner of the ``wingbeat`` command, called directly
(no subprocess). Units are the command line's: speeds in m/s, angles in degrees, frequencies in
Hz, powers in W. Every result is a plain ``dict`` with exactly the keys of the matching
``--json`` output, and the numbers are the command line's to the bit.

    >>> import wingbeat
    >>> r = wingbeat.evaluate(speed=13.6, frequency=5.1, elevation_amplitude=36,
    ...                       pronation_amplitude=20, stroke_plane=-10, extension_amplitude=1)
    >>> round(r["power_w"], 3)
    7.666

Bad input raises :class:`InputError` (a ``ValueError``) whose message names the argument and
the allowed range. ``solve`` and ``run_sweep`` release the GIL, and Ctrl-C raises
``KeyboardInterrupt`` within a second (an interrupted ``run_sweep`` commits what it finished and
resumes when run again).
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _wingbeat
from ._wingbeat import Bird, InputError, Polar

__all__ = [
    "Bird",
    "InputError",
    "Polar",
    "TRACE_COLUMNS",
    "evaluate",
    "query",
    "run_sweep",
    "solve",
    "trace",
]

#: The columns of a trace (``eval --trace``), in order.
TRACE_COLUMNS: Tuple[str, ...] = tuple(_wingbeat.TRACE_COLUMNS)

PathLike = Union[str, "os.PathLike[str]"]


def _call(function: Any, *args: Any) -> Any:
    """The native `function`, its argument-type errors raised as :class:`InputError` (they name
    the argument, as a refused value does)."""
    try:
        return function(*args)
    except TypeError as error:
        raise InputError(f"invalid value for {error}") from None


def _path(value: Any) -> Any:
    """A path-like argument as a string; anything else unchanged (the native side checks it)."""
    return os.fspath(value) if isinstance(value, os.PathLike) else value


def evaluate(
    speed: float,
    frequency: float,
    elevation_amplitude: float,
    pronation_amplitude: float,
    stroke_plane: float,
    extension_amplitude: float,
    climb: float = 0,
    wing_mass: Optional[float] = None,
    power: str = "point",
    induced: str = "required",
    bird: Union[None, PathLike, Bird] = None,
    polar: Union[None, PathLike, Polar] = None,
    time_steps: int = 400,
    strips: int = 32,
    negative_work_factor: float = 1.0,
    sigma_max: float = 0.0,
    lift_scale: float = 1,
    drag_scale: float = 1,
    chord_scale: float = 1,
    disc_area_scale: float = 1,
) -> Dict[str, Any]:
    """One wingbeat at one flight condition: ``wingbeat eval --json``'s object.

    Args:
        speed: flight speed, m/s (0 is hover).
        frequency: wingbeat frequency, Hz.
        elevation_amplitude: elevation amplitude Phi, degrees.
        pronation_amplitude: pronation amplitude Theta, degrees.
        stroke_plane: stroke-plane angle gamma, degrees (0 vertical, -90 horizontal).
        extension_amplitude: upstroke extension E, 0 (fully flexed) to 1 (fully extended).
        climb: climb angle, degrees (negative descends).
        wing_mass: wing mass override, kg (0 is the paper's massless case).
        power: ``"point"`` (the paper's point-mass power) or ``"distributed"`` (each strip's
            work at its own velocity; it pays the air exactly what it takes).
        induced: ``"required"`` (the induced velocity from the required force) or
            ``"iterated"`` (from the wings' own mean force, the paper's procedure).
        bird: a :class:`Bird`, a bird file's path, or ``None`` for the built-in pigeon.
        polar: a :class:`Polar`, a polar file's path, or ``None`` for the built-in one.
        time_steps, strips: the discretisation N and J.
        negative_work_factor: the cost of negative work relative to positive, 0 to 1.
        sigma_max: hand-wing circumduction at full flexion, degrees.
        lift_scale, drag_scale, chord_scale, disc_area_scale: the sensitivity factors.

    Returns:
        A dict with ``required_force_n``, ``mean_force_n``, ``residual_n`` and
        ``induced_velocity_mps`` (each ``[x, z]``), ``disc_area_m2``, ``power_w``,
        ``aerodynamic_power_w``, ``inertial_power_w``, ``min_hand_clearance_m``, the energy
        budget (``flight_power_w``, ``induced_power_w``, ``profile_power_w``,
        ``aerodynamic_work_w``, ``energy_deficit_w``) and the inputs.

    Raises:
        InputError: a value out of range (the message names the argument and the range), or a
            bird or polar file that cannot be read (its line and key).
    """
    # The hot call of a loop: straight to the native function.
    if bird is not None and not isinstance(bird, (str, Bird)):
        bird = _path(bird)
    if polar is not None and not isinstance(polar, (str, Polar)):
        polar = _path(polar)
    try:
        return _wingbeat.evaluate(
            speed, frequency, elevation_amplitude, pronation_amplitude, stroke_plane,
            extension_amplitude, climb, wing_mass, power, induced, bird, polar, time_steps,
            strips, negative_work_factor, sigma_max, lift_scale, drag_scale, chord_scale,
            disc_area_scale,
        )
    except TypeError as error:
        raise InputError(f"invalid value for {error}") from None


def trace(
    speed: float,
    frequency: float,
    elevation_amplitude: float,
    pronation_amplitude: float,
    stroke_plane: float,
    extension_amplitude: float,
    climb: float = 0,
    wing_mass: Optional[float] = None,
    power: str = "point",
    induced: str = "required",
    bird: Union[None, PathLike, Bird] = None,
    polar: Union[None, PathLike, Polar] = None,
    time_steps: int = 400,
    strips: int = 32,
    negative_work_factor: float = 1.0,
    sigma_max: float = 0.0,
    lift_scale: float = 1,
    drag_scale: float = 1,
    chord_scale: float = 1,
    disc_area_scale: float = 1,
) -> Dict[str, np.ndarray]:
    """One wingbeat step by step: ``wingbeat eval --trace``'s columns as NumPy arrays.

    The arguments are :func:`evaluate`'s. The dict has one array of ``time_steps`` values per
    column of :data:`TRACE_COLUMNS`: ``phase`` (fraction of the beat, 0 at the start of the
    downstroke), ``elevation_deg``, ``pronation_deg``, ``stroke_plane_deg``, ``extension``,
    ``circumduction_deg``, ``power_w`` (one wing's power), ``force_x_n``, ``force_y_n``,
    ``force_z_n`` (one wing's force, wind axes), ``tip_x_m``, ``tip_y_m``, ``tip_z_m`` (the wing
    tip), ``alpha_three_quarter_span_deg`` and ``profile_power_w`` (one wing's dissipation).
    """
    columns = _wingbeat.trace(
        speed, frequency, elevation_amplitude, pronation_amplitude, stroke_plane,
        extension_amplitude, climb, wing_mass, power, induced, _path(bird), _path(polar),
        time_steps, strips, negative_work_factor, sigma_max, lift_scale, drag_scale,
        chord_scale, disc_area_scale,
    )
    return {name: np.asarray(columns[name], dtype=float) for name in TRACE_COLUMNS}


def solve(
    speed: float,
    climb: float = 0,
    levels: int = 3,
    starts: Optional[Sequence[int]] = None,
    fix: Optional[Mapping[str, float]] = None,
    bounds: Optional[Mapping[str, Tuple[float, float]]] = None,
    intersection: bool = False,
    frequency_ceiling: bool = True,
    threads: int = 2,
    accuracy: float = 1e-10,
    max_evaluations: int = 400,
    restarts: int = 5,
    wing_mass: Optional[float] = None,
    power: str = "point",
    induced: str = "required",
    bird: Union[None, PathLike, Bird] = None,
    polar: Union[None, PathLike, Polar] = None,
    time_steps: int = 400,
    strips: int = 32,
    negative_work_factor: float = 1.0,
    sigma_max: float = 0.0,
    lift_scale: float = 1,
    drag_scale: float = 1,
    chord_scale: float = 1,
    disc_area_scale: float = 1,
) -> Dict[str, Any]:
    """The power-optimal wingbeat of one flight condition: ``wingbeat solve --json``'s object.

    SLSQP from every point of the start grid (3 levels per free variable: 243 starts), on
    ``threads`` threads with the GIL released; the result does not depend on ``threads``.

    Args:
        speed: flight speed, m/s.
        climb: climb angle, degrees.
        levels: start levels per free variable (3 gives 3^5 = 243 starts, 2 gives 32).
        starts: only these start indices.
        fix: variables to fix, in user units, e.g. ``{"extension_amplitude": 0.25}`` (names as
            ``frequency`` or ``frequency_hz``, ``elevation_amplitude`` or
            ``elevation_amplitude_deg``, ...).
        bounds: bounds to override, e.g. ``{"frequency_hz": (3, 9.4)}``.
        intersection: impose the wing-intersection constraint.
        frequency_ceiling: ``False`` raises the frequency bound to 40 Hz (the paper's unbounded
            hover test).
        threads: solver threads, 1 to 256.
        accuracy, max_evaluations, restarts: the solver's settings.
        The model options are :func:`evaluate`'s.

    Returns:
        A dict with ``speed_mps``, ``climb_deg``, ``global`` (the global run, or ``None``) and
        ``runs`` (every start's run: ``start_index``, ``converged``, ``reason``, ``power_w``, the
        five variables, ``class``, ``iterations``, ``evaluations``, ``value_passes``,
        ``gradient_passes``, ``residual_x_n``, ``residual_z_n``, the energy budget, and
        ``detail`` for runs that failed).

    Raises:
        InputError: a value out of range, an unknown variable name, bounds outside the physical
            range.
        KeyboardInterrupt: on Ctrl-C (the starts not yet begun are skipped).
    """
    return _call(
        _wingbeat.solve,
        speed,
        climb,
        levels,
        None if starts is None else [int(i) for i in starts],
        None if fix is None else list(dict(fix).items()),
        None if bounds is None else [(k, tuple(v)) for k, v in dict(bounds).items()],
        bool(intersection),
        bool(frequency_ceiling),
        threads,
        accuracy,
        max_evaluations,
        restarts,
        wing_mass, power, induced, _path(bird), _path(polar), time_steps, strips,
        negative_work_factor, sigma_max, lift_scale, drag_scale, chord_scale, disc_area_scale,
    )


def run_sweep(
    path: PathLike,
    db: PathLike = "wingbeat.db",
    threads: int = 2,
    progress: bool = True,
) -> Dict[str, Any]:
    """Run a sweep file into a database: what ``wingbeat sweep run`` does.

    The file is validated first (nothing is written for a bad one), expanded into jobs (or
    found expanded), and every pending job is solved on ``threads`` threads with the GIL
    released, results committed as they come. Progress goes to stderr (a bar on a terminal,
    a line every few seconds otherwise; none with ``progress=False``). On Ctrl-C the running
    solves finish, everything finished is committed, and ``KeyboardInterrupt`` is raised;
    running it again resumes.

    Args:
        path: the sweep file (TOML; docs/sweep-file.md).
        db: a SQLite file (created if missing) or a ``postgres://`` URL.
        threads: solver threads, 1 to 256.
        progress: show progress on stderr.

    Returns:
        The summary: ``sweep``, ``expanded`` (whether this run expanded it),
        ``done_this_run``, ``failed_this_run``, ``interrupted``, ``wall_time_s``, and the
        sweep's state after the run: ``done``, ``failed``, ``pending``, ``conditions``,
        ``conditions_finished``.
    """
    return _call(_wingbeat.run_sweep, _path(path), _path(db), threads, bool(progress))


def query(sql: str, db: PathLike = "wingbeat.db") -> Any:
    """A read-only SQL query: what ``wingbeat query`` does.

    A statement that writes is refused (:class:`InputError`) and changes nothing. Returns a
    ``pandas.DataFrame`` when pandas is installed (``pip install ./python[pandas]``), else a
    list of dicts, one per row.
    """
    columns, rows = _call(_wingbeat.query, sql, _path(db))
    try:
        import pandas
    except ImportError:
        return [dict(zip(columns, row)) for row in rows]
    return pandas.DataFrame(rows, columns=columns)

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

import logging
import os
import warnings
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np


class Error(Exception):
    """Something wingbeat could not do."""


class InputError(Error, ValueError):
    """A refused input: the message names the argument (or the file and key) and the allowed
    range."""


class DatabaseError(Error):
    """The database could not be opened, read or written, or holds damaged data."""


class ConflictError(Error):
    """The database already holds something else under that name (a sweep of another
    definition: pass ``replace=True``)."""


from . import _wingbeat  # noqa: E402  (the classes above are registered with it)
from ._wingbeat import Bird, Polar  # noqa: E402

_wingbeat.register_exceptions(Error, InputError, DatabaseError, ConflictError)

__version__: str = _wingbeat.__version__

__all__ = [
    "ASYMMETRY",
    "Bird",
    "ConflictError",
    "DatabaseError",
    "Error",
    "InputError",
    "KINEMATICS",
    "OPTIONS",
    "PAPER_ASYMMETRY",
    "Polar",
    "SVG",
    "Sweep",
    "TRACE_COLUMNS",
    "draw",
    "evaluate",
    "plot",
    "query",
    "report",
    "retry",
    "run_sweep",
    "settings",
    "solve",
    "status",
    "trace",
]

#: The five kinematic variables' keys, in order: what a run carries and ``evaluate`` takes.
KINEMATICS: tuple = tuple(_wingbeat.KINEMATICS)
#: The beat's asymmetry, each key's value in the paper's symmetric beat: the elevation and
#: pronation offsets (degrees) and the downstroke's share of the period. ``evaluate``,
#: ``trace`` and ``draw`` take them by keyword (the paper's values where not given), and a run
#: carries those a problem freed.
PAPER_ASYMMETRY: Dict[str, float] = dict(_wingbeat.ASYMMETRY)
#: The asymmetry's keys, in order.
ASYMMETRY: tuple = tuple(PAPER_ASYMMETRY)
#: The columns of a trace, in order.
TRACE_COLUMNS: tuple = tuple(_wingbeat.TRACE_COLUMNS)
#: Every option by key: its set (``model``, ``problem``, ``solver``), command-line flag, doc and
#: whether it may be a sweep axis.
OPTIONS: Dict[str, Dict[str, Any]] = {o["key"]: o for o in _wingbeat.OPTIONS}
#: Names of the previous release, still taken with a ``DeprecationWarning``: old -> new.
DEPRECATED_NAMES: Dict[str, str] = dict(_wingbeat.DEPRECATED_NAMES)

#: What ``evaluate``, ``trace`` and ``draw`` take to name a wingbeat (the asymmetry's keys
#: optional).
_WINGBEAT_KEYS = ("speed_mps", "climb_deg") + KINEMATICS + ASYMMETRY
_REQUIRED_KEYS = ("speed_mps", "climb_deg") + KINEMATICS

PathLike = Union[str, "os.PathLike[str]"]

_log = logging.getLogger("wingbeat")


def _pandas() -> Any:
    """pandas, or None where it is not installed."""
    try:
        import pandas
    except ImportError:
        return None
    return pandas


def _current_names(arguments: Dict[str, Any], call: str) -> Dict[str, Any]:
    """`arguments` with the previous release's names renamed, with one DeprecationWarning
    naming them."""
    renamed = []
    for old, new in DEPRECATED_NAMES.items():
        if old not in arguments:
            continue
        if arguments.get(new) is not None:
            raise InputError(f"invalid value for {old}: give {new} or {old}, not both")
        arguments[new] = arguments.pop(old)
        renamed.append(f"`{old}` is now `{new}`")
    if renamed:
        warnings.warn(
            f"wingbeat.{call}: {', '.join(renamed)}; the old names go in the next release",
            DeprecationWarning,
            stacklevel=3,
        )
    return arguments


def _options(arguments: Dict[str, Any]) -> Dict[str, Any]:
    """The options among `arguments` (paths as strings; None dropped): the native side sorts
    them into their sets and refuses an unknown one."""
    return {k: os.fspath(v) if isinstance(v, os.PathLike) else v
            for k, v in arguments.items() if v is not None}


def _wingbeat_arguments(call: str, given: Dict[str, Any], options: Dict[str, Any]) -> tuple:
    """A call's wingbeat (its `_WINGBEAT_KEYS` among `given`, the call's locals) and its other
    keywords, old names renamed."""
    arguments = _current_names(dict(options, **{k: given[k] for k in _WINGBEAT_KEYS}), call)
    return {k: arguments.pop(k) for k in _WINGBEAT_KEYS}, arguments


def _is_scalar(value: Any) -> bool:
    return np.ndim(value) == 0


def _with_paper_asymmetry(values: Dict[str, Any]) -> Dict[str, Any]:
    """`values` with each asymmetry key the paper's value where not given."""
    return {**values, **{k: paper for k, paper in PAPER_ASYMMETRY.items() if values.get(k) is None}}


def _wingbeat_table(values: Dict[str, Any]) -> tuple:
    """The wingbeats `values` name (scalars and arrays broadcast; the asymmetry the paper's
    where not given): `(packed, rows, scalar)`, packed as the native side reads it (ten columns
    of doubles, one after another)."""
    missing = [k for k in _REQUIRED_KEYS if values.get(k) is None]
    if missing:
        raise InputError(f"missing {', '.join(missing)}: a wingbeat needs {', '.join(_REQUIRED_KEYS)}")
    values = _with_paper_asymmetry(values)
    scalar = all(_is_scalar(values[k]) for k in _WINGBEAT_KEYS)
    try:
        columns = np.broadcast_arrays(*(np.asarray(values[k], dtype=float) for k in _WINGBEAT_KEYS))
    except ValueError as error:
        shapes = ", ".join(f"{k} {np.shape(values[k])}" for k in _WINGBEAT_KEYS)
        raise InputError(f"invalid value for the wingbeat's arrays: {error} ({shapes})") from None
    except TypeError as error:
        raise InputError(f"invalid value for the wingbeat: {error}") from None
    table = np.ascontiguousarray(np.stack([c.ravel() for c in columns]), dtype=np.float64)
    return table.tobytes(), table.shape[1], scalar


def _variables(values: Dict[str, Any]) -> list:
    """One wingbeat's eight variables as floats, the asymmetry the paper's where not given."""
    filled = _with_paper_asymmetry(values)
    return [float(filled[k]) for k in KINEMATICS + ASYMMETRY]


def _columns(packed: Mapping[str, bytes]) -> Dict[str, np.ndarray]:
    return {k: np.frombuffer(v, dtype=np.float64) for k, v in packed.items()}


class Table(dict):
    """A dict of columns (NumPy arrays), one row per wingbeat, where pandas is not installed;
    ``settings`` and ``version`` say what made it."""

    settings: Dict[str, Any]
    version: str


def _table(columns: Dict[str, Any], provenance: Dict[str, Any]) -> Any:
    """`columns` as a DataFrame (its ``attrs`` holding the settings and version), or a
    :class:`Table` without pandas."""
    pandas = _pandas()
    if pandas is not None:
        frame = pandas.DataFrame(columns)
        frame.attrs["settings"] = provenance
        frame.attrs["version"] = __version__
        return frame
    table = Table(columns)
    table.settings, table.version = provenance, __version__
    return table


class Result(dict):
    """One result: a dict with the keys of the command line's ``--json`` output, and
    ``settings`` (the model's, the bird's and, for a solve, the problem's and solver's) and
    ``version``, which made it."""

    settings: Dict[str, Any]
    version: str

    @classmethod
    def _made(cls, values: Mapping[str, Any], provenance: Dict[str, Any]) -> "Result":
        result = cls(values)
        result.settings, result.version = provenance, __version__
        return result


def _provenance(options: Dict[str, Any]) -> Dict[str, Any]:
    """What made a result: the model's settings (defaults filled in), the bird's name, the
    version, and the options as given (a Bird or Polar by its repr)."""
    made = _wingbeat.settings({k: v for k, v in options.items() if OPTIONS.get(k, {}).get("set", "model") == "model"})
    made["options"] = {k: v if isinstance(v, (str, int, float, bool, list, dict, tuple)) else repr(v)
                       for k, v in options.items()}
    return made


def settings(**options: Any) -> Dict[str, Any]:
    """The settings the model options make (defaults filled in), the bird's name, the version
    and the options as given: what every result records."""
    return _provenance(_options(_current_names(options, "settings")))


def evaluate(
    speed_mps: Any = None,
    frequency_hz: Any = None,
    elevation_amplitude_deg: Any = None,
    pronation_amplitude_deg: Any = None,
    stroke_plane_deg: Any = None,
    extension_amplitude: Any = None,
    climb_deg: Any = 0.0,
    *,
    elevation_offset_deg: Any = None,
    pronation_offset_deg: Any = None,
    downstroke_share: Any = None,
    threads: int = 2,
    **options: Any,
) -> Any:
    """Evaluate wingbeats: the forces, the power and its parts, and the energy budget.

    Scalars give one :class:`Result` (``eval --json``'s keys). Arrays or pandas columns for any
    argument broadcast and give a DataFrame with one row per wingbeat (a :class:`Table` of
    arrays without pandas; pairs such as ``residual_n`` become ``residual_x_n`` and
    ``residual_z_n``), computed on ``threads`` cores. The beat's asymmetry
    (``elevation_offset_deg``, ``pronation_offset_deg``, ``downstroke_share``) is the paper's
    where not given, and a result carries its keys where it is not. ``options`` are the model's
    keywords (``power``, ``induced``, ``bird``, ``polar``, ...; ``wingbeat.OPTIONS``).
    """
    values, arguments = _wingbeat_arguments("evaluate", locals(), options)
    model = _options(arguments)
    packed, rows, scalar = _wingbeat_table(values)
    provenance = _provenance(model)
    if scalar:
        one = _wingbeat.evaluate(float(values["speed_mps"]), float(values["climb_deg"]),
                                 _variables(values), model)
        return Result._made(one, provenance)
    numbers, text = _wingbeat.evaluate_table(packed, rows, threads, model)
    columns: Dict[str, Any] = _columns(numbers)
    for key, value in text.items():
        columns[key] = np.full(rows, value, dtype=object)
    return _table(columns, provenance)


def trace(
    speed_mps: Any = None,
    frequency_hz: Any = None,
    elevation_amplitude_deg: Any = None,
    pronation_amplitude_deg: Any = None,
    stroke_plane_deg: Any = None,
    extension_amplitude: Any = None,
    climb_deg: Any = 0.0,
    *,
    elevation_offset_deg: Any = None,
    pronation_offset_deg: Any = None,
    downstroke_share: Any = None,
    threads: int = 2,
    **options: Any,
) -> Any:
    """The wingbeat through its cycle: one row per time step with ``TRACE_COLUMNS`` (angles,
    the tip's path, the angle of attack, the profile power), as a DataFrame (a :class:`Table`
    without pandas). The wingbeat is given as ``evaluate`` takes it. Arrays give every wingbeat's rows one after another, with a ``wingbeat``
    column numbering the wingbeats from 0."""
    values, arguments = _wingbeat_arguments("trace", locals(), options)
    model = _options(arguments)
    packed, rows, scalar = _wingbeat_table(values)
    columns: Dict[str, Any] = _columns(_wingbeat.trace_table(packed, rows, threads, model))
    if not scalar:
        steps = len(columns[TRACE_COLUMNS[0]]) // max(rows, 1)
        columns = {"wingbeat": np.repeat(np.arange(rows), steps), **columns}
    return _table(columns, _provenance(model))


class Solution(Result):
    """The power-optimal wingbeat of one condition: ``solve --json``'s keys (``speed_mps``,
    ``climb_deg``, ``global``, the list ``runs``), with ``settings`` and ``version``."""

    @property
    def runs(self) -> Any:
        """Every start's run as a DataFrame, one row per start (a list of dicts without
        pandas); ``self["runs"]`` stays the JSON's list."""
        pandas = _pandas()
        runs = self["runs"]
        return pandas.DataFrame(runs) if pandas is not None else list(runs)

    @property
    def best(self) -> Optional[Dict[str, Any]]:
        """The global run (``self["global"]``), or None where no start converged."""
        return self["global"]


class Solutions(list):
    """The solutions of many conditions (a list of :class:`Solution`), with ``globals`` (one
    row per condition) and ``runs`` (one row per start) as tables."""

    settings: Dict[str, Any]
    version: str

    @property
    def globals(self) -> Any:
        """One row per condition: its ``speed_mps`` and ``climb_deg`` and its global run's
        keys (NaN where no start converged), as a DataFrame (a list of dicts without
        pandas)."""
        rows = []
        for s in self:
            row = {"speed_mps": s["speed_mps"], "climb_deg": s["climb_deg"]}
            row.update(s["global"] or {"power_w": float("nan")})
            rows.append(row)
        pandas = _pandas()
        return pandas.DataFrame(rows) if pandas is not None else rows

    @property
    def runs(self) -> Any:
        """Every start of every condition, with its ``speed_mps`` and ``climb_deg``."""
        rows = [dict(speed_mps=s["speed_mps"], climb_deg=s["climb_deg"], **run)
                for s in self for run in s["runs"]]
        pandas = _pandas()
        return pandas.DataFrame(rows) if pandas is not None else rows


def solve(
    speed_mps: Any = None,
    climb_deg: Any = 0.0,
    *,
    starts: Optional[Sequence[int]] = None,
    threads: int = 2,
    **options: Any,
) -> Union[Solution, Solutions]:
    """The power-optimal wingbeat of a flight condition, from every start (243 by default).

    Scalars give one :class:`Solution`; arrays (broadcast) give :class:`Solutions`, one per
    condition, in order: ``solve(speed_mps=np.arange(0, 31))`` is a power curve.
    ``options`` are the model's, the problem's (``levels``, ``fixed``, ``bounds``, ...) and the
    solver's (``accuracy``, ...) keywords. Ctrl-C stops it and raises ``KeyboardInterrupt``;
    nothing partial is returned."""
    arguments = _current_names(dict(options, speed_mps=speed_mps, climb_deg=climb_deg), "solve")
    speed, climb = arguments.pop("speed_mps"), arguments.pop("climb_deg")
    if speed is None:
        raise InputError("missing speed_mps: solve needs a flight speed (m/s)")
    try:
        speeds, climbs = np.broadcast_arrays(np.asarray(speed, dtype=float),
                                             np.asarray(climb, dtype=float))
    except (ValueError, TypeError) as error:
        raise InputError(f"invalid value for speed_mps and climb_deg: {error}") from None
    conditions = list(zip(speeds.ravel().tolist(), climbs.ravel().tolist()))
    starts_list = None if starts is None else [int(i) for i in starts]
    given = _options(arguments)
    out = _wingbeat.solve(conditions, starts_list, threads, given)
    provenance = dict(out["settings"], options=_provenance(given)["options"])
    solutions = [Solution._made(r, provenance) for r in out["results"]]
    if _is_scalar(speed) and _is_scalar(climb):
        return solutions[0]
    many = Solutions(solutions)
    many.settings, many.version = provenance, __version__
    return many


class SVG(str):
    """An SVG drawing (a string); Jupyter shows it inline."""

    def _repr_svg_(self) -> str:
        return str(self)

    def save(self, path: PathLike) -> None:
        """Writes the drawing to `path`."""
        with open(path, "w", encoding="utf-8") as file:
            file.write(self)


def draw(
    speed_mps: Any = None,
    frequency_hz: Optional[float] = None,
    elevation_amplitude_deg: Optional[float] = None,
    pronation_amplitude_deg: Optional[float] = None,
    stroke_plane_deg: Optional[float] = None,
    extension_amplitude: Optional[float] = None,
    climb_deg: float = 0.0,
    *,
    elevation_offset_deg: Optional[float] = None,
    pronation_offset_deg: Optional[float] = None,
    downstroke_share: Optional[float] = None,
    phases: int = 8,
    views: Optional[Sequence[str]] = None,
    animate: bool = False,
    slow: float = 10.0,
    solution: Optional[int] = None,
    sweep: Optional[str] = None,
    db: PathLike = "wingbeat.db",
    **options: Any,
) -> SVG:
    """Both wings drawn through the beat (``wingbeat draw``), as an :class:`SVG`.

    The wingbeat is given by its numbers (as ``evaluate`` takes them, or ``**run``), or stored:
    ``solution=`` a solution's id, or ``sweep=`` and ``speed_mps=`` (and ``climb_deg=``) for a
    sweep's global solution, read from ``db``. ``phases`` moments (1 to 64) in the ``views``
    (``front``, ``side``, ``top``), or with ``animate`` one looping animation ``slow`` times
    slower than the real beat."""
    values, arguments = _wingbeat_arguments("draw", locals(), options)
    view_list = None if views is None else [str(v) for v in views]
    if solution is not None or sweep is not None:
        given = [k for k in KINEMATICS + ASYMMETRY if values[k] is not None]
        if given or arguments:
            raise InputError(f"invalid value for {(given + list(arguments))[0]}: a stored "
                             "solution is drawn with its own kinematics and model")
        speed = None if values["speed_mps"] is None else float(values["speed_mps"])
        return SVG(_wingbeat.draw_stored(os.fspath(db), solution, sweep, speed,
                                         float(values["climb_deg"]), phases, view_list,
                                         animate, slow))
    _wingbeat_table(values)  # names what is missing
    return SVG(_wingbeat.draw(float(values["speed_mps"]), float(values["climb_deg"]),
                              _variables(values), phases, view_list,
                              animate, slow, _options(arguments)))


class Sweep:
    """A sweep defined in Python: the same definition as a sweep file (docs/sweep-file.md).

    ``grid`` maps each axis to its values (``speed_mps``, ``climb_deg`` and the option axes);
    ``speed_mps=`` and ``climb_deg=`` are shortcuts for it (``climb_deg`` is 0, level flight,
    unless given). The other keywords are options,
    sorted into the file's ``[model]``, ``[problem]`` and ``[solver]`` tables by
    ``wingbeat.OPTIONS``. ``bird`` and ``polar`` may be paths or :class:`Bird` and
    :class:`Polar` objects.

        >>> s = wingbeat.Sweep("curve", speed_mps=[4, 8, 12], levels=2, power="distributed")
        >>> s.to_dict()["problem"]
        {'levels': 2}
    """

    def __init__(
        self,
        name: str,
        grid: Optional[Mapping[str, Any]] = None,
        *,
        description: Optional[str] = None,
        bird: Union[None, PathLike, Bird] = None,
        polar: Union[None, PathLike, Polar] = None,
        **options: Any,
    ) -> None:
        self.name = name
        self.description = description
        self.grid: Dict[str, Any] = dict(grid or {})
        options = _current_names(options, "Sweep")
        for axis in ("speed_mps", "climb_deg"):
            if axis in options:
                self.grid[axis] = options.pop(axis)
        self.grid.setdefault("climb_deg", 0)
        self.grid = {k: _plain(v) for k, v in self.grid.items()}
        self.tables: Dict[str, Dict[str, Any]] = {}
        for key, value in options.items():
            if key not in OPTIONS:
                raise InputError(f"invalid value for {key}: unknown keyword; a sweep takes "
                                 f"name, grid, description, bird, polar, speed_mps, "
                                 f"climb_deg and {', '.join(OPTIONS)}")
            self.tables.setdefault(OPTIONS[key]["set"], {})[key] = _plain(value)
        self.bird = bird
        self.polar = polar

    def to_dict(self) -> Dict[str, Any]:
        """The sweep file's shape (bird and polar objects left out: they go to ``run_sweep``
        as objects; paths are kept)."""
        out: Dict[str, Any] = {"name": self.name}
        if self.description is not None:
            out["description"] = self.description
        out["grid"] = dict(self.grid)
        for table in ("model", "problem", "solver"):
            if table in self.tables:
                out[table] = dict(self.tables[table])
        for key, value in (("bird", self.bird), ("polar", self.polar)):
            if isinstance(value, (str, os.PathLike)):
                out.setdefault("model", {})[key] = os.fspath(value)
        return out

    def __repr__(self) -> str:
        return f"wingbeat.Sweep({self.to_dict()!r})"


def _plain(value: Any) -> Any:
    """NumPy arrays and scalars as lists and numbers, for the definition's JSON."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _progress_callback(progress: Any, what: str) -> Optional[Callable[[Dict[str, Any]], None]]:
    """The callable a ``progress=`` argument means: ``True`` a tqdm bar (where tqdm is
    installed, else ``logging`` at INFO on the ``wingbeat`` logger), ``False``/None nothing, or
    the caller's callable."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    if progress is not True:
        raise InputError(f"invalid value for progress: {progress!r}; allowed True, False or a "
                         "callable taking a progress record")
    try:
        from tqdm.auto import tqdm
    except ImportError:
        def log(record: Dict[str, Any]) -> None:
            _log.info("%s: %d of %d jobs (%d done, %d failed, %d skipped), %.1f jobs/s",
                      what, record["finished"], record["total"], record["done"],
                      record["failed"], record["skipped"], record["rate_per_s"] or 0.0)
        return log
    bar: Dict[str, Any] = {}

    def update(record: Dict[str, Any]) -> None:
        if "bar" not in bar:
            bar["bar"] = tqdm(total=record["total"], desc=what, unit="job")
        b = bar["bar"]
        b.n = record["finished"]
        b.set_postfix(done=record["done"], failed=record["failed"], refresh=False)
        b.refresh()
        if record["finished"] >= record["total"] or record.get("last"):
            b.close()
    return update


def _finished(report: Dict[str, Any], db: PathLike, resume: str) -> Dict[str, Any]:
    """`report`, or a KeyboardInterrupt with what was committed and how to resume."""
    if report.get("interrupted"):
        raise KeyboardInterrupt(
            f"sweep {report['sweep']} interrupted: this run committed {report['done_this_run']} "
            f"done, {report['failed_this_run']} failed and {report['skipped_this_run']} skipped "
            f"jobs; {report['pending']} are pending. Resume with {resume} (or `wingbeat sweep "
            f"run` on the same definition with --db {os.fspath(db)}); nothing committed is "
            "lost or repeated.")
    return report


def run_sweep(
    sweep: Union[PathLike, Mapping[str, Any], Sweep],
    db: PathLike = "wingbeat.db",
    *,
    replace: bool = False,
    threads: int = 2,
    progress: Any = True,
    bird: Union[None, PathLike, Bird] = None,
    polar: Union[None, PathLike, Polar] = None,
) -> Dict[str, Any]:
    """Run a sweep into ``db``, as ``wingbeat sweep run`` does: a sweep file's path, a dict
    with the file's shape, or a :class:`Sweep`. Run again, it resumes; ``replace=True``
    discards a stored sweep of the same name but another definition.

    ``progress``: ``True`` (a tqdm bar, or ``logging``), ``False``, or a callable called with a
    progress record (``finished``, ``total``, ``done``, ``failed``, ``skipped``, ``elapsed_s``,
    ``rate_per_s``, ``eta_s``, ``last``) at most four times a second, on the calling thread.
    Ctrl-C commits what finished and raises ``KeyboardInterrupt`` saying how to resume.
    Returns the run's summary and the sweep's state."""
    base = "."
    if isinstance(sweep, Sweep):
        bird = sweep.bird if bird is None and not isinstance(sweep.bird, (str, os.PathLike)) else bird
        polar = sweep.polar if polar is None and not isinstance(sweep.polar, (str, os.PathLike)) else polar
        definition: Any = sweep.to_dict()
        what = sweep.name
    elif isinstance(sweep, Mapping):
        definition = _plain(dict(sweep))
        what = str(definition.get("name", "sweep"))
    else:
        definition = os.fspath(sweep)
        what = os.path.basename(definition)
    callback = _progress_callback(progress, what)
    report = _wingbeat.run_sweep(definition, os.fspath(db), threads, replace, callback, bird,
                                 polar, base)
    resume = ("the same run_sweep call" if not isinstance(definition, str)
              else f"`wingbeat sweep run {definition} --db {os.fspath(db)}`")
    return _finished(report, db, resume)


def retry(
    name: str,
    db: PathLike = "wingbeat.db",
    *,
    conditions: Optional[Iterable[Sequence[float]]] = None,
    infeasible: bool = False,
    threads: int = 2,
    progress: Any = True,
    **solver: Any,
) -> Dict[str, Any]:
    """Put sweep ``name``'s failed jobs (of ``conditions``, a list of ``(speed_mps,
    climb_deg)``, or all; with ``infeasible`` also the skipped ones) back to pending and run
    them again, as ``wingbeat sweep retry`` does; ``solver`` options override the sweep's."""
    pairs = None if conditions is None else [(float(s), float(c)) for s, c in conditions]
    callback = _progress_callback(progress, name)
    report = _wingbeat.retry(name, os.fspath(db), pairs, infeasible, threads, callback,
                             _options(solver))
    return _finished(report, db, "the same retry call")


def _rows(columns: List[str], rows: List[List[Any]]) -> Any:
    pandas = _pandas()
    if pandas is not None:
        return pandas.DataFrame(rows, columns=columns)
    return [dict(zip(columns, row)) for row in rows]


def query(
    sql: str,
    params: Sequence[Any] = (),
    db: PathLike = "wingbeat.db",
    *,
    raw: bool = False,
) -> Any:
    """A read-only SQL query of the store, with ``params`` bound to ``$1``, ``$2``, ...; a
    DataFrame (a list of dicts without pandas). JSON columns (``parameters``, ``*_json``) come
    back decoded unless ``raw``. A query that would write is refused."""
    columns, rows = _wingbeat.query(sql, os.fspath(db), list(params), raw)
    return _rows(columns, rows)


def status(db: PathLike = "wingbeat.db", name: Optional[str] = None) -> Any:
    """``wingbeat sweep status``: each sweep's (or sweep ``name``'s) jobs by state and its
    conditions, as a DataFrame (a list of dicts without pandas)."""
    rows = _wingbeat.status(os.fspath(db), name)
    pandas = _pandas()
    return pandas.DataFrame(rows) if pandas is not None else rows


def plot(db: PathLike = "wingbeat.db", out: PathLike = "plots", *, sweep: Optional[str] = None,
         solution: Optional[int] = None) -> List[str]:
    """``wingbeat plot``: a sweep's figures (or a stored solution's wingbeat) as SVG files in
    ``out``; the files written."""
    return _wingbeat.plot(os.fspath(db), os.fspath(out), sweep, solution)


def report(db: PathLike = "wingbeat.db", out: PathLike = "report.md", *,
           only: Optional[str] = None) -> List[str]:
    """``wingbeat report``: the Markdown report ``out`` with its figures beside it (``only``
    one section: ``paper``, ``sensitivity``, ``birds``, ``validation``); the files written."""
    return _wingbeat.report(os.fspath(db), os.fspath(out), only)

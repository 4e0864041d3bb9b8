"""What the package's modules share: the native part, its tables, the keyword rules and the
result types."""

from __future__ import annotations

import html
import os
import warnings
from typing import Any, Dict, Mapping, Sequence, Union

import numpy as np

from . import _wingbeat
from ._errors import ConflictError, DatabaseError, Error, InputError
from ._wingbeat import Bird, Polar

_wingbeat.register_exceptions(Error, InputError, DatabaseError, ConflictError)

__version__: str = _wingbeat.__version__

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

#: The keys a result carries that are not inputs: what a wingbeat's evaluation and a solve's
#: runs compute. Passed back (``evaluate(**run)``), they are ignored by name.
OUTPUT_KEYS: frozenset = frozenset(
    ["power_mode", "induced_mode", "disc_area_m2", "power_w", "aerodynamic_power_w",
     "inertial_power_w", "min_hand_clearance_m", "flight_power_w", "induced_power_w",
     "profile_power_w", "aerodynamic_work_w", "energy_deficit_w",
     "class", "converged", "detail", "evaluations", "gradient_passes", "iterations", "reason",
     "start_index", "value_passes", "global", "runs"]
    + [f"{name}{part}" for name, unit in [("required_force", "n"), ("mean_force", "n"),
                                          ("residual", "n"), ("induced_velocity", "mps")]
       for part in (f"_{unit}", f"_x_{unit}", f"_z_{unit}")]
)
#: The problem's and the solver's keywords: a solve's settings, which ``evaluate``, ``trace``
#: and ``draw`` accept and ignore, so that ``evaluate(**solution.settings, **solution.best)``
#: re-evaluates a solve's optimum.
_SOLVE_ONLY = frozenset(k for k, o in OPTIONS.items() if o["set"] in ("problem", "solver"))

#: What ``evaluate``, ``trace`` and ``draw`` take to name a wingbeat (the asymmetry's keys
#: optional).
_WINGBEAT_KEYS = ("speed_mps", "climb_deg") + KINEMATICS + ASYMMETRY
_REQUIRED_KEYS = ("speed_mps", "climb_deg") + KINEMATICS

PathLike = Union[str, "os.PathLike[str]"]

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
    if arguments.keys().isdisjoint(DEPRECATED_NAMES):  # the common case, checked cheaply
        return arguments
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
    options = {k: v for k, v in options.items() if k not in OUTPUT_KEYS and k not in _SOLVE_ONLY}
    arguments = _current_names(dict(options, **{k: given[k] for k in _WINGBEAT_KEYS}), call)
    values = {k: arguments.pop(k) for k in _WINGBEAT_KEYS}
    # Level flight where no climb is given: the default is None in the signatures, so that a
    # deprecated `climb` alone is not taken for a second value.
    if values["climb_deg"] is None:
        values["climb_deg"] = 0.0
    return values, arguments


def _is_scalar(value: Any) -> bool:
    return np.ndim(value) == 0


def _plain_numbers(values: Dict[str, Any]) -> bool:
    """Whether one wingbeat is given by plain numbers (the scalar fast path: no arrays)."""
    for key in _REQUIRED_KEYS:
        if not isinstance(values[key], (float, int)):
            return False
    return all(values[k] is None or isinstance(values[k], (float, int)) for k in ASYMMETRY)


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


def _input_index(values: Any, rows: int) -> Any:
    """The index of the first pandas Series (or DataFrame column) among `values` that has one
    row per output row, so that the output frame keeps the input's index; None without one."""
    pandas = _pandas()
    if pandas is None:
        return None
    for value in values:
        if isinstance(value, pandas.Series) and len(value) == rows:
            return value.index
    return None


def _table(columns: Dict[str, Any], provenance: Dict[str, Any], index: Any = None) -> Any:
    """`columns` as a DataFrame (its ``attrs`` holding the settings and version; `index` the
    inputs' where they had one), or a :class:`Table` without pandas."""
    pandas = _pandas()
    if pandas is not None:
        frame = pandas.DataFrame(columns, index=index)
        frame.attrs["settings"] = provenance
        frame.attrs["version"] = __version__
        return frame
    table = Table(columns)
    table.settings, table.version = provenance, __version__
    return table


def _settings_line(settings: Dict[str, Any]) -> str:
    """`settings` in one line: the bird (with its numbers' hash), and each keyword not at its
    default."""
    defaults = _default_settings()
    bird = settings.get("bird")
    parts = [f"{bird.name} (numbers {bird.hash})" if isinstance(bird, Bird) else str(bird)]
    parts += [f"{k}={v}" for k, v in settings.items()
              if k in defaults and k not in ("bird", "polar") and v != defaults[k]]
    if settings.get("polar") is not None:
        parts.append("polar given")
    return "; ".join(parts)


_DEFAULTS: Dict[str, Any] = {}


def _default_settings() -> Dict[str, Any]:
    """Every option's default (the native side's), read once."""
    if not _DEFAULTS:
        _DEFAULTS.update(_wingbeat.option_defaults())
    return _DEFAULTS


def _html_table(title: str, rows: Sequence[tuple]) -> str:
    cells = "".join(f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
                    f"<td style='text-align:left'>{html.escape(str(v))}</td></tr>" for k, v in rows)
    return f"<table><caption style='text-align:left'><b>{html.escape(title)}</b></caption>{cells}</table>"


def _number(value: Any, digits: int = 4) -> str:
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


class Result(dict):
    """One result: a dict with the keys of the command line's ``--json`` output, and
    ``settings`` (every keyword that made it: ``**result.settings`` passes them back) and
    ``version``. A notebook shows it as a short table."""

    version: str = __version__
    _settings: Any = None
    _options: Any = None

    @classmethod
    def _made(cls, values: Mapping[str, Any], provenance: Dict[str, Any]) -> "Result":
        result = cls(values)
        result._settings = provenance
        return result

    @classmethod
    def _of_options(cls, values: Mapping[str, Any], options: Dict[str, Any]) -> "Result":
        """A result whose settings are made from `options` when first asked for: a loop of
        scalar evaluations does not pay for them."""
        result = cls(values)
        result._options = options
        return result

    @property
    def settings(self) -> Dict[str, Any]:
        """Every keyword that made the result (``**result.settings`` passes them back)."""
        if self._settings is None:
            self._settings = _provenance(self._options or {})
        return self._settings

    def _repr_html_(self) -> str:
        shown = [k for k in ("speed_mps", "climb_deg", *KINEMATICS, *ASYMMETRY, "power_w",
                             "aerodynamic_power_w", "inertial_power_w", "residual_x_n",
                             "residual_z_n") if k in self]
        rows = [(k, _number(self[k])) for k in shown]
        rows.append(("settings", _settings_line(getattr(self, "settings", {}))))
        return _html_table("wingbeat evaluation", rows)


def _provenance(options: Dict[str, Any]) -> Dict[str, Any]:
    """What made a result, as the keywords that make it again: every model keyword (those
    given as given, the rest at the value used), ``bird`` and ``polar``."""
    return _wingbeat.settings(options)


def _with_options(func: Any, sets: Sequence[str]) -> Any:
    """`func` with every option of `sets` in its signature as a keyword with its default, and
    listed in its docstring: made from the options' one definition (``OPTIONS``, the typed
    keywords of ``_options`` and the defaults the native side gives), so that ``help``, an
    editor and IPython's completion see them. The function still takes them as ``**options``."""
    import inspect

    from . import _options as typed

    defaults = _wingbeat.option_defaults()
    annotations: Dict[str, Any] = {}
    for table in (typed.ModelOptions, typed.ProblemOptions, typed.SolverOptions):
        annotations.update({k: getattr(v, "__forward_arg__", v)
                            for k, v in table.__annotations__.items()})
    own = inspect.signature(func)
    named = [p for p in own.parameters.values() if p.kind != p.VAR_KEYWORD]
    rest = [p for p in own.parameters.values() if p.kind == p.VAR_KEYWORD]
    taken = {p.name for p in named}
    keys = [k for k, o in OPTIONS.items() if o["set"] in sets and k not in taken]
    added = [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=defaults.get(k),
                               annotation=annotations.get(k, Any)) for k in keys]
    func.__signature__ = own.replace(parameters=named + added + rest)
    listed = "\n".join(f"    ``{k}`` (default {defaults.get(k)!r}): {' '.join(OPTIONS[k]['doc'].split())}"
                       for k in keys)
    func.__doc__ = (f"{(func.__doc__ or '').rstrip()}\n\n    Options (``wingbeat.OPTIONS``, "
                    f"generated from their definition):\n\n{listed}\n")
    return func

"""The compute API: a wingbeat's evaluation, its trace, the optimum of a condition and the
drawing of a wingbeat, each over NumPy arrays or pandas columns."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Dict, Optional, Sequence, Union

import numpy as np

from . import _wingbeat
from ._errors import InputError
from ._common import (
    ASYMMETRY,
    KINEMATICS,
    OUTPUT_KEYS,
    PAPER_ASYMMETRY,
    PathLike,
    Result,
    TRACE_COLUMNS,
    Table,
    __version__,
    _columns,
    _current_names,
    _html_table,
    _input_index,
    _is_scalar,
    _number,
    _options,
    _pandas,
    _plain_numbers,
    _provenance,
    _settings_line,
    _table,
    _variables,
    _with_options,
    _wingbeat_arguments,
    _wingbeat_table,
)

if TYPE_CHECKING:
    from typing import Unpack

    from ._options import Options



def settings(**options: Unpack[Options]) -> Dict[str, Any]:
    """What every result's ``settings`` holds: each model keyword at its value (those given as
    given, the rest at the model's default), ``bird`` (a :class:`Bird`) and ``polar`` (the
    :class:`Polar` given, None for the built-in one). ``evaluate(**settings, ...)`` passes
    them back."""
    return _provenance(_options(_current_names(options, "settings")))


def evaluate(
    speed_mps: Any = None,
    frequency_hz: Any = None,
    elevation_amplitude_deg: Any = None,
    pronation_amplitude_deg: Any = None,
    stroke_plane_deg: Any = None,
    extension_amplitude: Any = None,
    climb_deg: Any = None,
    *,
    elevation_offset_deg: Any = None,
    pronation_offset_deg: Any = None,
    downstroke_share: Any = None,
    threads: int = 2,
    **options: Unpack[Options],
) -> Any:
    """Evaluate wingbeats: the forces, the power and its parts, and the energy budget.

    Scalars give one :class:`Result` (``eval --json``'s keys). Arrays or pandas columns for any
    argument broadcast and give a DataFrame with one row per wingbeat (a :class:`Table` of
    arrays without pandas), computed on ``threads`` cores; a scalar result and a table have the
    same keys (pairs as components: ``residual_x_n``, ``residual_z_n``). The beat's asymmetry
    (``elevation_offset_deg``, ``pronation_offset_deg``, ``downstroke_share``) is the paper's
    where not given, and every result carries its keys. ``options`` are the model's keywords
    (``power``, ``induced``, ``bird``, ``polar``, ...; ``wingbeat.OPTIONS``). A result passes
    back: ``evaluate(**result, **result.settings)`` gives it again, its outputs
    (``wingbeat.OUTPUT_KEYS``) and a solve's problem and solver keywords ignored by name.
    """
    values, arguments = _wingbeat_arguments("evaluate", locals(), options)
    model = _options(arguments)
    # One wingbeat of plain numbers goes straight to the native call, with no table packed
    # (scipy.optimize loops).
    scalar = _plain_numbers(values)
    if not scalar:
        packed, rows, scalar = _wingbeat_table(values)
    if scalar:
        one = _wingbeat.evaluate(float(values["speed_mps"]), float(values["climb_deg"]),
                                 _variables(values), model)
        return Result._of_options(one, model)
    provenance = _provenance(model)
    numbers, text = _wingbeat.evaluate_table(packed, rows, threads, model)
    columns: Dict[str, Any] = _columns(numbers)
    for key, value in text.items():
        columns[key] = np.full(rows, value, dtype=object)
    return _table(columns, provenance, _input_index(values.values(), rows))


def trace(
    speed_mps: Any = None,
    frequency_hz: Any = None,
    elevation_amplitude_deg: Any = None,
    pronation_amplitude_deg: Any = None,
    stroke_plane_deg: Any = None,
    extension_amplitude: Any = None,
    climb_deg: Any = None,
    *,
    elevation_offset_deg: Any = None,
    pronation_offset_deg: Any = None,
    downstroke_share: Any = None,
    threads: int = 2,
    **options: Unpack[Options],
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

    def _counts(self) -> str:
        """How many starts converged, and of which classes."""
        runs = self["runs"]
        converged = sum(1 for r in runs if r["converged"])
        counts = f"{converged} of {len(runs)} starts converged"
        classes = [r["class"] for r in runs if r["class"]]
        if classes:
            counts += " (" + ", ".join(f"{classes.count(c)} {c}" for c in dict.fromkeys(classes)) + ")"
        return counts

    def __repr__(self) -> str:
        best = self["global"]
        counts, infeasible = self._counts(), self.get("infeasible")
        optimum = (f"{best['power_w']:.4g} W at {best['frequency_hz']:.4g} Hz" if best
                   else f"no optimum{': ' + infeasible if infeasible else ''}")
        return (f"Solution(speed_mps={self['speed_mps']}, climb_deg={self['climb_deg']}: "
                f"{optimum}; {counts})")

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:
        printer.text(repr(self))

    def _repr_html_(self) -> str:
        best = self["global"]
        counts, infeasible = self._counts(), self.get("infeasible")
        rows = [("speed_mps", self["speed_mps"]), ("climb_deg", self["climb_deg"])]
        if best:
            rows += [(k, _number(best[k])) for k in ("power_w", *KINEMATICS, *ASYMMETRY) if k in best]
        else:
            rows.append(("global", infeasible or "no start converged"))
        rows += [("runs", counts), ("settings", _settings_line(self.settings))]
        return _html_table("wingbeat solution", rows)


class Solutions(list):
    """The solutions of many conditions (a list of :class:`Solution`), with ``globals`` (one
    row per condition) and ``runs`` (one row per start) as tables."""

    settings: Dict[str, Any]
    version: str
    #: The input's pandas index, which ``globals`` keeps (None for plain arrays).
    index: Any = None

    @property
    def globals(self) -> Any:
        """One row per condition: its ``speed_mps`` and ``climb_deg`` and its global run's
        keys (NaN where no start converged), as a DataFrame (a list of dicts without
        pandas)."""
        rows = []
        for s in self:
            row = {"speed_mps": s["speed_mps"], "climb_deg": s["climb_deg"]}
            row.update(s["global"] or {"power_w": float("nan")})
            # Why a condition has no optimum, in words (None where it has one).
            row["infeasible"] = None if s["global"] else s.get("infeasible", "no start converged")
            rows.append(row)
        pandas = _pandas()
        if pandas is None:
            return rows
        return pandas.DataFrame(rows, index=self.index)

    def __repr__(self) -> str:
        solved = sum(1 for s in self if s["global"])
        return f"Solutions({len(self)} conditions, {solved} with an optimum)"

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:
        printer.text(repr(self))

    def _repr_html_(self) -> str:
        pandas = _pandas()
        table = self.globals
        shown = (table[[c for c in ("speed_mps", "climb_deg", "power_w", *KINEMATICS, "infeasible")
                        if c in table]].to_html(float_format="%.4g")
                 if pandas is not None else "")
        return _html_table(repr(self), [("settings", _settings_line(self.settings))]) + shown

    @property
    def runs(self) -> Any:
        """Every start of every condition, with its ``speed_mps`` and ``climb_deg``."""
        rows = [dict(speed_mps=s["speed_mps"], climb_deg=s["climb_deg"], **run)
                for s in self for run in s["runs"]]
        pandas = _pandas()
        return pandas.DataFrame(rows) if pandas is not None else rows


def solve(
    speed_mps: Any = None,
    climb_deg: Any = None,
    *,
    starts: Optional[Sequence[int]] = None,
    threads: int = 2,
    progress: Any = False,
    **options: Unpack[Options],
) -> Union[Solution, Solutions]:
    """The power-optimal wingbeat of a flight condition, from every start (243 by default).

    Scalars give one :class:`Solution`; arrays (broadcast) give :class:`Solutions`, one per
    condition, in order: ``solve(speed_mps=np.arange(0, 31))`` is a power curve.
    ``options`` are the model's, the problem's (``levels``, ``fix``, ``bounds``, ...) and the
    solver's (``accuracy``, ...) keywords. A result's ``settings`` pass back
    (``solve(**solution, **solution.settings)`` solves it again; its outputs are ignored by
    name). Every run carries the asymmetry's keys; a condition with no optimum carries
    ``infeasible``, the reason in words. ``progress`` as ``run_sweep`` takes it (``True``: a
    tqdm bar over the starts, or a plain line on stderr; a callable gets each record). Ctrl-C
    stops it and raises ``KeyboardInterrupt``; nothing partial is returned."""
    options = {k: v for k, v in options.items() if k not in OUTPUT_KEYS}
    arguments = _current_names(dict(options, speed_mps=speed_mps, climb_deg=climb_deg), "solve")
    held = [k for k in KINEMATICS + ASYMMETRY if k in arguments]
    if held:
        raise InputError(f"invalid value for {held[0]}: solve finds the wingbeat; to hold a "
                         f"variable, pass fix={{{held[0]!r}: value}}")
    speed, climb = arguments.pop("speed_mps"), arguments.pop("climb_deg")
    climb = 0.0 if climb is None else climb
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
    from .sweeps import _progress_callback
    out = _wingbeat.solve(conditions, starts_list, threads, given,
                          _progress_callback(progress, "solve"))
    provenance = out["settings"]
    for result in out["results"]:
        for run in result["runs"] + ([result["global"]] if result["global"] else []):
            for key, paper in PAPER_ASYMMETRY.items():
                run.setdefault(key, paper)
    solutions = [Solution._made(r, provenance) for r in out["results"]]
    if _is_scalar(speed) and _is_scalar(climb):
        return solutions[0]
    many = Solutions(solutions)
    many.settings, many.version = provenance, __version__
    many.index = _input_index((speed, climb), len(many))
    return many


class SVG(str):
    """An SVG drawing (a string); Jupyter shows it inline, once: its plain text form is a
    one-line summary, not the drawing again."""

    def _repr_svg_(self) -> str:
        return str(self)

    def __repr__(self) -> str:
        return f"<SVG drawing, {len(self)} characters>"

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:
        printer.text(repr(self))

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
    climb_deg: Optional[float] = None,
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
    **options: Unpack[Options],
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


# Every option in the signatures and docstrings, from the options' own definition.
for _call, _sets in ((settings, ("model",)), (evaluate, ("model",)), (trace, ("model",)),
                     (draw, ("model",)), (solve, ("model", "problem", "solver"))):
    _with_options(_call, _sets)
del _call, _sets

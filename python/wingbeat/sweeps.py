"""Sweeps from Python: a definition, its run into a database with progress, and a retry."""

from __future__ import annotations

import os
import sys
import time
from typing import TYPE_CHECKING, Any, Callable, Dict, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _wingbeat
from ._errors import InputError, _refused
from ._common import OPTIONS, PathLike, _current_names, _options, _with_options
from ._wingbeat import Bird, Polar

if TYPE_CHECKING:
    from typing import Unpack

    from ._options import Options, SolverOptions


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
        **options: Unpack[Options],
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
                own = ["name", "grid", "description", "bird", "polar", "speed_mps", "climb_deg"]
                known = list(dict.fromkeys(own + list(OPTIONS)))  # once each, in order
                hint = _wingbeat.did_you_mean(key, known)
                raise _refused(key, f"invalid value for {key}: unknown keyword{hint}; a sweep "
                               f"takes {', '.join(known)}")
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


def _plain_progress(what: str, every_s: float = 5.0) -> Callable[[Dict[str, Any]], None]:
    """Progress without tqdm: a plain line on ``sys.stderr`` (which a notebook shows) at most
    every ``every_s`` seconds, and the last one."""
    said = {"at": None}

    def say(record: Dict[str, Any]) -> None:
        now = time.monotonic()
        last = record["finished"] >= record["total"] or record.get("last")
        if not last and said["at"] is not None and now - said["at"] < every_s:
            return
        said["at"] = now
        print(f"{what}: {record['finished']} of {record['total']} jobs ({record['done']} done, "
              f"{record['failed']} failed, {record['skipped']} skipped), "
              f"{record.get('rate_per_s') or 0.0:.1f} jobs/s", file=sys.stderr, flush=True)
    return say


def _progress_callback(progress: Any, what: str) -> Optional[Callable[[Dict[str, Any]], None]]:
    """The callable a ``progress=`` argument means: ``True`` a tqdm bar (where tqdm is
    installed, else a plain line on stderr), ``False``/None nothing, or the caller's
    callable."""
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
        return _plain_progress(what)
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
            f"jobs; {report['pending']} are pending. Resume with {resume}; nothing committed "
            "is lost or repeated.")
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

    ``progress``: ``True`` (a tqdm bar, or a plain line on stderr without tqdm), ``False``, or a callable called with a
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
        # Bird and Polar objects in the dict's [model] go to the run as objects, as a Sweep's do.
        sweep = dict(sweep)
        model = sweep.get("model")
        if isinstance(model, Mapping):
            model = dict(model)
            objects = {"bird": bird, "polar": polar}
            for key, kind in (("bird", Bird), ("polar", Polar)):
                if isinstance(model.get(key), kind):
                    taken = model.pop(key)
                    objects[key] = taken if objects[key] is None else objects[key]
            bird, polar = objects["bird"], objects["polar"]
            sweep["model"] = model
        definition = _plain(sweep)
        what = str(definition.get("name", "sweep"))
    else:
        definition = os.fspath(sweep)
        what = os.path.basename(definition)
    callback = _progress_callback(progress, what)
    report = _wingbeat.run_sweep(definition, os.fspath(db), threads, replace, callback, bird,
                                 polar, base)
    resume = ("the same run_sweep call" if not isinstance(definition, str)
              else f"wingbeat.run_sweep({definition!r}, db={os.fspath(db)!r})")
    return _finished(report, db, resume)


def retry(
    name: str,
    db: PathLike = "wingbeat.db",
    *,
    conditions: Optional[Iterable[Sequence[float]]] = None,
    infeasible: bool = False,
    threads: int = 2,
    progress: Any = True,
    **solver: Unpack[SolverOptions],
) -> Dict[str, Any]:
    """Put sweep ``name``'s failed jobs (of ``conditions``, a list of ``(speed_mps,
    climb_deg)``, or all; with ``infeasible`` also the skipped ones) back to pending and run
    them again, as ``wingbeat sweep retry`` does; ``solver`` options override the sweep's."""
    pairs = None if conditions is None else [(float(s), float(c)) for s, c in conditions]
    callback = _progress_callback(progress, name)
    report = _wingbeat.retry(name, os.fspath(db), pairs, infeasible, threads, callback,
                             _options(solver))
    return _finished(report, db, "the same retry call")


# Every option in the signatures and docstrings, from the options' own definition.
_with_options(Sweep.__init__, ("model", "problem", "solver"))
_with_options(retry, ("solver",))

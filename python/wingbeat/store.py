"""The database from Python: read-only queries, a sweep's status, its figures and the report."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence

from . import _wingbeat
from ._common import PathLike, _pandas
from ._errors import _refused
from .compute import SVG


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
    back decoded unless ``raw``. A query that would write is refused, and so is one whose
    placeholders and ``params`` do not match in number."""
    if isinstance(params, (str, bytes, Mapping)):
        raise _refused("params", f"invalid value for params: {type(params).__name__}; a query "
                       "binds its parameters by position ($1, $2, ...): pass a list or tuple")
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


def check(db: PathLike = "wingbeat.db") -> Dict[str, Any]:
    """``wingbeat db check``: whether ``db`` is whole (``whole``), SQLite's own integrity
    findings (``integrity``, and ``integrity_checked``), what could not be read
    (``unreadable``), and each sweep's jobs, solutions, ``problems`` and ``notes``. It only
    reads: a damaged file is reported, not raised."""
    return _wingbeat.check(os.fspath(db))


def pull(source: PathLike, into: PathLike, *, sweeps: Optional[Sequence[str]] = None
         ) -> Dict[str, Any]:
    """``wingbeat db pull``: copy every sweep of ``source`` (a SQLite file or a
    ``postgres://`` URL), or those named in ``sweeps``, into the SQLite file ``into``; resumes
    and duplicates nothing, and from a damaged file copies what can still be read. Returns the
    counts ``sweeps_copied``, ``jobs_changed``, ``solutions_added`` and the lines of
    ``unreadable``."""
    names = None if sweeps is None else [sweeps] if isinstance(sweeps, str) else list(sweeps)
    return _wingbeat.pull(os.fspath(source), os.fspath(into), names)


def upgrade(db: PathLike = "wingbeat.db") -> Dict[str, int]:
    """``wingbeat db upgrade``: bring ``db``'s schema up to date and give each solution stored
    without an energy budget or a checksum one; how many were filled (``budgets_filled``,
    ``checksums_filled``)."""
    return _wingbeat.upgrade(os.fspath(db))

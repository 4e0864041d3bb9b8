"""The package's exceptions: each carries the message and, as attributes, what the error
named (``None`` where it named nothing)."""

from __future__ import annotations

from typing import Optional


class Error(Exception):
    """Something wingbeat could not do.

    Beside its message, each error carries what it named, as data (``None`` where it named
    nothing):

    - ``key``: the refused argument's keyword, or the refused key of a file (``frequency_hz``,
      ``grid.speed_mps``, ``fix['frequency_hz']`` is ``fix.frequency_hz``);
    - ``source``: the file the refused key is in (``None`` for an argument);
    - ``line``: its line in that file;
    - ``path``: the database, as it may be printed;
    - ``sweep``: the sweep it is about.
    """

    key: Optional[str] = None
    source: Optional[str] = None
    line: Optional[int] = None
    path: Optional[str] = None
    sweep: Optional[str] = None


class InputError(Error, ValueError):
    """A refused input: the message names the argument (or the file and key) and the allowed
    range."""


class DatabaseError(Error):
    """The database could not be opened, read or written, or holds damaged data."""


class ConflictError(Error):
    """The database already holds something else under that name (a sweep of another
    definition: pass ``replace=True``)."""


def _refused(key: str, message: str) -> InputError:
    """An :class:`InputError` about argument ``key``, with ``key`` set as the native ones are."""
    error = InputError(message)
    error.key = key
    return error

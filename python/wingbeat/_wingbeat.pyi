"""Type stubs of the native part of wingbeat (the public API is in ``wingbeat/__init__.py``)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

TRACE_COLUMNS: List[str]

class InputError(ValueError):
    """A refused input: the message names the argument and the allowed range."""

class Bird:
    """A bird: the built-in pigeon, a bird file, or one made from measurements by allometry."""

    @staticmethod
    def pigeon() -> "Bird": ...
    @staticmethod
    def from_file(path: str) -> "Bird": ...
    @staticmethod
    def allometric(
        mass: float,
        span: float,
        area: float,
        name: str,
        passerine: bool = False,
        body_drag: Optional[float] = None,
    ) -> "Bird": ...
    @staticmethod
    def allometric_file(
        mass: float,
        span: float,
        area: float,
        name: str,
        passerine: bool = False,
        body_drag: Optional[float] = None,
        source: Optional[str] = None,
    ) -> str: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @property
    def name(self) -> str: ...

class Polar:
    """A section polar: the built-in NACA 6409 table or a CSV file."""

    @staticmethod
    def default() -> "Polar": ...
    @staticmethod
    def from_csv(path: str) -> "Polar": ...
    def coefficients(self, alpha_deg: float, reynolds: float) -> Tuple[float, float]: ...

def evaluate(*args: Any) -> Dict[str, Any]: ...
def trace(*args: Any) -> Dict[str, List[float]]: ...
def solve(*args: Any) -> Dict[str, Any]: ...
def run_sweep(path: str, db: str, threads: float, progress: bool) -> Dict[str, Any]: ...
def query(sql: str, db: str) -> Tuple[List[str], List[List[Any]]]: ...

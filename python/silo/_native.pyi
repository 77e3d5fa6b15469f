"""The Rust half of `silo` (built from python/src/ with PyO3).

Each function takes the keyword arguments of a call as ``(name, value)``
pairs, parsed as the ``silo`` binary parses its flags (``None``: the
flag's default), and dotted configuration keys as ``(name, value)`` pairs.
Use the functions of :mod:`silo` instead.
"""

from typing import Any, Callable, Optional, Sequence

__all__ = [
    "run",
    "configuration",
    "sweep",
    "analyze",
    "snapshot",
    "status",
    "summary_table",
    "avalanche_columns",
    "__version__",
    "git_commit",
]

__version__: str
git_commit: str

def run(
    args: Sequence[tuple[str, Any]],
    keys: Sequence[tuple[str, Any]],
    progress: Optional[Callable[[int, int], Any]] = None,
    warn: Optional[Callable[[str], Any]] = None,
    native_bar: bool = False,
) -> str:
    """Run one series as ``silo run``; returns its folder."""

def configuration(args: Sequence[tuple[str, Any]], keys: Sequence[tuple[str, Any]]) -> tuple[str, list[str]]:
    """The resolved ``config.toml`` text ``silo run`` would write, and its warnings."""

def sweep(
    args: Sequence[tuple[str, Any]],
    keys: Sequence[tuple[str, Any]],
    progress: Optional[Callable[[int, int], Any]] = None,
    warn: Optional[Callable[[str], Any]] = None,
    native_bar: bool = False,
) -> str:
    """Run a sweep as ``silo sweep``; returns its report as JSON text."""

def analyze(args: Sequence[tuple[str, Any]]) -> tuple[str, str]:
    """Analyse as ``silo analyze``; returns the report (JSON text) and the summary table."""

def snapshot(
    args: Sequence[tuple[str, Any]],
    keys: Sequence[tuple[str, Any]],
    warn: Optional[Callable[[str], Any]] = None,
) -> tuple[str, str]:
    """Snapshots as ``silo snapshot``; returns the PNG's and the SVG's paths."""

def status(path: Any, runs: Optional[Any] = None) -> str:
    """Where a sweep stands, as ``silo sweep status``; returns JSON text."""

def summary_table(text: str) -> Optional[str]:
    """The table ``silo run`` prints for a ``summary.json`` text."""

def avalanche_columns() -> list[tuple[str, str]]:
    """The columns of ``avalanches.csv``, each with its pandas dtype."""

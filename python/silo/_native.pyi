"""The Rust half of `silo` (built from python/src/ with PyO3).

Each function takes the CLI's flags as ``--flag=value`` strings, parsed as
the ``silo`` binary parses them, and dotted configuration keys as
``(name, value)`` pairs. Use the functions of :mod:`silo` instead.
"""

from typing import Any, Callable, Optional, Sequence

__version__: str
git_commit: str

def run(
    argv: Sequence[str],
    keys: Sequence[tuple[str, Any]],
    progress: Optional[Callable[[int, int], Any]] = None,
    warn: Optional[Callable[[str], Any]] = None,
    native_bar: bool = False,
) -> str:
    """Run one series as ``silo run ARGV``; returns its folder."""

def configuration(argv: Sequence[str], keys: Sequence[tuple[str, Any]]) -> tuple[str, list[str]]:
    """The resolved ``config.toml`` text ``silo run ARGV`` would write, and its warnings."""

def sweep(
    argv: Sequence[str],
    keys: Sequence[tuple[str, Any]],
    progress: Optional[Callable[[int, int], Any]] = None,
    warn: Optional[Callable[[str], Any]] = None,
    native_bar: bool = False,
) -> str:
    """Run a sweep as ``silo sweep ARGV``; returns its report as JSON text."""

def analyze(argv: Sequence[str]) -> tuple[str, str]:
    """Analyse as ``silo analyze ARGV``; returns the report (JSON text) and the summary table."""

def snapshot(
    argv: Sequence[str],
    keys: Sequence[tuple[str, Any]],
    warn: Optional[Callable[[str], Any]] = None,
) -> tuple[str, str]:
    """Snapshots as ``silo snapshot ARGV``; returns the PNG's and the SVG's paths."""

def summary_table(text: str) -> Optional[str]:
    """The table ``silo run`` prints for a ``summary.json`` text."""

def avalanche_columns() -> list[tuple[str, str]]:
    """The columns of ``avalanches.csv``, each with its pandas dtype."""

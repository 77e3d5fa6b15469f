"""What the calls give back: a :class:`Series` folder, a :class:`Sweep`, an
:class:`Analysis` and a :class:`Snapshot`, with their files as dicts and
DataFrames."""

from __future__ import annotations

import html
import os
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional

from ._arguments import PathLike
from ._tables import read_avalanches, read_json, read_tables, read_toml, summary_table

if TYPE_CHECKING:
    import pandas


def _number(v: Any) -> str:
    return "?" if v is None else f"{v:g}" if isinstance(v, float) else str(v)


def folder(name: str, path: Any) -> Path:
    """The folder argument ``name``, refused by name when it is no path."""
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"invalid {name}={path!r}: a folder's path (str or os.PathLike), not {type(path).__name__}")
    return Path(path)


class Series:
    """A finished series folder (``config.toml``, ``avalanches.csv``,
    ``summary.json``), as :func:`run` writes it and :func:`load` opens it.

    Attributes:
        path: the folder.
        avalanches: one row per avalanche, the columns of ``avalanches.csv``
            (see :data:`AVALANCHE_COLUMNS` for their dtypes).
        summary: ``summary.json`` as a dict (``mean_size``,
            ``mean_size_sem``, ``flow_rate_per_s``, ...).
        config: the resolved configuration (``config.toml``) as a dict:
            ``silo.run(config=series.config)`` repeats the run.
        provenance: ``provenance.json``: who wrote the folder, and when.
    """

    def __init__(self, path: PathLike):
        self.path = folder("path", path)
        summary = self.path / "summary.json"
        if not summary.is_file():
            if (self.path / "config.toml").is_file():
                raise ValueError(
                    f"{self.path} holds no finished series (no summary.json): "
                    f"an interrupted run continues with silo.run(resume='{self.path}')"
                )
            raise ValueError(f"{self.path} is not a series folder (no summary.json)")
        # Read now, so that a broken folder is refused when opened.
        self.summary: dict[str, Any] = read_json(summary)

    @cached_property
    def avalanches(self) -> "pandas.DataFrame":
        return read_avalanches(self.path / "avalanches.csv")

    @cached_property
    def config(self) -> dict[str, Any]:
        return read_toml(self.path / "config.toml")

    @property
    def provenance(self) -> list[dict[str, Any]]:
        p = self.path / "provenance.json"
        return read_json(p, list) if p.is_file() else []

    @property
    def table(self) -> str:
        """The summary as ``silo run`` prints it at its end."""
        return summary_table(self.path / "summary.json")

    def analyze(self, **options: Any) -> "Analysis":
        """:func:`analyze` this folder (writes ``PATH/analysis/``)."""
        from ._commands import analyze

        return analyze(self.path, **options)

    def __repr__(self) -> str:
        s = self.summary
        mean = s.get("mean_size")
        sem = s.get("mean_size_sem")
        size = "?" if mean is None else f"{mean:.4g} ± {sem:.2g}" if sem is not None else f"{mean:.4g}"
        return (
            f"silo.Series('{self.path}'): D = {_number(s.get('outlet'))}, "
            f"Gamma = {_number(s.get('gravity'))}, {s.get('avalanches')} avalanches, <s> = {size}"
        )

    def _repr_html_(self) -> str:
        return f"<pre>{html.escape(repr(self))}\n\n{html.escape(self.table)}</pre>"


class Sweep:
    """A sweep folder after :func:`sweep`.

    Attributes:
        path: the sweep folder (series in ``path/series/...``).
        series: one row per series of the plan: ``variant``, ``outlet``,
            ``gravity``, ``folder`` (relative to ``path``), ``outcome``
            (``ran``, ``skipped``: finished before, ``failed``, ``busy``:
            another sweep holds it, ``held``: left by ``hold``),
            ``message``, and from its summary
            ``avalanches``, ``mean_size``, ``mean_size_sem``,
            ``grain_steps``, ``wall_seconds``.
        table: the report as ``silo sweep`` prints it.
        warnings: the plan's warnings.
    """

    def __init__(self, report: dict[str, Any]):
        import pandas as pd

        self.path = Path(report["path"])
        self.series: "pandas.DataFrame" = pd.DataFrame(
            report["series"],
            columns=[
                "variant", "outlet", "gravity", "folder", "outcome", "message",
                "avalanches", "mean_size", "mean_size_sem", "grain_steps", "wall_seconds",
            ],
        )
        self.table: str = report["table"]
        self.warnings: list[str] = report["warnings"]
        self.run: int = report["run"]
        self.skipped: int = report["skipped"]
        self.held: int = report["held"]
        self.wall_seconds: float = report["wall_seconds"]

    def load(self, folder: str) -> Series:
        """The finished series ``folder`` (as in :attr:`series`, e.g.
        ``"series/D3_G1"``)."""
        return Series(self.path / folder)

    def results(self) -> list[Series]:
        """Every finished series, in plan order."""
        return [
            Series(self.path / f)
            for f in self.series["folder"]
            if (self.path / f / "summary.json").is_file()
        ]

    def analyze(self, **options: Any) -> "Analysis":
        """:func:`analyze` the sweep (writes ``path/analysis/``)."""
        from ._commands import analyze

        return analyze(self.path, **options)

    def __repr__(self) -> str:
        return f"silo.Sweep('{self.path}'): {len(self.series)} series, {self.run} run, {self.skipped} already finished"


class SweepStatus:
    """Where a sweep stands, after :func:`status`.

    Attributes:
        path: the sweep folder.
        series: one row per series of the plan: ``task``, ``folder``,
            ``outlet``, ``gravity``, ``state`` (``done``, ``running``,
            ``FAILED``, ``to do``), ``held`` (a running sweep leaves it
            for later), ``waiting`` (fills of a running series that wait
            for a core), ``avalanches`` (when finished), ``replicas``,
            ``recorded`` (avalanches so far; ``None``: not begun),
            ``wall_seconds`` (spent by its checkpoints), ``detail``.
        table: the status as ``silo sweep status`` prints it.
        left_core_hours: what the unfinished series still cost, by the
            plan's cost model; ``None`` where it cannot say.
        costliest: the unfinished series that costs most (its folder), or
            ``None``.
        left: that estimate in full (``core_hours``, ``series``,
            ``uncosted``, ``costliest``, ``costliest_core_hours``,
            ``fitted``, ``results``, and for a sweep run here ``cores``
            and ``wall_hours``, on this machine's cores), or ``None``.
    """

    def __init__(self, report: dict[str, Any]):
        import pandas as pd

        self.path = Path(report["path"])
        self.series: "pandas.DataFrame" = pd.DataFrame(
            report["series"],
            columns=[
                "task", "folder", "outlet", "gravity", "state", "held", "waiting",
                "avalanches", "replicas", "recorded", "wall_seconds", "detail",
            ],
        )
        self.table: str = report["table"]
        self.left: Optional[dict[str, Any]] = report["left"]
        self.left_core_hours: Optional[float] = None if self.left is None else self.left["core_hours"]
        self.costliest: Optional[str] = None if self.left is None else self.left["costliest"]

    @property
    def finished(self) -> bool:
        """Every series of the plan is done."""
        return bool((self.series["state"] == "done").all())

    def __repr__(self) -> str:
        counts = self.series["state"].value_counts()
        parts = ", ".join(f"{counts.get(k, 0)} {k}" for k in ("done", "running", "FAILED", "to do"))
        return f"silo.SweepStatus('{self.path}'): {len(self.series)} series: {parts}"


class Analysis:
    """What :func:`analyze` wrote in ``DIR/analysis/``.

    Attributes:
        path: the analysis folder (``DIR/analysis``).
        report: ``analysis.json``'s report as a dict (series, limits, fits,
            warnings, the files written).
        tables: every table of the analysis as a DataFrame, by name:
            ``series`` (one row per series: ``outlet``, ``gravity``,
            ``mean_size``, ``mean_size_sem``, ``flow_rate_per_s``, ...),
            ``limit_sizes``, ``k_fits``, ``scalings``, ``histograms``,
            ``collapse``, ``collapse_scan_*``, ``claims`` (the study's
            claims tested), and in a sweep with variants ``sensitivity``
            (and ``sensitivity_levels``).
        table: the summary ``silo analyze`` prints.
        warnings: the analysis' warnings.
    """

    def __init__(self, report: dict[str, Any], table: str):
        self.report = report
        self.path = Path(report["output_dir"])
        self.table = table
        self.warnings: list[str] = report.get("warnings", [])
        self.tables = read_tables(self.path, report.get("files", []))

    def __getitem__(self, name: str) -> "pandas.DataFrame":
        return self.tables[name]

    @property
    def series(self) -> "pandas.DataFrame":
        """The ``series`` table: one row per series."""
        return self.tables["series"]

    @cached_property
    def variants(self) -> dict[str, dict[str, "pandas.DataFrame"]]:
        """In a sweep with variants: each other variant's own tables, by
        variant name (``analysis/variants/<name>/``)."""
        out = {}
        for link in self.report.get("variant_reports", []):
            folder = self.path / link["dir"]
            out[link["name"]] = read_tables(folder, sorted(p.name for p in folder.glob("*.csv")))
        return out

    def __repr__(self) -> str:
        return f"silo.Analysis('{self.path}'): {len(self.report.get('series', []))} series, tables {sorted(self.tables)}"


class Snapshot:
    """Clogged silos side by side, the blocking arch in red: a notebook
    shows it (``_repr_png_``).

    Attributes:
        png: the PNG's bytes.
        svg: the SVG's text.
        path: the PNG written (``None`` when no ``out`` was given).
    """

    def __init__(self, png: bytes, svg: str, path: Optional[Path]):
        self.png, self.svg, self.path = png, svg, path

    def _repr_png_(self) -> bytes:
        return self.png

    def save(self, path: PathLike) -> Path:
        """Write the picture: SVG if ``path`` ends in ``.svg``, else PNG."""
        p = Path(path)
        if p.suffix.lower() == ".svg":
            p.write_text(self.svg, encoding="utf-8")
        else:
            p.write_bytes(self.png)
        return p

    def __repr__(self) -> str:
        where = f" at '{self.path}'" if self.path else ""
        return f"silo.Snapshot({len(self.png)} bytes of PNG{where})"

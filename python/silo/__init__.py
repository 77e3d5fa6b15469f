"""silo from Python: clogging of a 2D silo under varied gravity.

The same simulator, sweeps, analysis and pictures as the ``silo`` command
line, built from the same crates: for the same configuration and seed,
:func:`run` writes the same bytes as ``silo run`` (``avalanches.csv``,
``config.toml``; ``summary.json`` but for its wall time). Results come back
as pandas DataFrames.

- :func:`run` one series (``silo run``), returns a :class:`Series`;
- :func:`load` a finished series folder;
- :func:`sweep` a grid of series (``silo sweep``), returns a :class:`Sweep`;
- :func:`analyze` a sweep or any folder of series (``silo analyze``),
  returns an :class:`Analysis` with its tables as DataFrames;
- :func:`snapshot` clogged silos side by side (``silo snapshot``), returns
  a :class:`Snapshot` that a notebook displays;
- :func:`configuration` the resolved configuration a run would use.

Configuration keys are those of the ``config.toml`` a run writes, given
as dotted names: ``silo.run(**{"contact.damping": "reduced_mass"})``, or
all at once as ``config=`` (a dict, nested or dotted, or a TOML file's
path). The flags of the CLI (``outlet``, ``gravity``, ...) override the
keys, which override the file, which overrides the defaults.

Long calls release the GIL. Ctrl-C (``KeyboardInterrupt``) checkpoints a
run and raises; ``silo.run(resume=path)`` continues it to the same bytes.
Bad input raises ``ValueError`` with the CLI's message, before anything is
written; a failure while running raises ``RuntimeError``.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import tomllib
import warnings
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping, Optional, Sequence, Union

from . import _native

if TYPE_CHECKING:  # pandas is imported when a table is first read
    import pandas

__version__: str = _native.__version__
#: The commit the extension was built from (``-dirty``: with local changes),
#: as ``summary.json`` and ``provenance.json`` record it.
git_commit: str = _native.git_commit

__all__ = [
    "run",
    "load",
    "sweep",
    "analyze",
    "snapshot",
    "configuration",
    "Series",
    "Sweep",
    "Analysis",
    "Snapshot",
    "SiloWarning",
    "AVALANCHE_COLUMNS",
]

PathLike = Union[str, "os.PathLike[str]"]
#: ``None``: a bar when stderr is a terminal or in a notebook; ``True``:
#: always; ``False``: never; a callable: called as ``progress(done, total)``
#: on the calling thread (raising from it stops the run as Ctrl-C does).
Progress = Union[bool, None, Callable[[int, int], Any]]

#: The columns of ``avalanches.csv`` in order, with their pandas dtypes.
AVALANCHE_COLUMNS: dict[str, str] = dict(_native.avalanche_columns())


class SiloWarning(UserWarning):
    """A remark on a valid configuration (the CLI's ``warning:`` lines)."""


def _warn(message: str) -> None:
    warnings.warn(message, SiloWarning, stacklevel=3)


# --- arguments -------------------------------------------------------------


def _text(value: Any) -> str:
    """A value as a flag takes it (the CLI parses it)."""
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)


def _flag(argv: list[str], name: str, value: Any) -> None:
    """``--name=value``, when a value is given."""
    if value is None or value is False:
        return
    if value is True and name in _SWITCHES:
        argv.append(f"--{name}")
        return
    argv.append(f"--{name}={_text(value)}")


# Flags that take no value.
_SWITCHES = {
    "overwrite",
    "snapshots",
    "in-plan-order",
    "include-transients",
    "no-figures",
    "no-pool-replicates",
    "partial",
    "linear",
}


def _list(value: Any) -> Optional[str]:
    """A comma-separated list (``outlets``, ``gravities``)."""
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        return _text(value)
    return ",".join(_text(v) for v in value)


def _flatten(table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """Nested or dotted keys as dotted ones, in order."""
    out: list[tuple[str, Any]] = []
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.extend(_flatten(v, key + "."))
        else:
            out.append((key, v))
    return out


def _config(config: Any, keys: Mapping[str, Any]) -> tuple[Optional[str], list[tuple[str, Any]]]:
    """The configuration file's path (if ``config`` is one) and the keys:
    those of a ``config`` dict, then ``keys`` (a later key wins)."""
    path = None
    pairs: list[tuple[str, Any]] = []
    if config is None:
        pass
    elif isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
    elif isinstance(config, Mapping):
        pairs.extend(_flatten(config))
    else:
        raise ValueError(
            f"config is a TOML file's path or a dict of configuration keys, not {type(config).__name__}"
        )
    pairs.extend(_flatten(keys))
    return path, pairs


def _overrides(argv: list[str], outlet, gravity, avalanches, seed, replicas, grains, width, dt) -> None:
    for name, v in [
        ("outlet", outlet),
        ("gravity", gravity),
        ("avalanches", avalanches),
        ("seed", seed),
        ("replicas", replicas),
        ("grains", grains),
        ("width", width),
        ("dt", dt),
    ]:
        if v is not None:
            argv.append(f"--{name}={_text(v)}")


# --- progress --------------------------------------------------------------


def _in_notebook() -> bool:
    return "ipykernel" in sys.modules


class _Bar:
    """The progress of a call: tqdm where it is installed (in a notebook
    and in a terminal), else one line rewritten on stderr; or the user's
    callable."""

    def __init__(self, progress: Progress, unit: str, desc: str):
        self.callback = progress if callable(progress) else None
        if progress is None:
            stream = sys.stderr
            shown = _in_notebook() or bool(stream is not None and hasattr(stream, "isatty") and stream.isatty())
        else:
            shown = bool(progress) and self.callback is None
        self.shown, self.unit, self.desc = shown, unit, desc
        self.bar: Any = None
        self.line = False

    def __call__(self, done: int, total: int) -> None:
        if self.callback is not None:
            self.callback(done, total)
            return
        if not self.shown:
            return
        if self.bar is None and not self.line:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                self.line = True
            else:
                self.bar = tqdm(total=total, initial=done, desc=self.desc, unit=self.unit)
                return
        if self.bar is not None:
            self.bar.n = done
            self.bar.refresh()
        else:
            units = self.unit if self.unit.endswith("s") else self.unit + "s"
            sys.stderr.write(f"\r{self.desc}: {done}/{total} {units}")
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.line:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _number(v: Any) -> str:
    return "?" if v is None else f"{v:g}" if isinstance(v, float) else str(v)


# --- results ---------------------------------------------------------------


def _read_json(path: Path) -> Any:
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def _read_toml(path: Path) -> dict[str, Any]:
    with open(path, "rb") as f:
        return tomllib.load(f)


def read_avalanches(path: PathLike) -> "pandas.DataFrame":
    """An ``avalanches.csv`` as a DataFrame, each column with its dtype
    (:data:`AVALANCHE_COLUMNS`): counts ``int64``, flags ``bool``, times
    and energies ``float64`` with ``NaN`` where the CSV leaves a cell empty
    (a value that is undefined, e.g. the flow rate of an avalanche of size
    0 or 1)."""
    import pandas as pd

    floats = {c: d for c, d in AVALANCHE_COLUMNS.items() if d == "float64"}
    df = pd.read_csv(path, dtype=floats, true_values=["true"], false_values=["false"])
    for c, d in AVALANCHE_COLUMNS.items():
        if c in df.columns and d != "float64":
            df[c] = df[c].astype(d)
    return df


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
        self.path = Path(path)
        if not (self.path / "summary.json").is_file():
            if (self.path / "config.toml").is_file():
                raise ValueError(
                    f"{self.path} holds no finished series (no summary.json): "
                    f"an interrupted run continues with silo.run(resume='{self.path}')"
                )
            raise ValueError(f"{self.path} is not a series folder (no summary.json)")

    @cached_property
    def avalanches(self) -> "pandas.DataFrame":
        return read_avalanches(self.path / "avalanches.csv")

    @cached_property
    def summary(self) -> dict[str, Any]:
        return _read_json(self.path / "summary.json")

    @cached_property
    def config(self) -> dict[str, Any]:
        return _read_toml(self.path / "config.toml")

    @property
    def provenance(self) -> list[dict[str, Any]]:
        p = self.path / "provenance.json"
        return _read_json(p) if p.is_file() else []

    @property
    def table(self) -> str:
        """The summary as ``silo run`` prints it at its end."""
        text = (self.path / "summary.json").read_text(encoding="utf-8")
        return _native.summary_table(text) or json.dumps(self.summary, indent=2)

    def analyze(self, **options: Any) -> "Analysis":
        """:func:`analyze` this folder (writes ``PATH/analysis/``)."""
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
        import html

        return f"<pre>{html.escape(repr(self))}\n\n{html.escape(self.table)}</pre>"


def load(path: PathLike) -> Series:
    """Open a finished series folder (one ``silo run`` or :func:`run`
    wrote, or a sweep's ``series/D3_G1``). Raises ``ValueError`` for a
    folder without ``summary.json`` (not finished)."""
    return Series(path)


# --- run -------------------------------------------------------------------


def _run_argv(
    outlet, gravity, avalanches, seed, replicas, grains, width, dt, config_path, out,
    overwrite, threads, checkpoint_every, stall_after, vtk_every, snapshots, resume,
) -> list[str]:
    argv: list[str] = []
    _overrides(argv, outlet, gravity, avalanches, seed, replicas, grains, width, dt)
    _flag(argv, "config", config_path)
    _flag(argv, "out", out)
    _flag(argv, "overwrite", bool(overwrite))
    _flag(argv, "threads", threads)
    _flag(argv, "vtk-every", vtk_every)
    _flag(argv, "snapshots", bool(snapshots))
    _flag(argv, "resume", resume)
    _flag(argv, "checkpoint-every", checkpoint_every)
    _flag(argv, "stall-after", stall_after)
    return argv


def run(
    outlet: Optional[float] = None,
    gravity: Optional[float] = None,
    avalanches: Optional[int] = None,
    seed: Optional[int] = None,
    replicas: Optional[int] = None,
    config: Union[PathLike, Mapping[str, Any], None] = None,
    out: Optional[PathLike] = None,
    *,
    grains: Optional[int] = None,
    width: Optional[float] = None,
    dt: Optional[float] = None,
    overwrite: bool = False,
    threads: int = 0,
    checkpoint_every: float = 60.0,
    stall_after: Optional[float] = None,
    vtk_every: Optional[int] = None,
    snapshots: bool = False,
    resume: Optional[PathLike] = None,
    progress: Progress = None,
    **keys: Any,
) -> Series:
    """Run one clogging series, as ``silo run`` does, and return it.

    Args:
        outlet: outlet width D in grain diameters (``--outlet``) [default: 3,
            or the configuration's].
        gravity: Gamma, in units of g (``--gravity``) [default: 1].
        avalanches: avalanches to record in the statistics [default: 20].
        seed: seed of the series [default: 1].
        replicas: independent silos run in parallel and pooled [default: 1].
        config: the base configuration: a TOML file's path (any key of a
            run's ``config.toml``), or a dict of keys, nested
            (``{"silo": {"grains": 80}}``) or dotted (``{"silo.grains": 80}``).
        out: output folder [default: a fresh one under ``./runs/``]; a
            non-empty one is refused unless ``overwrite``.
        grains: number of mobile grains (``silo.grains``) [default: 630].
        width: silo width W (``silo.width``) [default: 18].
        dt: time step in tau (``numerics.dt``) [default: the schedule].
        overwrite: write into a non-empty ``out``, first removing the old
            run's results there.
        threads: worker threads (0: one per replica, up to the cores);
            results do not depend on it.
        checkpoint_every: seconds of wall time between checkpoints (one is
            also written at each avalanche's end).
        stall_after: stop with the checkpoints when a replica records no
            avalanche for this many seconds [default: never].
        vtk_every: write a ParaView frame every N steps into ``out/vtk/``.
        snapshots: write a PNG and SVG of each clog into ``out/snapshots/``.
        resume: continue the interrupted run in this folder from its
            checkpoints (with its own ``config.toml``: no other parameter).
        progress: ``None``: a progress bar (tqdm if installed) when stderr is
            a terminal or in a notebook; ``True``/``False``: always/never; or
            a callable ``progress(done, total)``, called on this thread as
            avalanches are counted (an exception from it stops the run with
            its checkpoints and is raised).
        **keys: any key of ``config.toml`` by its dotted name, e.g.
            ``**{"contact.damping": "reduced_mass", "silo.wall_friction": 0.3}``;
            ``None`` gives a key its default. A string is read as the CLI reads
            a value (``"30"`` is 30) for a key that does not hold a string.

    Returns:
        The finished :class:`Series`.

    Raises:
        ValueError: bad input, with the CLI's message; nothing is written.
        KeyboardInterrupt: Ctrl-C; the run's checkpoints are written, and
            ``silo.run(resume=path)`` continues it to the same bytes.
        RuntimeError: a failure while running (the CLI's message).
    """
    config_path, pairs = _config(config, keys)
    argv = _run_argv(
        outlet, gravity, avalanches, seed, replicas, grains, width, dt, config_path, out,
        overwrite, threads, checkpoint_every, stall_after, vtk_every, snapshots, resume,
    )
    bar = _Bar(progress, "avalanche", "silo run")
    try:
        path = _native.run(argv, pairs, progress=bar, warn=_warn)
    finally:
        bar.close()
    return Series(path)


def configuration(
    outlet: Optional[float] = None,
    gravity: Optional[float] = None,
    avalanches: Optional[int] = None,
    seed: Optional[int] = None,
    replicas: Optional[int] = None,
    config: Union[PathLike, Mapping[str, Any], None] = None,
    *,
    grains: Optional[int] = None,
    width: Optional[float] = None,
    dt: Optional[float] = None,
    resume: Optional[PathLike] = None,
    **keys: Any,
) -> dict[str, Any]:
    """The resolved configuration :func:`run` would use with these
    arguments (every key, the scheduled ones written out: the
    ``config.toml`` it would write), as a dict. Writes nothing; raises
    ``ValueError`` as :func:`run` does; its warnings are issued as
    :class:`SiloWarning`.

    Args:
        outlet, gravity, avalanches, seed, replicas, grains, width, dt:
            the flags of :func:`run`, over the keys.
        config: a TOML file's path or a dict of keys, as for :func:`run`.
        resume: the folder of a run to resume: its own configuration.
        **keys: dotted configuration keys, as for :func:`run`.
    """
    config_path, pairs = _config(config, keys)
    argv: list[str] = []
    _overrides(argv, outlet, gravity, avalanches, seed, replicas, grains, width, dt)
    _flag(argv, "config", config_path)
    _flag(argv, "resume", resume)
    text, warns = _native.configuration(argv, pairs)
    for w in warns:
        _warn(w)
    return tomllib.loads(text)


# --- sweep -----------------------------------------------------------------


def _value(v: Any) -> str:
    """A value as ``--vary`` and ``--variant`` take it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    return _text(v)


class Sweep:
    """A sweep folder after :func:`sweep`.

    Attributes:
        path: the sweep folder (series in ``path/series/...``).
        series: one row per series of the plan: ``variant``, ``outlet``,
            ``gravity``, ``folder`` (relative to ``path``), ``outcome``
            (``ran``, ``skipped``: finished before, ``failed``, ``busy``:
            another sweep holds it), ``message``, and from its summary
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
        return analyze(self.path, **options)

    def __repr__(self) -> str:
        return f"silo.Sweep('{self.path}'): {len(self.series)} series, {self.run} run, {self.skipped} already finished"


def sweep(
    outlets: Union[Sequence[float], str, None] = None,
    gravities: Union[Sequence[float], str, None] = None,
    out: Optional[PathLike] = None,
    *,
    avalanches: Optional[int] = None,
    seed: Optional[int] = None,
    config: Union[PathLike, Mapping[str, Any], None] = None,
    grid: Optional[PathLike] = None,
    vary: Optional[Mapping[str, Any]] = None,
    variants: Optional[Sequence[Mapping[str, Any]]] = None,
    design: Optional[str] = None,
    replicates: Optional[int] = None,
    exclude: Optional[Sequence[tuple[float, float]]] = None,
    jobs: int = 0,
    in_plan_order: bool = False,
    start_first: Optional[Sequence[str]] = None,
    stall_after: Optional[float] = None,
    progress: Progress = None,
    **keys: Any,
) -> Sweep:
    """Run a sweep here, as ``silo sweep`` does: every series of the grid
    (outlets x gravities, per variant) into ``out/series/``, in parallel,
    resumable (a second call skips finished series, continues interrupted
    ones).

    Args:
        outlets: outlet widths D (``--outlets``).
        gravities: gravities Gamma (``--gravities``).
        out: the sweep folder (required).
        avalanches: avalanches per series [default: 20, or the grid's].
        seed: seed of the sweep; each series derives its own.
        config: base configuration of every series: a TOML file's path or a
            dict of keys (as for :func:`run`).
        grid: a grid file (TOML: outlets, gravities, avalanches, seed,
            ``[base]``, ``[vary]``, ``[[variant]]``); the arguments override it.
        vary: keys to vary, each with its values
            (``{"silo.wall_friction": [0.3, 0.6]}``) (``--vary``).
        variants: variants setting several keys at once
            (``[{"silo.width": 30, "silo.grains": 1050}]``) (``--variant``).
        design: ``"ofat"`` (one factor at a time) or ``"full"``.
        replicates: run the baseline this many times with seeds of its own.
        exclude: points ``(D, Gamma)`` left out of the grid.
        jobs: series run at once (0: one per core).
        in_plan_order: start series in plan order, not slowest first.
        start_first: variants, series or points to start first.
        stall_after: stop a series whose replica records no avalanche for
            this many seconds (it resumes at the next call).
        progress: as for :func:`run`, counting finished series.
        **keys: dotted keys set on the base configuration (not ``seed``,
            ``avalanches``, ``silo.outlet``, ``protocol.gravity``: the grid
            sets them per series).

    Returns:
        The :class:`Sweep`, with one row per series.

    Raises:
        ValueError: bad input (the CLI's message); nothing is written.
        KeyboardInterrupt: Ctrl-C; running series are checkpointed, the
            same call continues them.
        RuntimeError: a series failed (the others ran; the call again
            redoes it).
    """
    if out is None:
        raise ValueError("silo.sweep needs out=: the sweep folder (results go to out/series/...)")
    config_path, pairs = _config(config, keys)
    argv: list[str] = []
    _flag(argv, "outlets", _list(outlets))
    _flag(argv, "gravities", _list(gravities))
    _flag(argv, "avalanches", avalanches)
    _flag(argv, "seed", seed)
    _flag(argv, "grid", grid)
    _flag(argv, "config", config_path)
    for key, values in (vary or {}).items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            values = [values]
        argv.append(f"--vary={key}=" + ",".join(_value(v) for v in values))
    for variant in variants or []:
        argv.append("--variant=" + " ".join(f"{k}={_value(v)}" for k, v in _flatten(variant)))
    _flag(argv, "design", design)
    _flag(argv, "replicates", replicates)
    for point in exclude or []:
        d, g = point
        argv.append(f"--exclude={_text(d)}:{_text(g)}")
    _flag(argv, "out", out)
    _flag(argv, "jobs", jobs)
    _flag(argv, "in-plan-order", bool(in_plan_order))
    for s in start_first or []:
        argv.append(f"--start-first={s}")
    _flag(argv, "stall-after", stall_after)
    bar = _Bar(progress, "series", "silo sweep")
    try:
        report = _native.sweep(argv, pairs, progress=bar, warn=_warn)
    finally:
        bar.close()
    return Sweep(json.loads(report))


# --- analysis --------------------------------------------------------------


def _tables(folder: Path, files: Iterable[str]) -> dict[str, "pandas.DataFrame"]:
    import pandas as pd

    out = {}
    for f in files:
        if f.endswith(".csv") and "/" not in f:
            out[f[: -len(".csv")]] = pd.read_csv(folder / f)
    return out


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
        self.tables = _tables(self.path, report.get("files", []))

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
            out[link["name"]] = _tables(folder, sorted(p.name for p in folder.glob("*.csv")))
        return out

    def __repr__(self) -> str:
        return f"silo.Analysis('{self.path}'): {len(self.report.get('series', []))} series, tables {sorted(self.tables)}"


def analyze(
    path: PathLike,
    *,
    include_transients: bool = False,
    min_avalanches: int = 20,
    figures: bool = True,
    baseline: str = "baseline",
    pool_replicates: bool = True,
    partial: bool = False,
) -> Analysis:
    """Analyse a sweep (or any folder of series), as ``silo analyze``
    does: writes ``path/analysis/`` (tables, figures, ``report.html``) and
    returns its tables as DataFrames.

    Args:
        path: the sweep folder (series folders are found below it).
        include_transients: count each replica's first avalanche.
        min_avalanches: series with fewer avalanches are flagged as sparse.
        figures: write the SVG and PNG figures (the tables always).
        baseline: in a sweep with variants, the one the others are compared with.
        pool_replicates: compare the variants with the baseline pooled with
            its replicates (``False``: the baseline's folder alone).
        partial: include the unfinished series (a sweep's ``*.partial``
            folders, a run in progress) with the avalanches recorded so
            far, marked interim (safe while they run).

    Raises:
        ValueError: no usable series there, or another refusal of the CLI.
    """
    argv = [_text(path)]
    _flag(argv, "include-transients", bool(include_transients))
    _flag(argv, "min-avalanches", min_avalanches)
    _flag(argv, "no-figures", not figures)
    _flag(argv, "baseline", baseline)
    _flag(argv, "no-pool-replicates", not pool_replicates)
    _flag(argv, "partial", bool(partial))
    report, table = _native.analyze(argv)
    return Analysis(json.loads(report), table)


# --- snapshot --------------------------------------------------------------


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


def snapshot(
    outlets: Union[Sequence[float], str] = (2.5, 4.5),
    gravity: float = 1.0,
    seed: int = 1,
    *,
    config: Union[PathLike, Mapping[str, Any], None] = None,
    out: Optional[PathLike] = None,
    width_px: int = 1600,
    height_px: int = 1300,
    linear: bool = False,
    **keys: Any,
) -> Snapshot:
    """Run one silo per outlet to its first clog and draw them side by
    side, as ``silo snapshot`` does (the study's Fig. 1).

    Args:
        outlets: outlet widths D, one clogged silo each (1 to 16).
        gravity: Gamma of every panel.
        seed: seed of every panel.
        config: base configuration (a TOML path or a dict of keys).
        out: file stem: writes ``STEM.png``, ``STEM.svg`` and ``STEM.json``
            (the frames) [default: nothing kept on disk].
        width_px, height_px: the picture's size in pixels (16 to 16384).
        linear: colour by speed on a linear axis instead of the log axis
            that shows a clog's creep.
        **keys: dotted configuration keys, as for :func:`run`.

    Returns:
        The :class:`Snapshot` (``snapshot._repr_png_()`` is its PNG).
    """
    config_path, pairs = _config(config, keys)

    def argv_for(stem: str) -> list[str]:
        argv: list[str] = []
        _flag(argv, "outlets", _list(outlets))
        _flag(argv, "gravity", gravity)
        _flag(argv, "seed", seed)
        _flag(argv, "config", config_path)
        _flag(argv, "out", stem)
        _flag(argv, "width-px", width_px)
        _flag(argv, "height-px", height_px)
        _flag(argv, "linear", bool(linear))
        return argv

    if out is not None:
        png, svg = _native.snapshot(argv_for(_text(out)), pairs, warn=_warn)
        return Snapshot(Path(png).read_bytes(), Path(svg).read_text(encoding="utf-8"), Path(png))
    with tempfile.TemporaryDirectory(prefix="silo-snapshot-") as tmp:
        png, svg = _native.snapshot(argv_for(os.path.join(tmp, "snapshot")), pairs, warn=_warn)
        return Snapshot(Path(png).read_bytes(), Path(svg).read_text(encoding="utf-8"), None)

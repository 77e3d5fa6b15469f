"""The calls: :func:`run`, :func:`configuration`, :func:`load`,
:func:`sweep`, :func:`status`, :func:`analyze` and :func:`snapshot`. Each hands its
arguments by name to the extension, which parses them as the CLI's flags:
an argument left ``None`` is not given, so the CLI's default holds (each
docstring states it, as ``silo <command> --help`` does)."""

from __future__ import annotations

import json
import os
import tempfile
import tomllib
import warnings
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

from . import _native
from ._arguments import PathLike, config_and_keys, exclude_flags, variant_flags, vary_flags
from ._progress import Bar, Progress
from ._results import Analysis, Series, Snapshot, Sweep, SweepStatus, folder

Config = Union[PathLike, Mapping[str, Any], None]


class SiloWarning(UserWarning):
    """A remark on a valid configuration (the CLI's ``warning:`` lines)."""


def _warn(message: str) -> None:
    warnings.warn(message, SiloWarning, stacklevel=3)


def run(
    outlet: Optional[float] = None,
    gravity: Optional[float] = None,
    avalanches: Optional[int] = None,
    seed: Optional[int] = None,
    replicas: Optional[int] = None,
    config: Config = None,
    out: Optional[PathLike] = None,
    *,
    grains: Optional[int] = None,
    width: Optional[float] = None,
    dt: Optional[float] = None,
    overwrite: Optional[bool] = None,
    threads: Optional[int] = None,
    checkpoint_every: Optional[float] = None,
    stall_after: Optional[float] = None,
    vtk_every: Optional[int] = None,
    snapshots: Optional[bool] = None,
    resume: Optional[PathLike] = None,
    progress: Progress = None,
    **keys: Any,
) -> Series:
    """Run one clogging series, as ``silo run`` does, and return it.

    The arguments override the keys, which override ``config``, which
    overrides the defaults; ``None`` leaves an argument to them.

    Args:
        outlet: outlet width D in grain diameters (``silo.outlet``) [default: 3].
        gravity: Gamma, in units of g (``protocol.gravity``) [default: 1].
        avalanches: avalanches to record in the statistics [default: 20].
        seed: seed of the series [default: 1].
        replicas: independent silos run in parallel and pooled [default: 1].
        config: the base configuration: a TOML file's path (any key of a
            run's ``config.toml``), or a dict of keys, nested
            (``{"silo": {"grains": 80}}``) or dotted (``{"silo.grains": 80}``).
        out: output folder [default: a fresh one under ./runs/]; a
            non-empty one is refused unless ``overwrite``.
        grains: number of mobile grains (``silo.grains``) [default: 630].
        width: silo width W (``silo.width``) [default: 18].
        dt: time step in tau (``numerics.dt``) [default: the schedule of docs/model.md §4].
        overwrite: write into a non-empty ``out``, first removing the old
            run's results there.
        threads: worker threads, 0 for one per replica (up to the cores);
            results do not depend on it [default: 0].
        checkpoint_every: seconds of wall time between checkpoints (one is
            also written at each avalanche's end) [default: 60].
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
        ValueError: bad input, naming the argument as given; nothing is
            written.
        KeyboardInterrupt: Ctrl-C; the run's checkpoints are written, and
            ``silo.run(resume=path)`` continues it to the same bytes.
        RuntimeError: a failure while running (the CLI's message).
    """
    config_path, pairs = config_and_keys(config, keys)
    args = dict(
        outlet=outlet, gravity=gravity, avalanches=avalanches, seed=seed, replicas=replicas,
        grains=grains, width=width, dt=dt, config=config_path, out=out, overwrite=overwrite,
        threads=threads, checkpoint_every=checkpoint_every, stall_after=stall_after,
        vtk_every=vtk_every, snapshots=snapshots, resume=resume,
    )
    bar = Bar(progress, "avalanche", "silo run")
    try:
        path = _native.run(list(args.items()), pairs, progress=bar if bar.wanted else None, warn=_warn)
    finally:
        bar.close()
    return Series(path)


def configuration(
    outlet: Optional[float] = None,
    gravity: Optional[float] = None,
    avalanches: Optional[int] = None,
    seed: Optional[int] = None,
    replicas: Optional[int] = None,
    config: Config = None,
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
            the arguments of :func:`run`, over the keys.
        config: a TOML file's path or a dict of keys, as for :func:`run`.
        resume: the folder of a run to resume: its own configuration.
        **keys: dotted configuration keys, as for :func:`run`.
    """
    config_path, pairs = config_and_keys(config, keys)
    args = dict(
        outlet=outlet, gravity=gravity, avalanches=avalanches, seed=seed, replicas=replicas,
        grains=grains, width=width, dt=dt, config=config_path, resume=resume,
    )
    text, warns = _native.configuration(list(args.items()), pairs)
    for w in warns:
        _warn(w)
    return tomllib.loads(text)


def load(path: PathLike) -> Series:
    """Open a finished series folder (one ``silo run`` or :func:`run`
    wrote, or a sweep's ``series/D3_G1``). Raises ``ValueError`` for a
    folder without ``summary.json`` (not finished), or whose
    ``summary.json`` is not a summary."""
    return Series(path)


def sweep(
    outlets: Union[Sequence[float], str, None] = None,
    gravities: Union[Sequence[float], str, None] = None,
    out: Optional[PathLike] = None,
    *,
    avalanches: Optional[int] = None,
    seed: Optional[int] = None,
    config: Config = None,
    grid: Optional[PathLike] = None,
    vary: Optional[Mapping[str, Any]] = None,
    variants: Optional[Sequence[Mapping[str, Any]]] = None,
    design: Optional[str] = None,
    replicates: Optional[int] = None,
    exclude: Optional[Sequence[tuple[float, float]]] = None,
    jobs: Optional[int] = None,
    in_plan_order: Optional[bool] = None,
    start_first: Optional[Sequence[str]] = None,
    hold: Optional[Sequence[str]] = None,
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
        design: ``"ofat"`` (one factor at a time) or ``"full"`` [default: ofat, or the grid's].
        replicates: run the baseline this many times with seeds of its own
            [default: 1, or the grid's].
        exclude: points ``(D, Gamma)`` left out of the grid.
        jobs: series run at once, 0 for one per core; their fills share that many threads [default: 0].
        in_plan_order: start series in plan order, not slowest first.
        start_first: variants, series or points to start first.
        hold: variants, series or points left for a later call: not
            started, nor continued, their folders untouched.
        stall_after: stop a series whose replica records no avalanche for
            this many seconds (it resumes at the next call) [default: never].
        progress: as for :func:`run`, counting finished series.
        **keys: dotted keys set on the base configuration (not ``seed``,
            ``avalanches``, ``silo.outlet``, ``protocol.gravity``: the grid
            sets them per series).

    Returns:
        The :class:`Sweep`, with one row per series.

    Raises:
        ValueError: bad input, naming the argument as given; nothing is
            written.
        KeyboardInterrupt: Ctrl-C; running series are checkpointed, the
            same call continues them.
        RuntimeError: a series failed (the others ran; the call again
            redoes it).
    """
    if out is None:
        raise ValueError("silo.sweep needs out=: the sweep folder (results go to out/series/...)")
    config_path, pairs = config_and_keys(config, keys)
    args = dict(
        outlets=outlets, gravities=gravities, avalanches=avalanches, seed=seed, grid=grid,
        config=config_path, vary=vary_flags(vary), variant=variant_flags(variants), design=design,
        replicates=replicates, exclude=exclude_flags(exclude), out=out, jobs=jobs,
        in_plan_order=in_plan_order, start_first=start_first, hold=hold, stall_after=stall_after,
    )
    bar = Bar(progress, "series", "silo sweep")
    try:
        report = _native.sweep(list(args.items()), pairs, progress=bar if bar.wanted else None, warn=_warn)
    finally:
        bar.close()
    return Sweep(json.loads(report))


def status(path: PathLike, *, runs: Optional[PathLike] = None) -> SweepStatus:
    """Where the sweep in ``path`` stands, as ``silo sweep status`` says
    it: each series done, running, failed or to do, with the avalanches
    its checkpoints hold, and what the unfinished series still cost. It
    reads files only: safe while the sweep runs.

    Args:
        path: the sweep folder (a local sweep's or a SLURM one's).
        runs: the results folder whose finished series the cost model is
            fitted to [default: the sweep folder's parent].

    Raises:
        ValueError: ``path`` is no sweep folder, or ``runs`` no folder.
    """
    report = _native.status(folder("path", path), None if runs is None else folder("runs", runs))
    return SweepStatus(json.loads(report))


def analyze(
    path: PathLike,
    *,
    include_transients: Optional[bool] = None,
    min_avalanches: Optional[int] = None,
    figures: Optional[bool] = None,
    baseline: Optional[str] = None,
    pool_replicates: Optional[bool] = None,
    partial: Optional[bool] = None,
) -> Analysis:
    """Analyse a sweep (or any folder of series), as ``silo analyze``
    does: writes ``path/analysis/`` (tables, figures, ``report.html``) and
    returns its tables as DataFrames.

    Args:
        path: the sweep folder (series folders are found below it).
        include_transients: count each replica's first avalanche.
        min_avalanches: series with fewer avalanches are flagged as sparse [default: 20].
        figures: write the SVG and PNG figures (the tables always); ``False``
            leaves them out.
        baseline: in a sweep with variants, the one the others are compared
            with [default: baseline].
        pool_replicates: compare the variants with the baseline pooled with
            its replicates; ``False``: with the baseline's folder alone.
        partial: include the unfinished series (a sweep's ``*.partial``
            folders, a run in progress) with the avalanches recorded so
            far, marked interim (safe while they run).

    Raises:
        ValueError: no usable series there, or another refusal of the CLI.
        KeyboardInterrupt: Ctrl-C; the analysis stops between two of its
            steps, and the message says what of it was written.
    """
    args = dict(
        path=folder("path", path), include_transients=include_transients,
        min_avalanches=min_avalanches, no_figures=None if figures is None else not figures,
        baseline=baseline, no_pool_replicates=None if pool_replicates is None else not pool_replicates,
        partial=partial,
    )
    report, table = _native.analyze(list(args.items()))
    return Analysis(json.loads(report), table)


def snapshot(
    outlets: Union[Sequence[float], str, None] = None,
    gravity: Optional[float] = None,
    seed: Optional[int] = None,
    *,
    config: Config = None,
    out: Optional[PathLike] = None,
    width_px: Optional[int] = None,
    height_px: Optional[int] = None,
    linear: Optional[bool] = None,
    **keys: Any,
) -> Snapshot:
    """Run one silo per outlet to its first clog and draw them side by
    side, as ``silo snapshot`` does (the study's Fig. 1).

    Args:
        outlets: outlet widths D, one clogged silo each (1 to 16) [default: 2.5,4.5].
        gravity: Gamma of every panel [default: 1].
        seed: seed of every panel [default: 1].
        config: base configuration (a TOML path or a dict of keys).
        out: file stem: writes ``STEM.png``, ``STEM.svg`` and ``STEM.json``
            (the frames) [default: nothing kept on disk].
        width_px: the picture's width in pixels (16 to 16384) [default: 1600].
        height_px: the picture's height in pixels (16 to 16384) [default: 1300].
        linear: colour by speed on a linear axis instead of the log axis
            that shows a clog's creep.
        **keys: dotted configuration keys, as for :func:`run`.

    Returns:
        The :class:`Snapshot` (``snapshot._repr_png_()`` is its PNG).
    """
    config_path, pairs = config_and_keys(config, keys)

    def draw(stem: Any) -> tuple[str, str]:
        args = dict(
            outlets=outlets, gravity=gravity, seed=seed, config=config_path, out=stem,
            width_px=width_px, height_px=height_px, linear=linear,
        )
        return _native.snapshot(list(args.items()), pairs, warn=_warn)

    if out is not None:
        png, svg = draw(out)
        return Snapshot(Path(png).read_bytes(), Path(svg).read_text(encoding="utf-8"), Path(png))
    with tempfile.TemporaryDirectory(prefix="silo-snapshot-") as tmp:
        png, svg = draw(os.path.join(tmp, "snapshot"))
        return Snapshot(Path(png).read_bytes(), Path(svg).read_text(encoding="utf-8"), None)

"""silo from Python: clogging of a 2D silo under varied gravity.

The same simulator, sweeps, analysis and pictures as the ``silo`` command
line, built from the same crates: for the same configuration and seed,
:func:`run` writes the same bytes as ``silo run`` (``avalanches.csv``,
``config.toml``; ``summary.json`` but for its wall time). Results come back
as pandas DataFrames.

- :func:`run` one series (``silo run``), returns a :class:`Series`;
- :func:`load` a finished series folder;
- :func:`sweep` a grid of series (``silo sweep``), returns a :class:`Sweep`;
- :func:`status` where a sweep stands (``silo sweep status``), returns a
  :class:`SweepStatus`;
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

An argument left ``None`` takes the CLI's default, which each docstring
states as ``silo <command> --help`` does.

Long calls release the GIL. Ctrl-C (``KeyboardInterrupt``) checkpoints a
run and raises; ``silo.run(resume=path)`` continues it to the same bytes.
Bad input raises ``ValueError`` naming the argument as given, before
anything is written; a failure while running raises ``RuntimeError``.

The package's modules: ``_commands`` (the calls), ``_arguments`` (Python
values as the flags take them), ``_progress`` (the progress bar),
``_tables`` (the readers of a series' files) and ``_results`` (the
classes the calls return).
"""

from . import _native
from ._commands import SiloWarning, analyze, configuration, load, run, snapshot, status, sweep
from ._progress import Progress
from ._results import Analysis, Series, Snapshot, Sweep, SweepStatus
from ._tables import AVALANCHE_COLUMNS, read_avalanches

__version__: str = _native.__version__
#: The commit the extension was built from (``-dirty``: with local changes),
#: as ``summary.json`` and ``provenance.json`` record it.
git_commit: str = _native.git_commit

__all__ = [
    "run",
    "load",
    "sweep",
    "status",
    "analyze",
    "snapshot",
    "configuration",
    "read_avalanches",
    "Series",
    "Sweep",
    "SweepStatus",
    "Analysis",
    "Snapshot",
    "SiloWarning",
    "AVALANCHE_COLUMNS",
]

"""The files of a series and of an analysis read into Python: JSON and
TOML as dicts, CSV tables as pandas DataFrames. A file that cannot be read
raises ``ValueError`` naming it."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable

from . import _native
from ._arguments import PathLike

if TYPE_CHECKING:  # pandas is imported when a table is first read
    import pandas

#: The columns of ``avalanches.csv`` in order, with their pandas dtypes.
AVALANCHE_COLUMNS: dict[str, str] = dict(_native.avalanche_columns())


def read_json(path: Path, kind: type = dict) -> Any:
    """A JSON file that holds a ``kind`` (an object: ``dict``; a list)."""
    try:
        with open(path, encoding="utf-8") as f:
            value = json.load(f)
    except (ValueError, UnicodeDecodeError) as e:
        raise ValueError(f"malformed {path}: {e}") from None
    if not isinstance(value, kind):
        want = "an object" if kind is dict else "a list"
        raise ValueError(f"malformed {path}: {want} expected, not {type(value).__name__}")
    return value


def read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (ValueError, UnicodeDecodeError) as e:
        raise ValueError(f"malformed {path}: {e}") from None


def read_avalanches(path: PathLike) -> "pandas.DataFrame":
    """An ``avalanches.csv`` as a DataFrame, each column with its dtype
    (:data:`AVALANCHE_COLUMNS`): counts ``int64``, flags ``bool``, times
    and energies ``float64`` with ``NaN`` where the CSV leaves a cell empty
    (a value that is undefined, e.g. the flow rate of an avalanche of size
    0 or 1). Raises ``ValueError`` naming the file when it is not one."""
    import pandas as pd

    floats = {c: d for c, d in AVALANCHE_COLUMNS.items() if d == "float64"}
    try:
        df = pd.read_csv(path, dtype=floats, true_values=["true"], false_values=["false"])
        missing = [c for c in AVALANCHE_COLUMNS if c not in df.columns]
        if missing:
            raise ValueError(f"no column {', '.join(missing)}")
        for c, d in AVALANCHE_COLUMNS.items():
            if d != "float64":
                df[c] = df[c].astype(d)
    except (ValueError, TypeError, pd.errors.ParserError) as e:
        raise ValueError(f"malformed {path}: {e}") from None
    return df


def read_tables(folder: Path, files: Iterable[str]) -> dict[str, "pandas.DataFrame"]:
    """The CSV tables among ``files`` of ``folder``, by name."""
    import pandas as pd

    out = {}
    for f in files:
        if f.endswith(".csv") and "/" not in f:
            out[f[: -len(".csv")]] = pd.read_csv(folder / f)
    return out


def summary_table(path: Path) -> str:
    """The summary ``silo run`` prints at its end, of a ``summary.json``."""
    text = path.read_text(encoding="utf-8")
    return _native.summary_table(text) or json.dumps(read_json(path), indent=2)

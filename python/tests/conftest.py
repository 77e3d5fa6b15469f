"""Shared fixtures: the `silo` binary to compare with, a tiny silo, and
one reference series that several tests read."""

import inspect
import json
import os
import re
import subprocess
from pathlib import Path

import pytest

import silo

ROOT = Path(__file__).resolve().parents[2]

#: A silo small enough that a series of a few avalanches takes seconds:
#: 60 grains, width 8, a clog declared after 4000 quiet steps.
TINY_KEYS = {"silo.grains": 60, "silo.width": 8.0, "protocol.clog_window": 4000}
#: The same as a configuration file, for the binary.
TINY_TOML = "[silo]\ngrains = 60\nwidth = 8.0\n\n[protocol]\nclog_window = 4000\n"
#: The reference series: two replicas, so the threads are exercised too.
REFERENCE = dict(outlet=2.5, gravity=1, avalanches=6, seed=3, replicas=2)

#: Fields of summary.json that differ between two runs of one configuration
#: by nature: the wall time, the rate computed from it, the core time.
WALL_TIME_FIELDS = ("wall_seconds", "grain_steps_per_second", "core_seconds")


def cli_path():
    """The binary to compare with: $SILO_CLI, else target/release/silo,
    else target/debug/silo (as `cargo test` builds it, optimised)."""
    env = os.environ.get("SILO_CLI")
    candidates = [Path(env)] if env else [ROOT / "target" / p / "silo" for p in ("release", "debug")]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    return None


@pytest.fixture(scope="session")
def cli():
    """The `silo` binary; skipped when absent, unless SILO_REQUIRE_CLI=1 (CI)."""
    path = cli_path()
    if path is None:
        msg = (
            "no silo binary to compare with: build it with `cargo build --release` "
            "at the repository root (or `cargo test`), or set SILO_CLI"
        )
        if os.environ.get("SILO_REQUIRE_CLI") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return path


#: Seconds a call of the binary may take: a refusal is immediate, a tiny
#: series or sweep takes seconds.
CLI_TIMEOUT = 300


def run_cli(cli, *args, cwd=None):
    """Run the binary; returns (exit code, stderr's error line or '')."""
    p = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=CLI_TIMEOUT)
    errors = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
    return p.returncode, errors[0][len("error: "):] if errors else ""


@pytest.fixture(scope="session")
def tiny_toml(tmp_path_factory):
    p = tmp_path_factory.mktemp("config") / "tiny.toml"
    p.write_text(TINY_TOML)
    return p


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    """The reference series, run once by silo.run, uninterrupted."""
    out = tmp_path_factory.mktemp("reference") / "run"
    return silo.run(**REFERENCE, out=out, progress=False, **TINY_KEYS)


#: Whether the binary compared with is built from this checkout, as the
#: extension is (CI builds both): then summary.json's `git_commit` names
#: the same commit (one build may have seen local changes: `-dirty`).
SAME_BUILD = os.environ.get("SILO_REQUIRE_CLI") == "1"


def commit(summary):
    """The commit a summary names, without `-dirty`."""
    return summary["git_commit"].removesuffix("-dirty")


def same_results(a: Path, b: Path, other_build: bool = False):
    """Assert two series folders hold the same results: avalanches.csv and
    config.toml byte for byte, summary.json but its wall time (and, for a
    binary built from another commit, the commit it names)."""
    for name in ("avalanches.csv", "config.toml"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    if other_build and SAME_BUILD:
        assert commit(sa) == commit(sb)
    for s in (sa, sb):
        for f in WALL_TIME_FIELDS + (("git_commit",) if other_build else ()):
            s.pop(f)
    assert sa == sb


def documented(f):
    """The entries of a docstring's ``Args:`` section, by argument name
    (``**keys`` for the keywords): each entry's text, its lines joined. An
    entry may name several arguments (``outlet, gravity: ...``)."""
    entries, current = {}, None
    lines = inspect.getdoc(f).splitlines()
    start = lines.index("Args:") + 1
    for line in lines[start:]:
        if line and not line.startswith(" "):
            break  # the next section
        m = re.match(r"^    ((?:\*\*)?\w+(?:, \w+)*): ?(.*)$", line)
        if m:
            current = [m.group(2)]
            for name in m.group(1).split(", "):
                entries[name] = current
        elif current is not None and line.strip():
            current.append(line.strip())
    return {name: " ".join(text) for name, text in entries.items()}

"""Python's defaults are the CLI's: every argument that is a flag of the
command defaults to None (the flag is then not given), and its docstring
states the default that `silo <command> --help` states."""

import inspect
import re
import subprocess

import pytest

import silo
from conftest import CLI_TIMEOUT, documented

#: Each function and the command whose flags its arguments are.
COMMANDS = [(silo.run, "run"), (silo.sweep, "sweep"), (silo.analyze, "analyze"), (silo.snapshot, "snapshot")]

#: Arguments whose default differs from the flag's on purpose, and why.
DIFFERENT = {
    ("snapshot", "out"): "without out= the picture is kept in memory, not written",
}

DEFAULT = re.compile(r"\[default: ([^\]]*)\]")


def cli_defaults(cli, command):
    """The `[default: ...]` texts of each flag in `silo COMMAND --help`."""
    text = subprocess.run([str(cli), command, "--help"], capture_output=True, text=True, check=True, timeout=CLI_TIMEOUT).stdout
    flags = {}
    for line in text.splitlines():
        m = re.match(r"^\s+--([\w-]+)", line)
        if m:
            current = flags.setdefault(m.group(1), [])
        elif line and not line.startswith(" "):
            current = None  # the next section
            continue
        if current is not None:
            current.extend(DEFAULT.findall(line))
    return flags


@pytest.mark.parametrize("f,command", COMMANDS, ids=[c for _, c in COMMANDS])
def test_the_docstring_states_the_cli_s_defaults(f, command, cli):
    flags = cli_defaults(cli, command)
    entries = documented(f)
    checked = 0
    for name in inspect.signature(f).parameters:
        flag = name.replace("_", "-")
        if flag not in flags or (command, name) in DIFFERENT:
            continue
        assert DEFAULT.findall(entries[name]) == flags[flag], f"silo.{f.__name__}({name}=...) against {command} --{flag}"
        checked += flags[flag] != []
    assert checked >= 2, "the help lists defaults"


@pytest.mark.parametrize("f,command", COMMANDS + [(silo.configuration, "run")], ids=[c for _, c in COMMANDS] + ["configuration"])
def test_every_flag_argument_defaults_to_none(f, command, cli):
    flags = cli_defaults(cli, command)
    flags.update({"figures": [], "pool-replicates": []})  # --no-figures, --no-pool-replicates
    for name, p in inspect.signature(f).parameters.items():
        if name.replace("_", "-") in flags:
            assert p.default is None, f"silo.{f.__name__}({name}={p.default!r}): the CLI decides"

"""silo.run against the binary, and what a Series gives back."""

import inspect
import sys
import json
import math

import pytest

import silo
from conftest import REFERENCE, SAME_BUILD, TINY_KEYS, WALL_TIME_FIELDS, commit, documented, run_cli, same_results
from silo._progress import Bar


def test_run_writes_the_same_bytes_as_the_binary(cli, reference, tiny_toml, tmp_path):
    out = tmp_path / "cli"
    code, err = run_cli(
        cli, "run", "--config", tiny_toml, "--outlet", 2.5, "--gravity", 1, "--avalanches", 6,
        "--seed", 3, "--replicas", 2, "--out", out, "--quiet",
    )
    assert code == 0, err
    same_results(out, reference.path, other_build=True)
    # summary.json differs in nothing else: the same build (or another
    # commit's) names its commit there.
    a = json.loads((out / "summary.json").read_text())
    b = reference.summary
    differ = {k for k in a if a[k] != b[k]}
    assert differ <= set(WALL_TIME_FIELDS) | {"git_commit"}, differ
    assert b["git_commit"] == silo.git_commit
    if SAME_BUILD:
        assert commit(a) == commit(b)


def test_a_config_dict_or_file_repeats_the_run(reference, tmp_path):
    # The written config.toml, as a dict and as a file: the same series.
    again = silo.run(config=reference.config, out=tmp_path / "dict", progress=False)
    same_results(again.path, reference.path)
    again = silo.run(config=reference.path / "config.toml", out=tmp_path / "file", progress=False)
    same_results(again.path, reference.path)


def test_the_series_tables_and_dicts(reference):
    a = reference.avalanches
    header = (reference.path / "avalanches.csv").read_text().splitlines()[0].split(",")
    assert list(a.columns) == header == list(silo.AVALANCHE_COLUMNS)
    dtypes = {c: str(t) for c, t in a.dtypes.items()}
    assert dtypes == silo.AVALANCHE_COLUMNS
    assert dtypes["replica"] == dtypes["size"] == dtypes["arch_grains"] == "int64"
    assert dtypes["transient"] == dtypes["arch_found"] == "bool"
    assert dtypes["flow_rate_per_s"] == dtypes["kinetic_energy"] == "float64"
    # One transient per replica, then the counted avalanches.
    assert a["transient"].sum() == 2 and (~a["transient"]).sum() == 6
    assert sorted(a["replica"].unique()) == [0, 1]
    # An empty cell (the flow rate of an avalanche of size 0 or 1) is NaN.
    small = a[a["size"] <= 1]
    assert small["flow_rate_per_s"].isna().all()
    assert a[a["size"] >= 2]["flow_rate_per_s"].notna().all()
    s = reference.summary
    counted = a[~a["transient"]]["size"]
    assert s["avalanches"] == 6
    assert math.isclose(s["mean_size"], counted.mean())
    c = reference.config
    assert c["silo"]["outlet"] == 2.5 and c["seed"] == 3 and c["replicas"] == 2
    assert c["numerics"]["dt"] == 1e-4, "the scheduled dt is written out"
    assert "mean size <s>" in reference.table
    assert "D = 2.5" in repr(reference)


def test_load_opens_a_finished_series(reference, tmp_path):
    s = silo.load(reference.path)
    assert s.summary == reference.summary
    assert s.avalanches.equals(reference.avalanches)
    assert s.provenance and s.provenance[0]["git_commit"] == silo.git_commit
    (tmp_path / "config.toml").write_text("seed = 1\n")
    with pytest.raises(ValueError, match="no finished series"):
        silo.load(tmp_path)
    with pytest.raises(ValueError, match="not a series folder"):
        silo.load(tmp_path / "nothing")


def test_configuration_resolves_keys_without_writing(tmp_path):
    c = silo.configuration(outlet=4, gravity=3, **TINY_KEYS, **{"contact.damping": "reduced_mass"})
    assert c["silo"]["outlet"] == 4.0 and c["silo"]["grains"] == 60
    assert c["contact"]["damping"] == "reduced_mass"
    assert c["numerics"]["dt"] == pytest.approx(1e-4 / 3), "the schedule at Gamma = 3"
    # Flags override keys, keys override the config dict; None is the default.
    c = silo.configuration(grains=70, config={"silo": {"grains": 80, "width": 9}}, **{"silo.width": 12})
    assert (c["silo"]["grains"], c["silo"]["width"]) == (70, 12.0)
    c = silo.configuration(config={"silo.grains": 80}, **{"silo.grains": None})
    assert c["silo"]["grains"] == 630
    # A string is read as the CLI reads a value, for a key that holds no string.
    c = silo.configuration(**{"silo.width": "30", "protocol.include_transient": "true"})
    assert c["silo"]["width"] == 30.0 and c["protocol"]["include_transient"] is True
    assert list(tmp_path.iterdir()) == []


def test_warnings_are_python_warnings():
    with pytest.warns(silo.SiloWarning, match="rest_energy_per_grain = 1e-13"):
        silo.configuration(**{"protocol.rest_energy_per_grain": 1e-13})


def test_progress_is_reported_on_the_calling_thread(tmp_path):
    seen = []
    silo.run(outlet=2, avalanches=3, seed=5, out=tmp_path / "p", progress=lambda d, t: seen.append((d, t)), **TINY_KEYS)
    assert seen[0] == (0, 3) and seen[-1] == (3, 3)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_every_argument_is_documented():
    """Each argument has its own entry in the docstring's Args section, and
    the section documents no argument the function lacks."""
    for f in (silo.run, silo.sweep, silo.analyze, silo.snapshot, silo.configuration):
        names = ["**" + n if p.kind is p.VAR_KEYWORD else n for n, p in inspect.signature(f).parameters.items()]
        entries = documented(f)
        assert sorted(entries) == sorted(names), f.__name__
        assert all(entries.values()), f"{f.__name__}: an empty entry"


def test_without_tqdm_the_progress_is_one_line_on_stderr(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)  # import fails
    bar = Bar(True, "avalanche", "silo run")
    for done in range(4):
        bar(done, 3)
    bar.close()
    assert capsys.readouterr().err == "".join(f"\rsilo run: {d}/3 avalanches" for d in range(4)) + "\n"
    quiet = Bar(False, "avalanche", "silo run")
    quiet(1, 3)
    quiet.close()
    assert capsys.readouterr().err == ""


def test_the_package_version_is_the_library_s():
    """The wheel's version (python/Cargo.toml) follows the silo crate's,
    which summary.json records as `silo_version`."""
    from importlib.metadata import version

    assert version("silo") == silo.__version__

"""Hostile input through Python, the twin of tests/hostile.rs: NaN and
infinite floats, negative and huge integers, wrong types, folders that
are files, broken result files. Each raises an ordinary exception whose
message names the argument as passed (and the rule it breaks), and
nothing is written."""

import math

import pytest

import silo
from conftest import TINY_KEYS

NAN, INF = float("nan"), float("inf")


@pytest.fixture
def place(tmp_path):
    """A folder with a file, an empty folder, and series folders whose
    files are broken."""
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "empty").mkdir()
    for name, files in {
        "list_summary": {"summary.json": "[1, 2, 3]"},
        "truncated_summary": {"summary.json": '{"mean_size": 3'},
        "binary_summary": {"summary.json": b"\xff\xfe\x00"},
        "broken_csv": {"summary.json": "{}", "avalanches.csv": "replica,index\n0,x\n"},
        "broken_toml": {"summary.json": "{}", "config.toml": "seed = \n"},
        "broken_provenance": {"summary.json": "{}", "provenance.json": '{"a": 1}'},
        # Finished series of two gravities in one variant folder, and of none.
        **{
            f"{sweep}/series/{variant}D3_G{g}": {
                "summary.json": f'{{"outlet": 3, "gravity": {g}}}',
                "avalanches.csv": "size,transient\n" + "".join(f"{10 + k},false\n" for k in range(30)),
            }
            for sweep, variant in [("variants", "baseline/"), ("no_variants", "")]
            for g in (1, 3)
        },
    }.items():
        (tmp_path / name).mkdir(parents=True)
        for f, text in files.items():
            p = tmp_path / name / f
            p.write_bytes(text) if isinstance(text, bytes) else p.write_text(text)
    return tmp_path


# (call, keyword arguments, exception, fragments of its message); {p} is
# the place above. Runs write into {p}/out, sweeps into {p}/sweep.
CASES = [
    # silo.run: floats
    ("run", dict(outlet=NAN), ValueError, ["outlet=NaN"]),
    ("run", dict(outlet=INF), ValueError, ["outlet=inf"]),
    ("run", dict(outlet=-INF), ValueError, ["outlet=-inf"]),
    ("run", dict(gravity=NAN), ValueError, ["gravity=NaN"]),
    ("run", dict(gravity=1e40), ValueError, ["gravity=1e40"]),
    ("run", dict(width=INF), ValueError, ["width=inf"]),
    ("run", dict(dt=NAN), ValueError, ["dt=NaN"]),
    ("run", dict(dt=-1e-4), ValueError, ["dt=-0.0001"]),
    ("run", dict(outlet="abc"), ValueError, ["outlet='abc'", "must be a number"]),
    ("run", dict(outlet=[3]), ValueError, ["outlet=[3]", "must be a number"]),
    ("run", dict(checkpoint_every=NAN), ValueError, ["checkpoint_every=NaN", "> 0"]),
    ("run", dict(checkpoint_every=0), ValueError, ["checkpoint_every=0", "> 0"]),
    ("run", dict(stall_after=-INF), ValueError, ["stall_after=-inf", "> 0"]),
    # silo.run: integers
    ("run", dict(avalanches=-5), ValueError, ["avalanches=-5", "at least one avalanche"]),
    ("run", dict(avalanches=0), ValueError, ["avalanches=0", "at least one avalanche"]),
    ("run", dict(avalanches=2**64), ValueError, ["avalanches=18446744073709551616", "TOML integers"]),
    ("run", dict(avalanches=1.5), ValueError, ["avalanches=1.5", "whole number"]),
    ("run", dict(grains=-3), ValueError, ["grains=-3"]),
    ("run", dict(grains=2**32), ValueError, ["grains=4294967296"]),
    ("run", dict(seed=-1), ValueError, ["seed=-1", "whole number from 0"]),
    ("run", dict(seed=2**64), ValueError, ["seed=18446744073709551616", "TOML integers"]),
    ("run", dict(replicas=0), ValueError, ["replicas=0", "at least one replica"]),
    ("run", dict(replicas=2**40), ValueError, ["replicas=1099511627776"]),
    ("run", dict(threads=-1), ValueError, ["threads=-1", "whole number"]),
    ("run", dict(threads=10**6), ValueError, ["threads=1000000", "between 0"]),
    ("run", dict(vtk_every=0), ValueError, ["vtk_every=0"]),
    ("run", dict(vtk_every=-1), ValueError, ["vtk_every=-1"]),
    # silo.run: keys and config of the wrong type or value
    ("run", dict(config=3), ValueError, ["config=3"]),
    ("run", dict(config=[1]), ValueError, ["config=[1]"]),
    ("run", dict(config="{p}/a_file"), ValueError, ["a_file"]),
    ("run", dict(config="{p}/empty"), ValueError, ["empty"]),
    ("run", {"silo.grains": [1]}, ValueError, ["silo.grains", "not list"]),
    ("run", {"silo.grains": "many"}, ValueError, ["silo.grains", "many"]),
    ("run", {"silo.grains": -1}, ValueError, ["silo.grains", "-1"]),
    ("run", {"silo.width": NAN}, ValueError, ["silo.width"]),
    ("run", {"seed": 2**64}, ValueError, ["seed", "TOML integers"]),
    ("run", {"silo.wall_friction": object()}, ValueError, ["silo.wall_friction", "not object"]),
    ("run", {"no.such_key": 1}, ValueError, ["no.such_key"]),
    ("run", dict(config={"silo": {"grains": {"a": 1}}}), ValueError, ["silo.grains.a"]),
    # silo.run: folders
    ("run", dict(out="{p}/a_file"), ValueError, ["a_file"]),
    ("run", dict(out="{p}/a_file/out"), ValueError, ["a_file"]),
    ("run", dict(resume="{p}/a_file"), ValueError, ["a_file"]),
    ("run", dict(resume="{p}/empty"), ValueError, ["empty"]),
    ("run", dict(resume="{p}/empty", outlet=3), ValueError, ["resume continues", "no parameters"]),
    # silo.load: broken result files and wrong paths
    ("load", dict(path="{p}/list_summary"), ValueError, ["list_summary/summary.json", "an object expected, not list"]),
    ("load", dict(path="{p}/truncated_summary"), ValueError, ["truncated_summary/summary.json"]),
    ("load", dict(path="{p}/binary_summary"), ValueError, ["binary_summary/summary.json"]),
    ("load", dict(path="{p}/a_file"), ValueError, ["a_file"]),
    ("load", dict(path=3), ValueError, ["path=3"]),
    ("avalanches", dict(path="{p}/broken_csv"), ValueError, ["broken_csv/avalanches.csv"]),
    ("config", dict(path="{p}/broken_toml"), ValueError, ["broken_toml/config.toml"]),
    ("provenance", dict(path="{p}/broken_provenance"), ValueError, ["broken_provenance/provenance.json"]),
    # silo.analyze
    ("analyze", dict(path="{p}/a_file"), ValueError, ["a_file"]),
    ("analyze", dict(path="{p}/list_summary"), ValueError, ["list_summary"]),
    ("analyze", dict(path=3), ValueError, ["path=3"]),
    ("analyze", dict(path="{p}/empty", min_avalanches=-1), ValueError, ["min_avalanches=-1", "whole number"]),
    ("analyze", dict(path="{p}/variants", baseline="nope", figures=False), ValueError, ["baseline=nope", "no variant of that name"]),
    ("analyze", dict(path="{p}/no_variants", baseline="nope", figures=False), ValueError, ["baseline=nope", "without variants"]),
    # silo.status
    ("status", dict(path="{p}/no-such-sweep"), ValueError, ["no-such-sweep"]),
    ("status", dict(path=3), ValueError, ["path=3"]),
    ("status", dict(path="{p}", runs="{p}/no-such-runs"), ValueError, ["runs={p}/no-such-runs", "not found"]),
    # silo.sweep
    ("sweep", dict(outlets=[], gravities=[1]), ValueError, ["outlets=[]", "at least one value"]),
    ("sweep", dict(outlets=[3], gravities=()), ValueError, ["gravities=()", "at least one value"]),
    ("sweep", dict(outlets=[NAN], gravities=[1]), ValueError, ["outlets"]),
    ("sweep", dict(outlets=[3], gravities=[INF]), ValueError, ["gravities"]),
    ("sweep", dict(outlets="3,x", gravities=[1]), ValueError, ["outlets='3,x'", "numbers"]),
    ("sweep", dict(outlets=[3], gravities=[1], avalanches=-5), ValueError, ["avalanches=-5"]),
    ("sweep", dict(outlets=[3], gravities=[1], seed=2**64), ValueError, ["seed=18446744073709551616"]),
    ("sweep", dict(outlets=[3], gravities=[1], jobs=-1), ValueError, ["jobs=-1"]),
    ("sweep", dict(outlets=[3], gravities=[1], jobs=10**6), ValueError, ["jobs=1000000"]),
    ("sweep", dict(outlets=[3], gravities=[1], design="x"), ValueError, ["design='x'", "ofat"]),
    ("sweep", dict(outlets=[3], gravities=[1], replicates=-1), ValueError, ["replicates=-1"]),
    ("sweep", dict(outlets=[3], gravities=[1], stall_after=NAN), ValueError, ["stall_after=NaN"]),
    ("sweep", dict(outlets=[3], gravities=[1], vary=3), ValueError, ["vary=3"]),
    ("sweep", dict(outlets=[3], gravities=[1], variants=[3]), ValueError, ["variants=[3]"]),
    ("sweep", dict(outlets=[3], gravities=[1], vary={"silo.width": []}), ValueError, ["vary={'silo.width': []}", "at least one value"]),
    ("sweep", dict(outlets=[3], gravities=[1], vary={"": [1]}), ValueError, ["vary={'': [1]}"]),
    ("sweep", dict(outlets=[3], gravities=[1], variants=[{}]), ValueError, ["variants=[{}]", "at least one key"]),
    ("sweep", dict(outlets=[3], gravities=[1], exclude=[(3,)]), ValueError, ["exclude=[(3,)]"]),
    ("sweep", dict(outlets=[3], gravities=[1], exclude=3), ValueError, ["exclude=3"]),
    ("sweep", dict(outlets=[3], gravities=[1], start_first=["D9_G1"]), ValueError, ["start_first=D9_G1", "no such series"]),
    ("sweep", dict(outlets=[3], gravities=[1], hold=["D3_G1"], start_first=["D3_G1"]), ValueError, ["start_first and hold"]),
    ("sweep", dict(outlets=[3], gravities=[1], hold=["replicate=2"]), ValueError, ["hold=replicate=2", "no such variant"]),
    ("sweep", dict(outlets=[3], gravities=[1], out="{p}/a_file"), ValueError, ["a_file"]),
    ("sweep", {"outlets": [3], "gravities": [1], "silo.outlet": 3}, ValueError, ["silo.outlet", "set per series"]),
    # silo.snapshot
    ("snapshot", dict(outlets=[]), ValueError, ["outlets=[]", "at least one value"]),
    ("snapshot", dict(outlets=[NAN]), ValueError, ["silo.outlet"]),
    ("snapshot", dict(outlets=[3] * 17), ValueError, ["outlets", "between 1 and 16"]),
    ("snapshot", dict(gravity=NAN), ValueError, ["gravity"]),
    ("snapshot", dict(seed=-1), ValueError, ["seed=-1"]),
    ("snapshot", dict(width_px=-1), ValueError, ["width_px=-1"]),
    ("snapshot", dict(height_px=10**6), ValueError, ["height_px=1000000", "pixels"]),
    ("snapshot", dict(out="{p}/empty"), ValueError, ["out=", "a folder"]),
    ("snapshot", dict(out="{p}/a_file/pic"), ValueError, ["out=", "a_file"]),
]


def fill(v, p):
    return v.replace("{p}", str(p)) if isinstance(v, str) else v


def call(what, kwargs, p):
    kwargs = {k: fill(v, p) for k, v in kwargs.items()}
    if what == "run" and "resume" in kwargs:
        return silo.run(progress=False, **kwargs)
    if what == "run":
        kwargs.setdefault("out", p / "out")
        return silo.run(progress=False, **{**TINY_KEYS, **kwargs})
    if what == "load":
        return silo.load(**kwargs)
    if what in ("avalanches", "config", "provenance"):
        return getattr(silo.load(**kwargs), what)
    if what == "analyze":
        return silo.analyze(**kwargs)
    if what == "sweep":
        kwargs.setdefault("out", p / "sweep")
        return silo.sweep(progress=False, **kwargs)
    if what == "snapshot":
        return silo.snapshot(**kwargs, **TINY_KEYS)
    if what == "status":
        return silo.status(**kwargs)
    raise AssertionError(what)


def listing(p):
    return sorted((str(f.relative_to(p)), f.stat().st_size if f.is_file() else -1) for f in p.rglob("*"))


@pytest.mark.parametrize("what,kwargs,error,words", CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_hostile_input_raises_naming_the_argument(what, kwargs, error, words, place):
    before = listing(place)
    with pytest.raises(error) as e:
        call(what, kwargs, place)
    assert type(e.value) in (ValueError, OverflowError, FileNotFoundError), type(e.value)
    message = str(e.value)
    for w in words:
        assert fill(w, place) in message, (w, message)
    assert listing(place) == before, "nothing is written"


def test_two_runs_at_once_on_two_threads(tmp_path):
    """Two threads run silo.run at once: each gets its own series, the same
    as one run alone."""
    import threading

    args = dict(outlet=2.5, avalanches=2, seed=4, progress=False, **TINY_KEYS)
    results = {}

    def work(name):
        results[name] = silo.run(out=tmp_path / name, **args)

    threads = [threading.Thread(target=work, args=(n,)) for n in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    alone = silo.run(out=tmp_path / "alone", **args)
    for name in ("a", "b"):
        assert (results[name].path / "avalanches.csv").read_bytes() == (alone.path / "avalanches.csv").read_bytes()
    assert not math.isnan(alone.summary["mean_size"])

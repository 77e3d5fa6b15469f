"""Bad input raises ValueError with the binary's message, and nothing is
written. Each case is checked against the binary when it is there."""

import os

import pytest

import silo
from conftest import TINY_KEYS, run_cli


@pytest.fixture
def place(tmp_path):
    """A folder with a non-empty subfolder, a bad config, and a file."""
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    (tmp_path / "bad.toml").write_text("foo = 1\n")
    (tmp_path / "bad2.toml").write_text('[contact]\ndamping = "xx"\n')
    (tmp_path / "a_file").write_text("x")
    return tmp_path


# (silo.run's arguments, the binary's flags after `silo run`); {p}: the
# place above. Each run would write into {p}/out, which must not appear.
RUN_CASES = [
    (dict(outlet=0.5), ["--outlet", "0.5"]),
    (dict(outlet="abc"), ["--outlet", "abc"]),
    (dict(width=float("nan")), ["--width", "nan"]),
    (dict(grains=-3), ["--grains=-3"]),
    (dict(grains=5_000_000_000), ["--grains", "5000000000"]),
    (dict(seed=-1), ["--seed=-1"]),
    (dict(seed=2**64), ["--seed", str(2**64)]),
    (dict(avalanches=0), ["--avalanches", "0"]),
    (dict(replicas=5, avalanches=2), ["--replicas", "5", "--avalanches", "2"]),
    (dict(dt=0), ["--dt", "0"]),
    (dict(threads=2000), ["--threads", "2000"]),
    (dict(checkpoint_every=0), ["--checkpoint-every", "0"]),
    (dict(stall_after=-1), ["--stall-after=-1"]),
    (dict(vtk_every=0), ["--vtk-every", "0"]),
    (dict(config="{p}/missing.toml"), ["--config", "{p}/missing.toml"]),
    (dict(config="{p}/bad.toml"), ["--config", "{p}/bad.toml"]),
    (dict(config="{p}/bad2.toml"), ["--config", "{p}/bad2.toml"]),
]


def fill(v, p):
    return v.replace("{p}", str(p)) if isinstance(v, str) else v


@pytest.mark.parametrize("kwargs,flags", RUN_CASES, ids=[" ".join(f) for _, f in RUN_CASES])
def test_bad_run_input_is_a_value_error_with_the_cli_message(kwargs, flags, place, cli):
    kwargs = {k: fill(v, place) for k, v in kwargs.items()}
    with pytest.raises(ValueError) as e:
        silo.run(out=place / "out", **kwargs)
    assert not (place / "out").exists(), "nothing is written"
    code, message = run_cli(cli, "run", *[fill(f, place) for f in flags], "--out", place / "cli")
    assert code != 0 and not (place / "cli").exists()
    assert str(e.value) == message


FOLDER_CASES = [
    # (silo.run's arguments, the binary's flags)
    (dict(out="{p}/missing/out"), ["--out", "{p}/missing/out"]),
    (dict(out="{p}/full"), ["--out", "{p}/full"]),
    (dict(out="{p}/a_file"), ["--out", "{p}/a_file"]),
    (dict(resume="{p}/nothing"), ["--resume", "{p}/nothing"]),
    (dict(resume="{p}/full", outlet=3), ["--resume", "{p}/full", "--outlet", "3"]),
]


@pytest.mark.parametrize("kwargs,flags", FOLDER_CASES, ids=[" ".join(f) for _, f in FOLDER_CASES])
def test_bad_folders_are_refused_as_the_cli_refuses_them(kwargs, flags, place, cli):
    kwargs = {k: fill(v, place) for k, v in kwargs.items()}
    before = sorted(p.name for p in place.rglob("*"))
    with pytest.raises(ValueError) as e:
        silo.run(**kwargs)
    code, message = run_cli(cli, "run", *[fill(f, place) for f in flags])
    assert sorted(p.name for p in place.rglob("*")) == before, "nothing is written"
    assert code != 0 and str(e.value) == message


def test_bad_keys_name_the_key(tmp_path, cli):
    out = tmp_path / "out"
    with pytest.raises(ValueError) as e:
        silo.run(out=out, **{"foo.bar": 1})
    # The words of the binary's refusal of the same key in a sweep.
    code, message = run_cli(cli, "sweep", "--outlets", 3, "--gravities", 1, "--out", tmp_path / "s", "--vary", "foo.bar=1")
    assert code != 0 and str(e.value) in message
    assert str(e.value) == "unknown configuration key `foo.bar` (see the config.toml a run writes for every key)"
    with pytest.raises(ValueError, match=r"`silo` is a table"):
        silo.run(out=out, silo=1)
    with pytest.raises(ValueError, match=r"invalid `contact.damping` = \"xx\": unknown variant `xx`, expected"):
        silo.run(out=out, **{"contact.damping": "xx"})
    with pytest.raises(ValueError, match=r"invalid `silo.grains` = \"many\": invalid type: string \"many\""):
        silo.run(out=out, **{"silo.grains": "many"})
    with pytest.raises(ValueError, match=r"invalid `seed` = 99999999999999999999: TOML integers"):
        silo.run(out=out, config={"seed": 99999999999999999999})
    with pytest.raises(ValueError, match="not list"):
        silo.run(out=out, **{"silo.grains": [1]})
    with pytest.raises(ValueError, match="a TOML file's path or a dict"):
        silo.run(out=out, config=3)
    # A key's value is checked against its range as the flag's is.
    with pytest.raises(ValueError) as e:
        silo.run(out=out, **{"silo.outlet": 0.5})
    code, message = run_cli(cli, "run", "--outlet", 0.5, "--out", tmp_path / "cli")
    assert str(e.value) == message
    assert not out.exists() and not (tmp_path / "cli").exists()


def test_bad_sweep_analyze_and_snapshot_input(tmp_path, cli):
    out = tmp_path / "sweep"
    cases = [
        (dict(outlets=[3, 3], gravities=[1]), ["--outlets", "3,3", "--gravities", "1"]),
        (dict(outlets=[3], gravities=[1], jobs=5000), ["--outlets", "3", "--gravities", "1", "--jobs", "5000"]),
        (dict(outlets=[0.5], gravities=[1]), ["--outlets", "0.5", "--gravities", "1"]),
        (dict(outlets=[3], gravities=[1], vary={"seed": [1, 2]}), ["--outlets", "3", "--gravities", "1", "--vary", "seed=1,2"]),
        (dict(outlets=[3], gravities=[1], exclude=[(3, 1)]), ["--outlets", "3", "--gravities", "1", "--exclude", "3:1"]),
        (dict(outlets="3,x", gravities=[1]), ["--outlets", "3,x", "--gravities", "1"]),
    ]
    for kwargs, flags in cases:
        with pytest.raises(ValueError) as e:
            silo.sweep(out=out, **kwargs)
        code, message = run_cli(cli, "sweep", *flags, "--out", out)
        assert code != 0 and str(e.value) == message, flags
        assert not out.exists()
    with pytest.raises(ValueError, match="set per series by the sweep"):
        silo.sweep(outlets=[3], gravities=[1], out=out, **{"silo.outlet": 3})
    with pytest.raises(ValueError, match="needs out="):
        silo.sweep(outlets=[3], gravities=[1])

    with pytest.raises(ValueError) as e:
        silo.analyze(tmp_path / "nothing")
    code, message = run_cli(cli, "analyze", tmp_path / "nothing")
    assert code != 0 and str(e.value) == message

    for kwargs, flags in [
        (dict(width_px=8), ["--width-px", "8"]),
        (dict(outlets=[3] * 17), ["--outlets", ",".join(["3"] * 17)]),
        (dict(outlets=[0.5]), ["--outlets", "0.5"]),
        (dict(out=tmp_path / "missing" / "pic"), ["--out", tmp_path / "missing" / "pic"]),
    ]:
        with pytest.raises(ValueError) as e:
            silo.snapshot(**kwargs)
        flags = flags if "out" in kwargs else [*flags, "--out", tmp_path / "pic"]
        code, message = run_cli(cli, "snapshot", *flags)
        assert code != 0 and str(e.value) == message, flags
    assert sorted(os.listdir(tmp_path)) == []

"""Bad input raises ValueError with the binary's rule, in the words the
user passed, and nothing is written. Each case is checked against the
binary when it is there."""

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


# (silo.run's arguments, the binary's flags after `silo run`, and how the
# binary's words become Python's: the key or flag becomes the argument as
# passed, the rule stays); {p}: the place above. Each run would write into
# {p}/out, which must not appear. Values clap refuses for their type are
# in test_hostile.py.
RUN_CASES = [
    (dict(outlet=0.5), ["--outlet", "0.5"], ("`silo.outlet` = ", "outlet=")),
    (dict(width=float("nan")), ["--width", "nan"], ("`silo.width` = ", "width=")),
    (dict(avalanches=0), ["--avalanches", "0"], ("`avalanches` = ", "avalanches=")),
    (dict(replicas=5, avalanches=2), ["--replicas", "5", "--avalanches", "2"], ("`replicas` = ", "replicas=")),
    (dict(dt=0), ["--dt", "0"], ("`numerics.dt` = ", "dt=")),
    (dict(threads=2000), ["--threads", "2000"], ("--threads ", "threads=")),
    (dict(checkpoint_every=0), ["--checkpoint-every", "0"], ("--checkpoint-every ", "checkpoint_every=")),
    (dict(stall_after=-1), ["--stall-after=-1"], ("--stall-after ", "stall_after=")),
    (dict(config="{p}/missing.toml"), ["--config", "{p}/missing.toml"], None),
    (dict(config="{p}/bad.toml"), ["--config", "{p}/bad.toml"], None),
    (dict(config="{p}/bad2.toml"), ["--config", "{p}/bad2.toml"], None),
]


def fill(v, p):
    return v.replace("{p}", str(p)) if isinstance(v, str) else v


def in_python_words(message, words):
    """The binary's message as Python says it."""
    if words is None:
        return message
    assert words[0] in message, (words, message)
    return message.replace(*words)


@pytest.mark.parametrize("kwargs,flags,words", RUN_CASES, ids=[" ".join(f) for _, f, _ in RUN_CASES])
def test_bad_run_input_is_a_value_error_with_the_cli_s_rule(kwargs, flags, words, place, cli):
    kwargs = {k: fill(v, place) for k, v in kwargs.items()}
    with pytest.raises(ValueError) as e:
        silo.run(out=place / "out", **kwargs)
    assert not (place / "out").exists(), "nothing is written"
    code, message = run_cli(cli, "run", *[fill(f, place) for f in flags], "--out", place / "cli")
    assert code != 0 and not (place / "cli").exists()
    assert str(e.value) == in_python_words(message, words)


FOLDER_CASES = [
    # (silo.run's arguments, the binary's flags, the words as above)
    (dict(out="{p}/missing/out"), ["--out", "{p}/missing/out"], None),
    (dict(out="{p}/full"), ["--out", "{p}/full"], None),
    (dict(out="{p}/a_file"), ["--out", "{p}/a_file"], None),
    (dict(resume="{p}/nothing"), ["--resume", "{p}/nothing"], None),
    (dict(resume="{p}/full", outlet=3), ["--resume", "{p}/full", "--outlet", "3"], ("--resume ", "resume ")),
]


@pytest.mark.parametrize("kwargs,flags,words", FOLDER_CASES, ids=[" ".join(f) for _, f, _ in FOLDER_CASES])
def test_bad_folders_are_refused_as_the_cli_refuses_them(kwargs, flags, words, place, cli):
    kwargs = {k: fill(v, place) for k, v in kwargs.items()}
    before = sorted(p.name for p in place.rglob("*"))
    with pytest.raises(ValueError) as e:
        silo.run(**kwargs)
    code, message = run_cli(cli, "run", *[fill(f, place) for f in flags])
    assert sorted(p.name for p in place.rglob("*")) == before, "nothing is written"
    assert code != 0 and str(e.value) == in_python_words(message, words)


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
        (dict(outlets=[3, 3], gravities=[1]), ["--outlets", "3,3", "--gravities", "1"], None),
        (dict(outlets=[3], gravities=[1], jobs=5000), ["--outlets", "3", "--gravities", "1", "--jobs", "5000"], ("--jobs ", "jobs=")),
        (dict(outlets=[0.5], gravities=[1]), ["--outlets", "0.5", "--gravities", "1"], None),
        (dict(outlets=[3], gravities=[1], vary={"seed": [1, 2]}), ["--outlets", "3", "--gravities", "1", "--vary", "seed=1,2"], None),
        (dict(outlets=[3], gravities=[1], exclude=[(3, 1)]), ["--outlets", "3", "--gravities", "1", "--exclude", "3:1"], None),
    ]
    for kwargs, flags, words in cases:
        with pytest.raises(ValueError) as e:
            silo.sweep(out=out, **kwargs)
        code, message = run_cli(cli, "sweep", *flags, "--out", out)
        assert code != 0 and str(e.value) == in_python_words(message, words), flags
        assert not out.exists()
    with pytest.raises(ValueError, match="set per series by the sweep"):
        silo.sweep(outlets=[3], gravities=[1], out=out, **{"silo.outlet": 3})
    with pytest.raises(ValueError, match="needs out="):
        silo.sweep(outlets=[3], gravities=[1])

    with pytest.raises(ValueError) as e:
        silo.analyze(tmp_path / "nothing")
    code, message = run_cli(cli, "analyze", tmp_path / "nothing")
    assert code != 0 and str(e.value) == message

    for kwargs, flags, words in [
        (dict(width_px=8), ["--width-px", "8"], ("--width-px ", "width_px=")),
        (dict(outlets=[3] * 17), ["--outlets", ",".join(["3"] * 17)], ("--outlets", "outlets")),
        (dict(outlets=[0.5]), ["--outlets", "0.5"], None),
        (dict(out=tmp_path / "missing" / "pic"), ["--out", tmp_path / "missing" / "pic"], ("--out ", "out=")),
    ]:
        with pytest.raises(ValueError) as e:
            silo.snapshot(**kwargs)
        flags = flags if "out" in kwargs else [*flags, "--out", tmp_path / "pic"]
        code, message = run_cli(cli, "snapshot", *flags)
        assert code != 0 and str(e.value) == in_python_words(message, words), flags
    assert sorted(os.listdir(tmp_path)) == []

"""silo.sweep and silo.analyze: the series, the tables as DataFrames, and
the same bytes as the binary."""

import pytest

import silo
from conftest import TINY_KEYS, TINY_TOML, run_cli, same_results


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "sweep"
    seen = []
    w = silo.sweep(
        outlets=[2.5], gravities=[1, 3], avalanches=4, seed=2, out=out, jobs=2,
        progress=lambda d, t: seen.append((d, t)), **TINY_KEYS,
    )
    return w, seen


def test_sweep_runs_every_series_and_skips_them_the_second_time(swept):
    w, seen = swept
    assert list(w.series["folder"]) == ["series/D2.5_G1", "series/D2.5_G3"]
    assert list(w.series["outcome"]) == ["ran", "ran"]
    assert list(w.series["avalanches"]) == [4, 4]
    assert seen[0] == (0, 2) and seen[-1] == (2, 2)
    assert "D2.5_G3" in w.table
    results = w.results()
    assert [r.summary["gravity"] for r in results] == [1.0, 3.0]
    again = silo.sweep(outlets=[2.5], gravities=[1, 3], avalanches=4, seed=2, out=w.path, progress=False, **TINY_KEYS)
    assert list(again.series["outcome"]) == ["skipped", "skipped"]


def test_status_tells_each_series_and_what_is_left(tmp_path):
    import shutil

    args = dict(outlets=[2.5], gravities=[1, 2, 3], avalanches=4, seed=2, progress=False, **TINY_KEYS)
    w = silo.sweep(out=tmp_path / "sweep", **args)
    st = silo.status(w.path)
    assert list(st.series["folder"]) == ["series/D2.5_G1", "series/D2.5_G2", "series/D2.5_G3"]
    assert list(st.series["state"]) == ["done"] * 3
    assert list(st.series["recorded"]) == [4] * 3
    assert st.finished and not st.series["held"].any()
    assert list(st.series["waiting"]) == [0] * 3
    assert "3 done, 0 running, 0 failed, 0 to do" in st.table
    # A series removed is to do again, costed by the model of the three.
    copy = tmp_path / "copy"
    shutil.copytree(w.path, copy)
    shutil.rmtree(copy / "series" / "D2.5_G3")
    st = silo.status(copy, runs=w.path)
    assert list(st.series["state"]) == ["done", "done", "to do"]
    assert not st.finished
    assert st.series["recorded"].isna().tolist() == [False, False, True]
    assert st.costliest == "series/D2.5_G3", st.left
    assert st.left_core_hours > 0 and st.left["series"] == 1 and st.left["fitted"] == 3
    # Run here: its wall hours on this machine's cores, no fewer than the
    # core-hours over them.
    assert st.left["cores"] >= 1
    assert st.left["wall_hours"] >= st.left_core_hours / st.left["cores"] - 1e-12
    assert "left, by the cost model" in st.table
    assert "1 to do" in repr(st)


def test_a_held_point_is_left_for_a_later_call(tmp_path):
    out = tmp_path / "sweep"
    args = dict(outlets=[2.5], gravities=[1, 3], avalanches=4, seed=2, out=out, progress=False, **TINY_KEYS)
    w = silo.sweep(hold=["D2.5_G3"], **args)
    assert list(w.series["outcome"]) == ["ran", "held"]
    assert (w.run, w.held) == (1, 1)
    assert not (out / "series" / "D2.5_G3").exists()
    again = silo.sweep(**args)
    assert list(again.series["outcome"]) == ["skipped", "ran"]


def test_a_sweep_series_is_the_binary_s_run_of_its_config(swept, cli, tmp_path):
    w, _ = swept
    s = w.load("series/D2.5_G3")
    code, err = run_cli(cli, "run", "--config", s.path / "config.toml", "--out", tmp_path / "cli", "--quiet")
    assert code == 0, err
    same_results(tmp_path / "cli", s.path, other_build=True)


def test_the_same_sweep_from_the_binary_is_the_same_bytes(swept, cli, tmp_path):
    w, _ = swept
    base = tmp_path / "base.toml"
    base.write_text(TINY_TOML)
    out = tmp_path / "cli"
    code, err = run_cli(
        cli, "sweep", "--outlets", "2.5", "--gravities", "1,3", "--avalanches", 4, "--seed", 2,
        "--config", base, "--out", out, "--quiet",
    )
    assert code == 0, err
    for f in w.series["folder"]:
        same_results(out / f, w.path / f, other_build=True)


def test_analyze_gives_the_tables_as_dataframes(swept, cli, tmp_path):
    w, _ = swept
    a = silo.analyze(w.path, min_avalanches=2, figures=False)
    assert a.path == w.path / "analysis"
    series = a.tables["series"]
    assert list(series["gravity"]) == [1.0, 3.0]
    assert {"outlet", "softness", "restitution", "mean_size", "mean_size_sem", "flow_rate_per_s"} <= set(series.columns)
    assert series["mean_size"].dtype == "float64"
    assert a["limit_sizes"] is a.tables["limit_sizes"]
    assert (a.path / "report.html").is_file()
    assert "series" in repr(a)
    # The binary's analysis of the same folder: the same tables.
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(w.path / "series", copy / "series")
    code, err = run_cli(cli, "analyze", copy, "--min-avalanches", 2, "--no-figures")
    assert code == 0, err
    for t in ("series", "limit_sizes", "k_fits", "scalings", "histograms"):
        theirs = (copy / "analysis" / f"{t}.csv").read_text().replace(str(copy), str(w.path))
        assert theirs == (a.path / f"{t}.csv").read_text(), t


def test_analyze_partial_reads_a_series_under_way(swept, tmp_path):
    import shutil

    w, _ = swept
    copy = tmp_path / "copy"
    shutil.copytree(w.path / "series", copy / "series")
    # The second series as its sweep leaves it while it runs.
    done = sorted((copy / "series").iterdir())[1]
    running = done.with_name(done.name + ".partial")
    done.rename(running)
    (running / "summary.json").unlink()
    (running / "avalanches.csv").unlink()
    finished = silo.analyze(copy, min_avalanches=2, figures=False).tables["series"]
    assert len(finished) == 1
    interim = silo.analyze(copy, min_avalanches=2, figures=False, partial=True).tables["series"]
    assert len(interim) == 2
    assert list(interim["planned_avalanches"].isna()) == [True, False]
    assert interim["path"].iloc[1] == f"series/{done.name}"


def test_sweep_with_a_variant(tmp_path):
    w = silo.sweep(
        outlets=[2.5], gravities=[3], avalanches=3, seed=2, out=tmp_path / "v",
        vary={"silo.wall_friction": [0.3]}, progress=False, **TINY_KEYS,
    )
    assert list(w.series["variant"]) == ["baseline", "silo.wall_friction=0.3"]
    a = silo.analyze(w.path, min_avalanches=2, figures=False)
    assert "sensitivity" in a.tables
    assert "silo.wall_friction=0.3" in a.variants
    assert "series" in a.variants["silo.wall_friction=0.3"]


def test_the_docs_table_script_reads_a_sensitivity_table(tmp_path):
    """scripts/sensitivity-table.py (the tables of docs/gravity.md): one row
    per variant, each value with its error, the variant's z."""
    import subprocess
    import sys
    from pathlib import Path

    w = silo.sweep(
        outlets=[2.5], gravities=[1, 3], avalanches=4, seed=3, out=tmp_path / "t",
        vary={"silo.wall_friction": [0.3]}, progress=False, **TINY_KEYS,
    )
    a = silo.analyze(w.path, min_avalanches=2, figures=False)
    script = Path(__file__).resolve().parents[2] / "scripts" / "sensitivity-table.py"
    out = subprocess.run(
        [sys.executable, script, a.path / "sensitivity.csv"], capture_output=True, text=True, check=True, timeout=120
    ).stdout
    rows = [l for l in out.splitlines() if l.startswith("| `")]
    assert [r.split("`")[1] for r in rows] == ["baseline", "silo.wall_friction=0.3"] * 2, out
    s = a.tables["sensitivity"]
    mine = s[(s["variant"] == "silo.wall_friction=0.3") & (s["quantity"] == "<s>") & (s["gravity"] == 3.0)].iloc[0]
    assert f"z = {mine['z']:+.1f}" in rows[1], (rows[1], mine["z"])
    assert "±" in rows[0] and "Γ = 3" in out


def test_the_docs_table_script_shortens_only_long_numbers_in_a_variant_name():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scripts" / "sensitivity-table.py"
    spec = importlib.util.spec_from_file_location("sensitivity_table", path)
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    long = "contact.gamma_n=95.78262852211513,contact.kn=10193.67991845056,contact.scaling=weight"
    assert table.short(long) == "contact.gamma_n=95.78,contact.kn=1.019e4,contact.scaling=weight"
    for kept in ["baseline", "numerics.steps_per_contact=100.0", "protocol.rest_energy_per_grain=0.000001"]:
        assert table.short(kept) == kept


def test_the_softness_table_script_sorts_finished_series_by_kappa(tmp_path):
    """scripts/softness-table.py (docs/gravity.md's table by kappa and e):
    one row per finished series, stiffest first, with E_k per weight; a
    series still running is listed below, not in the table."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    w = silo.sweep(
        outlets=[2.5], gravities=[1, 3], avalanches=4, seed=3, out=tmp_path / "t",
        vary={"contact.scaling": ["weight"]}, progress=False, **TINY_KEYS,
    )
    # One series as a sweep leaves it while it runs: no summary yet.
    running = w.path / "series" / "contact.scaling=weight" / "D2.5_G3"
    (running / "summary.json").unlink()
    (running / "avalanches.csv").unlink()
    shutil.move(running, running.with_name("D2.5_G3.partial"))
    a = silo.analyze(w.path, min_avalanches=2, figures=False, partial=True)
    script = Path(__file__).resolve().parents[2] / "scripts" / "softness-table.py"
    out = subprocess.run([sys.executable, script, a.path], capture_output=True, text=True, check=True, timeout=120).stdout
    table, groups = out.split("Series alike")
    rows = [[c.strip() for c in l.split("|")[1:-1]] for l in table.splitlines() if l.startswith("| ") and "`kappa`" not in l]
    # kappa = 1e5 / Gamma under "reference", 1e5 at any Gamma under "weight".
    assert [(r[0], r[2], r[4]) for r in rows] == [
        ("1e5", "`baseline`", "1"),
        ("1e5", "`contact.scaling=weight`", "1"),
        ("3.33e4", "`baseline`", "3"),
    ], out
    assert "contact.scaling=weight/D2.5_G3" in out.split("Not finished yet")[1], out
    s = a.tables["series"]
    base3 = s[(s["path"] == "series/baseline/D2.5_G3")].iloc[0]
    # The two series at kappa = 1e5 are one set; the weighted mean lies
    # between them.
    (alike,) = [[c.strip() for c in l.split("|")[1:-1]] for l in groups.splitlines() if l.startswith("| 2.5 ")]
    assert alike[:4] == ["2.5", "1e5", "0.058", "2"], alike
    sizes = sorted(float(r[5].split(" ±")[0]) for r in rows[:2])
    assert sizes[0] <= float(alike[4].split(" ±")[0]) <= sizes[1], (alike, sizes)
    per_weight = float(rows[2][6].split(" ±")[0])
    assert abs(per_weight / (base3["kinetic_energy_mm2_s2"] / (9810 * 3)) - 1) < 0.01, (rows[2], base3)

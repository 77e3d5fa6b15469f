"""Ctrl-C checkpoints a run and raises; resume continues it to the same
bytes; the GIL is free while a run goes."""

import os
import signal
import threading
import time

import pytest

import silo
from conftest import REFERENCE, TINY_KEYS, same_results


def interrupting_after(n, how):
    """A progress callback that interrupts the run once `n` avalanches count."""

    def progress(done, total):
        if done >= n:
            how()

    return progress


def raise_keyboard_interrupt():
    raise KeyboardInterrupt


def test_a_callback_interrupt_checkpoints_and_resume_gives_the_same_bytes(reference, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt, match="checkpoint written") as e:
        silo.run(**REFERENCE, out=out, progress=interrupting_after(2, raise_keyboard_interrupt), **TINY_KEYS)
    assert f"silo.run(resume='{out}')" in str(e.value)
    assert not (out / "summary.json").exists()
    assert sorted(p.name for p in (out / "checkpoint").iterdir()) == ["replica-000.bin", "replica-001.bin"]
    with pytest.raises(ValueError, match="no finished series"):
        silo.load(out)
    seen = []
    resumed = silo.run(resume=out, progress=lambda d, t: seen.append(d))
    assert seen[0] >= 2, "the progress starts at the avalanches checkpointed"
    same_results(resumed.path, reference.path)
    assert not (out / "checkpoint").exists()
    with pytest.raises(ValueError, match="holds a finished series"):
        silo.run(resume=out)


def test_sigint_checkpoints_and_resume_gives_the_same_bytes(reference, tmp_path):
    """A real SIGINT (Ctrl-C), sent to this process at the first avalanche:
    Python's handler runs while the run goes, and the run stops."""
    out = tmp_path / "run"
    sent = []

    def sigint():
        if not sent:
            sent.append(True)
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt, match="checkpoint written"):
        silo.run(**REFERENCE, out=out, progress=interrupting_after(1, sigint), **TINY_KEYS)
    assert sent and not (out / "summary.json").exists()
    same_results(silo.run(resume=out, progress=False).path, reference.path)


def sigint_when(ready, timeout=120):
    """A thread that sends SIGINT (Ctrl-C) to this process once `ready()`
    holds, as a user at the keyboard would: from outside the call, while
    it runs. Returns the thread and when the signal went (a list)."""
    sent = []

    def watch():
        end = time.monotonic() + timeout
        while not ready() and time.monotonic() < end:
            time.sleep(0.01)
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t, sent


def test_ctrl_c_without_a_progress_callback_checkpoints(reference, tmp_path):
    """SIGINT from a timer, with no progress callback: the signal is seen
    by the extension's own check of Python's signals while the run goes."""
    out = tmp_path / "run"
    log = out / "replicas" / "replica-000.csv"
    # Once replica 0 has logged its first avalanche (the header, then a row).
    t, sent = sigint_when(lambda: log.is_file() and len(log.read_text().splitlines()) >= 2)
    with pytest.raises(KeyboardInterrupt, match="checkpoint written"):
        silo.run(**REFERENCE, out=out, progress=False, **TINY_KEYS)
    t.join()
    assert sent and not (out / "summary.json").exists()
    same_results(silo.run(resume=out, progress=False).path, reference.path)


def test_ctrl_c_stops_an_analysis_promptly(tmp_path):
    """An analysis (its figures take seconds) stops at Ctrl-C and says what
    of it was written."""
    import shutil

    w = silo.sweep(
        outlets=[2.5], gravities=[1, 3], avalanches=3, seed=2, out=tmp_path / "v",
        vary={"silo.wall_friction": [0.3]}, progress=False, **TINY_KEYS,
    )
    # Many variants (copies of one), each analysed with its figures: added
    # until the analysis takes over a second here, however fast the machine.
    variant = w.path / "series" / "silo.wall_friction=0.3"
    copies, whole = 0, 0.0
    while whole <= 1.0 and copies < 640:
        for k in range(copies, max(2 * copies, 40)):
            shutil.copytree(variant, variant.with_name(f"silo.wall_friction=0.{k + 1000}"))
        copies = max(2 * copies, 40)
        started = time.monotonic()
        silo.analyze(w.path, min_avalanches=2)
        whole = time.monotonic() - started
    assert whole > 1.0, f"an analysis long enough to interrupt ({copies} variants: {whole:.2f} s)"
    fire_at = time.monotonic() + 0.3 * whole
    t, sent = sigint_when(lambda: time.monotonic() > fire_at)
    with pytest.raises(KeyboardInterrupt, match="^interrupted: ") as e:
        silo.analyze(w.path, min_avalanches=2)
    stopped = time.monotonic()
    t.join()
    assert stopped - sent[0] < 0.5 * whole, (stopped - sent[0], whole)
    assert "holds part of this analysis" in str(e.value) or "nothing written" in str(e.value)


def test_another_exception_from_the_callback_stops_the_run_and_is_raised(tmp_path):
    def fail(done, total):
        if done >= 1:
            raise ZeroDivisionError("from the callback")

    out = tmp_path / "run"
    with pytest.raises(ZeroDivisionError, match="from the callback"):
        silo.run(outlet=2, avalanches=4, seed=5, out=out, progress=fail, **TINY_KEYS)
    assert (out / "checkpoint").is_dir() and not (out / "summary.json").exists()


def test_a_run_releases_the_gil(tmp_path):
    """A Python thread keeps running while a series runs on another."""
    ticks = []
    result = {}

    def work():
        result["s"] = silo.run(outlet=2, avalanches=3, seed=5, out=tmp_path / "run", progress=False, **TINY_KEYS)

    t = threading.Thread(target=work)
    started = time.monotonic()
    t.start()
    while t.is_alive():
        ticks.append(time.monotonic())
        sum(range(2000))  # pure-Python work, holding the GIL
    elapsed = time.monotonic() - started
    t.join()
    assert result["s"].summary["avalanches"] == 3
    # Held by the run, the GIL would leave a few ticks at most.
    assert len(ticks) > 50 * elapsed, (len(ticks), elapsed)

"""silo.snapshot: an image object a notebook displays."""

import silo
from conftest import TINY_KEYS


def test_snapshot_is_a_png_a_notebook_shows(tmp_path):
    snap = silo.snapshot(outlets=[2.5], gravity=3, seed=2, width_px=160, height_px=200, **TINY_KEYS)
    png = snap._repr_png_()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    assert snap.svg.lstrip().startswith("<") and "svg" in snap.svg[:200]
    assert snap.path is None
    assert snap.save(tmp_path / "a.png").read_bytes() == png
    assert snap.save(tmp_path / "a.svg").read_text(encoding="utf-8") == snap.svg
    kept = silo.snapshot(outlets=[2.5], gravity=3, seed=2, width_px=160, height_px=200, out=tmp_path / "fig", **TINY_KEYS)
    assert kept.png == png, "the same silo, the same picture"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "a.svg", "fig.json", "fig.png", "fig.svg"]

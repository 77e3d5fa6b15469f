#!/usr/bin/env python3
"""The tables of docs/gravity.md, "How deep the grains overlap", from the
probe `examples/overlaps.rs` (`cargo run --release --example overlaps --
CONFIG.toml AVALANCHES`) on each case's configuration.

    scripts/overlaps-table.py fill           the fill, one row per case
    scripts/overlaps-table.py reinjection    grains reinjected from the top

A case is a series' `config.toml` in runs/ (its own trajectory) or the
defaults with a few keys set (seed 1), written to a temporary file. The
estimate is the probe's `estimated` column (`Config::fill_impact`,
`Config::reinjection_impact`). The probes take some 20 CPU-minutes in all;
the test of the docs' tables runs them only with `SILO_DOC_PROBES=1`.
Standard library only.
"""

import csv
import io
import math
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# The four constants 9.81 (5) times softer: stiffnesses over it, dampings
# over its square root, so the restitution stays.
SOFT = lambda f: {"kn": 1e5 / f, "kt": 1e5 / 3.5 / f, "gamma_n": 300 / math.sqrt(f), "gamma_t": 200 / math.sqrt(f)}

FILL = [  # (grains, Gamma shown, kappa shown, config or keys)
    ("baseline", "0.1", "runs/sensitivity-gravity/series/baseline/D3_G0.1/config.toml"),
    ("baseline", "1", {"protocol": {"gravity": 1.0}}),
    ("baseline", "3", "runs/sensitivity-screening/series/baseline/D3_G3/config.toml"),
    ("baseline", "10", "runs/sensitivity-gravity/series/baseline/D3_G10/config.toml"),
    ("baseline, second seed", "10", "runs/sensitivity-gravity/series/replicate=2/D3_G10/config.toml"),
    ("baseline, 315 grains (drop 25 d)", "10", {"silo": {"grains": 315}, "protocol": {"gravity": 10.0}}),
    ("baseline, 1260 grains (drop 99 d)", "10", {"silo": {"grains": 1260}, "protocol": {"gravity": 10.0}}),
    ("softer (÷ 9.81)", "3", {"contact": SOFT(9.81), "protocol": {"gravity": 3.0}}),
    ("softer", "5", {"contact": SOFT(9.81), "protocol": {"gravity": 5.0}}),
    ("softer", "8", {"contact": SOFT(9.81), "protocol": {"gravity": 8.0}}),
    ("softer", "10", {"contact": SOFT(9.81), "protocol": {"gravity": 10.0}}),
]

TOP = {"reinjection": "top"}
REINJECTION = [  # (silo, release height, keys, avalanches)
    ("315 grains, `W = 18`", "20 d (default)", {"silo": {"grains": 315, **TOP}}, 4),
    ("315 grains, `W = 18`", "80 d", {"silo": {"grains": 315, **TOP, "reinjection_height": 80.0}}, 4),
    ("150 grains, `W = 10`", "60 d", {"silo": {"grains": 150, "width": 10.0, **TOP, "reinjection_height": 60.0}}, 2),
    (
        "315 grains, fill 0.5 dense, five times softer",
        "20 d",
        {"silo": {"grains": 315, "fill_packing": 0.5, **TOP}, "contact": SOFT(5)},
        4,
    ),
]


def toml(keys):
    """A configuration of the defaults with `keys` set, seed 1."""
    lines = ["seed = 1"]
    for table, values in keys.items():
        lines.append(f"[{table}]")
        for k, v in values.items():
            lines.append(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v!r}")
    return "\n".join(lines) + "\n"


def probe(config, avalanches, tmp):
    if isinstance(config, dict):
        path = Path(tmp) / f"case-{len(list(Path(tmp).iterdir()))}.toml"
        path.write_text(toml(config if "protocol" in config else {**config, "protocol": {"gravity": 10.0}}))
        config = path
    else:
        config = ROOT / config
    out = subprocess.run(
        ["cargo", "run", "--quiet", "--release", "--example", "overlaps", "--", str(config), str(avalanches)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    return list(csv.DictReader(io.StringIO(out.stdout))), out.returncode == 0


def kappa(x):
    """`1e4`, `3.3e4`, `3398`: a power of ten as one, else 2 significant
    digits above 1e4 and whole numbers below."""
    x = float(x)
    e = round(math.log10(x))
    if abs(x - 10**e) < 1e-6 * x:
        return f"1e{e}"
    return f"{x:.2g}".replace("e+0", "e") if x >= 1e4 else f"{x:.0f}"


def fill(tmp):
    print("| grains | `Gamma` | `kappa` | estimated | measured |")
    print("|---|---|---|---|---|")
    for grains, gamma, config in FILL:
        rows, ok = probe(config, 1, tmp)
        f = rows[0]
        measured = f"{float(f['deepest_overlap']):.4f}" if ok or rows[1:] else "fails"
        print(f"| {grains} | {gamma} | {kappa(f['softness'])} | {float(f['estimated']):.3g} | {measured} |")


def reinjection(tmp):
    print("| silo | `kappa` | release height | estimated | measured |")
    print("|---|---|---|---|---|")
    for silo, height, keys, avalanches in REINJECTION:
        rows, ok = probe(keys, avalanches, tmp)
        if not ok:
            sys.exit(f"the probe of {silo}, {height} failed")
        depths = [float(r["deepest_overlap"]) for r in rows if r["phase"] == "avalanche"]
        a = rows[-1]
        print(
            f"| {silo} | {kappa(a['softness'])} | {height} | {float(a['estimated']):.3g} "
            f"| {min(depths):.3f} to {max(depths):.3f} |"
        )


if __name__ == "__main__":
    if sys.argv[1:] not in (["fill"], ["reinjection"]):
        sys.exit(__doc__)
    with tempfile.TemporaryDirectory() as tmp:
        {"fill": fill, "reinjection": reinjection}[sys.argv[1]](tmp)

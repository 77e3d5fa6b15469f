#!/usr/bin/env python3
"""Tables of the probe `examples/clog_loads.rs`, from its files in
runs/clog-loads/ (`runs/clog-loads/run.sh` writes them): docs/sensitivity.md,
"The walls at the clog".

    scripts/clog-loads-table.py walls runs/clog-loads runs/sensitivity-screening/analysis
    scripts/clog-loads-table.py janssen runs/clog-loads

`walls`: per probe, the walls' share of the clogged pile's weight, `1 −
bottom / weight`, over the clogs after the transient (the first avalanche
left out): mean ± standard error, and range. Beside it the share on the
settled fill, from the screening's analysis (`summary.json`'s pressures).

`janssen`: the share Janssen's fully mobilised walls would carry, `1 − (λ /
H)(1 − exp(−H / λ))` with `λ = W / (2 K μ_wall)`, `K = 0.5`, beside the
measured share at Γ = 3. The script only reads; standard library only.
"""

import csv
import importlib.util
import math
import sys
from pathlib import Path

_spec = importlib.util.spec_from_file_location("series_table", Path(__file__).with_name("series-table.py"))
_series = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_series)

# (height, walls, the probe's name less `_G<Γ>`, the screening's variant, width)
PROBES = [
    ("15 d (315)", "μ_wall = 0.5", "silo.grains=315,silo.wall_friction=0.5", 18),
    ("30 d (630)", "μ_wall = 0.5", "silo.wall_friction=0.5", 18),
    ("60 d (1260)", "μ_wall = 0.5", "silo.grains=1260,silo.wall_friction=0.5", 18),
    ("30 d, W = 30 (1050)", "μ_wall = 0.5", "silo.grains=1050,silo.wall_friction=0.5,silo.width=30.0", 30),
    ("30 d (630)", "smooth", "baseline", 18),
    ("60 d (1260)", "smooth", "silo.grains=1260", 18),
]
GRAVITIES = (0.1, 3)
K, MU = 0.5, 0.5


def minus(text):
    return text.replace("-", "−")


def shares(folder, variant, g):
    """The walls' shares (%) at the clogs after the transient, or None
    where the probe was not run."""
    path = Path(folder) / f"{variant.replace(',', '+')}_G{g:g}.csv"
    if not path.is_file():
        return None
    rows = list(csv.DictReader(open(path, newline="")))
    return [100 * float(r["wall_share"]) for r in rows if int(r["avalanche"]) > 0]


def mean_sem(xs):
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))
    return m, sd / math.sqrt(len(xs))


def walls(folder, analysis):
    screening = _series.Campaign(analysis)
    print("| height (N, at W = 18 unless said) | walls | Γ = 0.1 | Γ = 3 | on the fill (Γ = 0.1, 3) |")
    print("|---|---|---|---|---|")
    for height, wall, variant, _ in PROBES:
        cells = []
        for g in GRAVITIES:
            xs = shares(folder, variant, g)
            if xs is None:
                cells.append("")
                continue
            m, e = mean_sem(xs)
            cells.append(minus(f"{m:.1f} ± {e:.1f} % ({min(xs):.1f} to {max(xs):.1f})"))
        fill = ", ".join(_series.share(screening.s(_series.sp(variant, g))) for g in GRAVITIES)
        fill = fill.replace(" %,", ",")
        print(f"| {height} | {wall} | {cells[0]} | {cells[1]} | {fill} |".replace("|  |", "| |"))


def janssen(folder):
    print("| height | fully mobilised share | measured at Γ = 3 |")
    print("|---|---|---|")
    for height, wall, variant, width in PROBES:
        if wall == "smooth":
            continue
        h = float(height.split(" d")[0])
        lam = width / (2 * K * MU)
        full = 1 - lam / h * (1 - math.exp(-h / lam))
        label = height.split(" (")[0] + (f" (λ = {lam:g} d)" if width != 18 else "")
        m, _ = mean_sem(shares(folder, variant, 3))
        print(f"| {label} | {100 * full:.0f} % | {minus(f'{m:.1f}')} % |")


def main(args):
    if len(args) == 3 and args[0] == "walls":
        walls(args[1], args[2])
    elif len(args) == 2 and args[0] == "janssen":
        janssen(args[1])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])

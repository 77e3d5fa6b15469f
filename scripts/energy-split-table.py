#!/usr/bin/env python3
"""Tables of the probe `examples/energy_split.rs`, from its files in
runs/energy-split/ (`runs/energy-split/run.sh` writes them).

    scripts/energy-split-table.py            docs/sensitivity.md, "Where the kinetic energy is"
    scripts/energy-split-table.py --bands    docs/gravity.md, the `limit` rule's looser pile

Without an option: per probe, energies per unit of gravity (m Gamma g d),
the bulk's steady, unsteady, shear and fluctuation parts, and the
per-avalanche descent over a steady one (duration-weighted over the
avalanches of 10 grains or more, with its standard error).

`--bands`: per fill at Gamma = 0.1, the means over the bands of 4 d between
12 and 28 d above the base of their grains, their E_k, and their shear (the
mean flow less the band's motion as one), and the E_k of the two bands
below 8 d, all in m g d. Standard library only.
"""
import csv, math, re, pathlib, sys

HERE = pathlib.Path(__file__).resolve().parent.parent / "runs" / "energy-split"
PROBES = [  # (probe, the table's name, grains, width)
    ("baseline_G0.1", "baseline (30 d), Γ = 0.1", 630, 18),
    ("baseline_G3", "baseline (30 d), Γ = 3", 630, 18),
    ("contact.scaling=weight_G3", "baseline, Γ = 3, contacts scaled to the weight", 630, 18),
    ("silo.grains=1260_G0.1", "twice the height (60 d), Γ = 0.1", 1260, 18),
    ("silo.grains=1260+contact.scaling=weight_G3", "twice the height, Γ = 3, contacts scaled to the weight", 1260, 18),
    ("silo.grains=1260_G3", "twice the height, Γ = 3", 1260, 18),
    ("silo.grains=1050+silo.width=30.0_G0.1", "30 d wide (30 d), Γ = 0.1", 1050, 30),
    ("silo.grains=1050+silo.width=30.0_G3", "30 d wide, Γ = 3", 1050, 30),
    ("silo.grains=315_G3", "half the height (15 d), Γ = 3", 315, 18),
]
GRAINS_PER_HEIGHT = 19.5 / 18  # grains per d of height in the bulk, per d of width

def split():
    for probe, label, n, width in PROBES:
        if not (HERE / f"{probe}.profile.csv").exists():
            continue
        g = float(re.search(r"_G([0-9.]+)$", probe).group(1))
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(HERE / f"{probe}.profile.csv"))]
        full = [r for r in rows if r["grains"] > 60]  # bands full of grains
        total = sum(r["energy"] for r in rows)
        outlet = sum(r["energy"] for r in rows if r["band_top"] <= 8)
        bulk = [r for r in full if r["band_bottom"] >= 8]
        e, mf, bf, u = (sum(r[k] for r in bulk) for k in ("energy", "mean_flow", "band_flow", "uniform_descent"))
        avalanches = [r for r in csv.DictReader(open(HERE / f"{probe}.csv"))]
        flowing = [r for r in avalanches if int(r["size"]) >= 2]
        q = sum(int(r["size"]) - 1 for r in flowing) / sum(float(r["duration_tau"]) for r in flowing)
        ratios, weights = [], []
        for r in (r for r in avalanches if int(r["size"]) >= 10):
            v = (int(r["size"]) - 1) / float(r["duration_tau"]) / (GRAINS_PER_HEIGHT * width)
            ratios.append(float(r["descent"]) / (0.5 * n * v * v))
            weights.append(float(r["duration_tau"]))
        w = sum(weights)
        mean = sum(x * k for x, k in zip(ratios, weights)) / w
        var = sum(k * (x - mean) ** 2 for x, k in zip(ratios, weights)) / w
        n_eff = w * w / sum(k * k for k in weights)
        print(
            f"| {label} | {total / g:.1f} | {q / g ** 0.5:.2f} | {outlet / g:.1f} | {e / g:.1f} | {u / g:.1f} "
            f"| {(bf - u) / g:.1f} | {(mf - bf) / g:.1f} | {(e - mf) / g:.1f} | {(total - outlet - e) / g:.1f} "
            f"| {(bf - u) / u:.2f} | {bulk[0]['band_flow'] / bulk[0]['uniform_descent']:.2f} → "
            f"{bulk[-1]['band_flow'] / bulk[-1]['uniform_descent']:.2f} | {mean:.2f} ± {math.sqrt(var / n_eff):.2f} |"
        )


BANDS = [  # (probe, the table's name)
    ("contact.sliding_spring=limit+seed2031_G0.1", "`limit`, seed 2031"),
    ("contact.sliding_spring=limit+seed2033_G0.1", "`limit`, seed 2033"),
    ("baseline_G0.1", "baseline, seed 2027"),
]


def bands():
    print("| fill | grains per band | E_k per band (m g d) | shear across the width (m g d) | E_k below 8 d (m g d) |")
    print("|---|---|---|---|---|")
    for probe, label in BANDS:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(HERE / f"{probe}.profile.csv"))]
        bulk = [r for r in rows if 12 <= r["band_bottom"] and r["band_top"] <= 28]
        mean = lambda f: sum(f(r) for r in bulk) / len(bulk)
        outlet = sum(r["energy"] for r in rows if r["band_top"] <= 8)
        print(
            f"| {label} | {mean(lambda r: r['grains']):.1f} | {mean(lambda r: r['energy']):.3f} "
            f"| {mean(lambda r: r['mean_flow'] - r['band_flow']):.3f} | {outlet:.2f} |"
        )


if __name__ == "__main__":
    if sys.argv[1:] == ["--bands"]:
        bands()
    elif sys.argv[1:]:
        sys.exit(__doc__)
    else:
        split()

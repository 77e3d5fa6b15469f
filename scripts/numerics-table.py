#!/usr/bin/env python3
"""The time-step campaign's table (docs/model.md, "The study's numerics"),
from `silo analyze runs/numerics`'s tables: the baseline's
`analysis/series.csv` and each variant's `analysis/variants/*/series.csv`.

    scripts/numerics-table.py runs/numerics/analysis

Per point and variant: <s>, Q, E_k, the arch's grains and p_b, each with its
error across fills and its z against the schedule's series at the same
point (the `baseline`). Then, per variant, the chi-square of all its z over
every observable and point, its p-value and the largest |z|: the decision
rule takes the coarsest step whose p >= 0.05 and whose |z| stay below 3.
Series not finished are left out. Standard library only.
"""

import csv
import glob
import math
import os
import sys

OBSERVABLES = [
    ("<s>", "mean_size", "mean_size_error"),
    ("Q (1/s)", "flow_rate_per_s", "flow_rate_per_s_error"),
    ("E_k (mm²/s²)", "kinetic_energy_mm2_s2", "kinetic_energy_mm2_s2_error"),
    ("arch grains", "arch_grains", "arch_grains_error"),
    ("p_b", "p_b", "p_b_err"),
]


def num(row, key):
    v = row.get(key, "")
    try:
        x = float(v)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def fmt(value, err):
    if value is None:
        return "–"
    if err is None or err <= 0:
        return f"{value:.4g}"
    digits = max(0, 1 - math.floor(math.log10(err)))
    if abs(value) >= 1e5:
        exp = math.floor(math.log10(abs(value)))
        return f"({fmt(value / 10**exp, err / 10**exp)})e{exp}"
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def chi2_sf(x, k):
    """P(chi2_k > x), by the regularized upper incomplete gamma function."""
    if k <= 0:
        return None
    a, x2 = k / 2.0, x / 2.0
    if x2 <= 0:
        return 1.0
    if x2 < a + 1:
        # Series for the lower function.
        term = total = 1.0 / a
        n = 1
        while abs(term) > 1e-15 * abs(total):
            term *= x2 / (a + n)
            total += term
            n += 1
        return 1.0 - total * math.exp(-x2 + a * math.log(x2) - math.lgamma(a))
    # Continued fraction for the upper function (Lentz).
    b, c, d = x2 + 1 - a, 1e300, 1.0 / (x2 + 1 - a)
    h = d
    for i in range(1, 1000):
        an = -i * (i - a)
        b += 2
        d = an * d + b
        d = 1e-300 if abs(d) < 1e-300 else d
        c = b + an / c
        c = 1e-300 if abs(c) < 1e-300 else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1) < 1e-15:
            break
    return h * math.exp(-x2 + a * math.log(x2) - math.lgamma(a))


def variant_of(path):
    parts = path.split("/")
    return parts[1] if len(parts) >= 3 else "baseline"


def main(analysis):
    rows = []
    tables = [os.path.join(analysis, "series.csv")]
    tables += sorted(glob.glob(os.path.join(analysis, "variants", "*", "series.csv")))
    for path in tables:
        with open(path, newline="") as f:
            rows += [r for r in csv.DictReader(f) if not r.get("planned_avalanches")]
    base = {}
    for r in rows:
        if variant_of(r["path"]) == "baseline":
            base[(r["outlet"], r["gravity"])] = r
    header = ["variant", "D", "Γ", "n (fills)"] + [o[0] for o in OBSERVABLES]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    zs = {}
    order = sorted(rows, key=lambda r: (variant_of(r["path"]) != "baseline", variant_of(r["path"]),
                                        float(r["outlet"]), float(r["gravity"])))
    for r in order:
        v = variant_of(r["path"])
        b = base.get((r["outlet"], r["gravity"]))
        cells = [v, r["outlet"], r["gravity"], f"{r['n']} ({r['fills']})"]
        for _, key, err in OBSERVABLES:
            x, e = num(r, key), num(r, err)
            cell = fmt(x, e)
            if v != "baseline" and b is not None:
                y, f = num(b, key), num(b, err)
                if None not in (x, e, y, f) and math.hypot(e, f) > 0:
                    z = (x - y) / math.hypot(e, f)
                    zs.setdefault(v, []).append(z)
                    cell += f" ({z:+.1f}σ)"
            cells.append(cell)
        print("| " + " | ".join(cells) + " |")
    print()
    print("| variant | z values | chi-square | p | largest \\|z\\| |")
    print("|---|---|---|---|---|")
    for v, z in sorted(zs.items()):
        chi2 = sum(x * x for x in z)
        p = chi2_sf(chi2, len(z))
        print(f"| {v} | {len(z)} | {chi2:.1f} | {p:.3f} | {max(abs(x) for x in z):.1f} |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])

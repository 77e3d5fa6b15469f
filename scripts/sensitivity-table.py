#!/usr/bin/env python3
"""Markdown tables of a sweep's sensitivity, from `silo analyze`'s
`analysis/sensitivity.csv` (docs/gravity.md's tables are made so).

    scripts/sensitivity-table.py runs/sensitivity-gravity/analysis/sensitivity.csv

Per variant and outlet: <s> +- sem at each gravity (with its avalanches),
the slope of ln<s> against Gamma^0.5 and <s0>, then Q and E_k; each change
against the baseline in standard errors (z). A value from a series not
finished yet (`silo analyze --partial`) carries a `*`. Long numbers in a
variant's name are shown to 4 significant digits (the grid file has them
in full). Standard library only.
"""

import csv
import math
import sys


def fmt(value, err):
    """`25.8 ± 1.8`: the error to two significant digits, the value to match."""
    if value is None:
        return "–"
    if abs(value) >= 1e5:
        # `(2.94 ± 0.06)e6`
        exp = math.floor(math.log10(abs(value)))
        scaled = fmt(value / 10**exp, err / 10**exp if err is not None else None)
        return f"({scaled})e{exp}"
    if err is None or err <= 0 or not math.isfinite(err):
        return f"{value:.4g}"
    digits = max(0, 1 - math.floor(math.log10(err)))
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def short(variant):
    """A variant's name with each long number (over 8 characters) to 4
    significant digits: `contact.kn=10193.67991845056` reads
    `contact.kn=1.019e4`; `numerics.steps_per_contact=100.0` stays."""
    parts = []
    for part in variant.split(","):
        key, eq, value = part.partition("=")
        try:
            x = float(value)
            if len(value) <= 8:
                raise ValueError
        except ValueError:
            parts.append(part)
            continue
        text = f"{x:.4g}".replace("e+0", "e").replace("e-0", "e-").replace("e+", "e")
        parts.append(key + eq + text)
    return ",".join(parts)


def number(text):
    return float(text) if text not in ("", None) else None


def main(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    outlets = sorted({number(r["outlet"]) for r in rows if r["outlet"]})
    gravities = sorted({number(r["gravity"]) for r in rows if r["gravity"]})

    def find(variant, quantity, outlet=None, gravity=None):
        for r in rows:
            if (
                r["variant"] == variant
                and r["quantity"] == quantity
                and number(r["outlet"]) == outlet
                and number(r["gravity"]) == gravity
            ):
                return r
        return None

    def cell(r, show_n=False, z=True):
        if r is None:
            return "–"
        text = fmt(number(r["value"]), number(r["err"]))
        if show_n and r["n"]:
            text += f" ({float(r['n']):.0f})"
        if r["unfinished"] == "true":
            text += "*"
        if z and r["z"]:
            text += f", z = {float(r['z']):+.1f}"
        return text

    interim = any(r["unfinished"] == "true" for r in rows)
    for d in outlets:
        g_cols = [f"<s> at Γ = {g:g} (n)" for g in gravities]
        print(f"\n**D = {d:g}: avalanche size and the gravity effect**\n")
        print("| variant | " + " | ".join(g_cols) + " | slope | <s0> |")
        print("|---" * (3 + len(gravities)) + "|")
        for v in variants:
            cells = [cell(find(v, "<s>", d, g), show_n=True) for g in gravities]
            cells += [cell(find(v, "slope", d)), cell(find(v, "<s0>", d))]
            print(f"| `{short(v)}` | " + " | ".join(cells) + " |")
        print(f"\n**D = {d:g}: flow rate Q (grains/s) and kinetic energy E_k (mm²/s²)**\n")
        heads = [f"Q at Γ = {g:g}" for g in gravities] + [f"E_k at Γ = {g:g}" for g in gravities]
        print("| variant | " + " | ".join(heads) + " |")
        print("|---" * (1 + len(heads)) + "|")
        for v in variants:
            cells = [cell(find(v, "Q", d, g)) for g in gravities]
            cells += [cell(find(v, "E_k", d, g)) for g in gravities]
            print(f"| `{short(v)}` | " + " | ".join(cells) + " |")
    if interim:
        print("\n`*`: from a series not finished yet (interim).")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])

#!/usr/bin/env python3
"""Markdown tables of a sweep's sensitivity, from `silo analyze`'s
`analysis/sensitivity.csv` (docs/gravity.md's and docs/sensitivity.md's
tables are made so).

    scripts/sensitivity-table.py runs/sensitivity-gravity/analysis/sensitivity.csv
    scripts/sensitivity-table.py --changes '<s>,<s0>' runs/sensitivity-screening/analysis/sensitivity.csv
    scripts/sensitivity-table.py --largest runs/sensitivity-screening/analysis/sensitivity.csv

Without an option, per variant and outlet: <s> +- its error at each gravity
(with its avalanches), the slope of ln<s> against Gamma^0.5 and <s0>, then
Q and E_k; each change against the baseline in standard errors (z).

`--changes Q1,Q2,...`: one table, a column per quantity and point (outlet,
gravity), the baseline's values first, then each variant's relative change
and its z, `+4.9 % (+0.4)` (a slope or an exponent: its value and its
difference, `0.19 ± 0.09 | +0.07 ± 0.11 (+0.6)`). A change beyond 3σ (the
analysis' verdict `moves`) is bold.

`--largest`: per variant that moves nothing, its largest |z| and where.

`--values Q1,Q2,... --variants V1,V2,...`: one table, a column per
quantity and point, a row per variant named, in that order: each value ±
its error, no comparison (`scripts/sensitivity-table.py --values '<s>,slope'
--variants replicate=1,replicate=2,baseline FILE`: the seeds beside their
pool).

A value from a series not finished yet (`silo analyze --partial`) carries a
`*`. Long numbers in a variant's name are shown to 4 significant digits (the
grid file has them in full). Standard library only.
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


def signed(x, digits):
    """`+4.9`, `−0.4`: a sign always, the minus as typeset."""
    text = f"{x:+.{digits}f}"
    return text.replace("-", "−")


def typeset(text):
    return text.replace("-", "−") if text.startswith("-") else text


# Quantities compared by their difference, not by a relative change.
DIFFERENCES = ("slope", "Q exponent", "E_k exponent")


def point_name(quantity, outlet, gravity, outlets):
    name = f"`{quantity}`" if quantity.startswith("<") else quantity
    at = []
    if outlet is not None and len(outlets) > 1:
        at.append(f"D = {outlet:g}")
    if gravity is not None:
        at.append(f"Γ = {gravity:g}")
    return name + (", " + ", ".join(at) if at else "")


def quantity_points(rows, quantities):
    """Each (quantity, D, Gamma) of `rows`, quantity by quantity, in order."""
    points = []
    for q in quantities:
        found = sorted(
            {(number(r["outlet"]), number(r["gravity"])) for r in rows if r["quantity"] == q},
            key=lambda p: (p[0] if p[0] is not None else -1, p[1] if p[1] is not None else -1),
        )
        if not found:
            sys.exit(f"no quantity {q!r} in the table")
        points += [(q, d, g) for d, g in found]
    return points


def changes(rows, quantities):
    """The `--changes` table of `rows` over `quantities`."""
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    outlets = sorted({number(r["outlet"]) for r in rows if r["outlet"]})
    points = quantity_points(rows, quantities)

    def find(variant, q, d, g):
        for r in rows:
            if r["variant"] == variant and r["quantity"] == q and number(r["outlet"]) == d and number(r["gravity"]) == g:
                return r
        return None

    heads = []
    for q, d, g in points:
        name = point_name(q, d, g, outlets)
        heads += [name, "change (z)"] if q in DIFFERENCES else [name]
    print("| variant | " + " | ".join(heads) + " |")
    print("|---" * (1 + len(heads)) + "|")
    for v in variants:
        cells = []
        for q, d, g in points:
            r = find(v, q, d, g)
            star = "*" if r is not None and r["unfinished"] == "true" else ""
            if r is None:
                cells += ["–", "–"] if q in DIFFERENCES else ["–"]
                continue
            value = typeset(fmt(number(r["value"]), number(r["err"]))) + star
            if r["verdict"] == "baseline":
                cells += [value, "—"] if q in DIFFERENCES else [value]
                continue
            z = number(r["z"])
            if q in DIFFERENCES:
                diff = fmt(number(r["difference"]), number(r["difference_err"]))
                text = f"{signed(number(r['difference']), 0)[0]}{diff.lstrip('-')} ({signed(z, 1)})"
                cells += [value, f"**{text}**" if r["verdict"] == "moves" else text]
                continue
            rc = 100 * number(r["relative_change"])
            text = f"{signed(rc, 1)} % ({signed(z, 1)}){star}"
            cells.append(f"**{text}**" if r["verdict"] == "moves" else text)
        print(f"| `{short(v)}` | " + " | ".join(cells) + " |")


def values(rows, quantities, variants):
    """The `--values` table: the variants' values of `quantities`."""
    outlets = sorted({number(r["outlet"]) for r in rows if r["outlet"]})
    points = quantity_points(rows, quantities)
    print("| variant | " + " | ".join(point_name(q, d, g, outlets) for q, d, g in points) + " |")
    print("|---" * (1 + len(points)) + "|")
    for v in variants:
        cells = []
        for q, d, g in points:
            r = next(
                (r for r in rows if r["variant"] == v and r["quantity"] == q and number(r["outlet"]) == d and number(r["gravity"]) == g),
                None,
            )
            if r is None:
                cells.append("–")
                continue
            star = "*" if r["unfinished"] == "true" else ""
            cells.append(typeset(fmt(number(r["value"]), number(r["err"]))) + star)
        print(f"| `{short(v)}` | " + " | ".join(cells) + " |")


def largest(rows):
    """The `--largest` table: each variant that moves nothing, its largest |z|."""
    variants = list(dict.fromkeys(r["variant"] for r in rows if r["verdict"] != "baseline"))
    outlets = sorted({number(r["outlet"]) for r in rows if r["outlet"]})
    print("| variant | largest z, in absolute value | on |")
    print("|---|---|---|")
    for v in variants:
        mine = [r for r in rows if r["variant"] == v and r["z"]]
        if not mine or any(r["verdict"] == "moves" for r in mine):
            continue
        top = max(mine, key=lambda r: abs(number(r["z"])))
        on = point_name(top["quantity"], number(top["outlet"]), number(top["gravity"]), outlets)
        print(f"| `{short(v)}` | {abs(number(top['z'])):.1f} | {on} |")


def main(path, mode=None, quantities=None):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    if mode == "changes":
        return changes(rows, quantities)
    if mode == "largest":
        return largest(rows)
    if mode == "values":
        return values(rows, quantities[0], quantities[1])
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
    args = sys.argv[1:]
    if len(args) == 3 and args[0] == "--changes":
        main(args[2], "changes", args[1].split(","))
    elif len(args) == 5 and args[0] == "--values" and args[2] == "--variants":
        main(args[4], "values", (args[1].split(","), args[3].split(",")))
    elif len(args) == 2 and args[0] == "--largest":
        main(args[1], "largest")
    elif len(args) == 1 and not args[0].startswith("-"):
        main(args[0])
    else:
        sys.exit(__doc__)

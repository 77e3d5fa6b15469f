#!/usr/bin/env python3
"""A Markdown table of series grouped by their grains' softness and
restitution, from `silo analyze`'s `series.csv` (docs/gravity.md's table
of <s> by kappa and e is made so).

    scripts/softness-table.py runs/sensitivity-gravity/analysis [MORE ...]

Each argument is an analysis folder (its `variants/*/series.csv` are read,
or its `series.csv` when it has no variants) or a `series.csv` file. One row
per finished series, sorted by the softness kappa = k_n d / (m Gamma g)
(stiffest first), then by the restitution (over-damped contacts first):
kappa, e, the series, Gamma, <s> +- its error (avalanches), the kinetic
energy per weight E_k / Gamma in m Gamma g d, and the flow rate per weight
Q / Gamma^0.5 in grains per tau. The errors are series.csv's across the
fills (`*_error`), or the within-fill ones from an older analysis. Then,
for each set of two or more series alike in outlet, softness and
restitution (to 2 significant digits), their weighted mean <s> and the
chi-square of their spread: alike series are the same physics at any
gravity, so they should agree within their errors. Series still running (no softness in series.csv yet) are
listed below, not in the tables.

    scripts/softness-table.py --lag1 ANALYSIS [MORE ...]
    scripts/softness-table.py --fills ANALYSIS [MORE ...]

`--lag1`: over every series of the analyses (finished: an analysis made
without `--partial`), the mean of
`size_lag1_correlation` and its standard error, the largest, and the series
the analysis warns of (beyond 3 / sqrt(pairs)). `--fills`: each pooled series
(a baseline and its replicates), its fills, their Birge factors on <s>, Q and
E_k and the p-values of their disagreement. Standard library only.
"""

import csv
import importlib.util
import math
import sys
from pathlib import Path

# 1 m g d (m = 1, g = 9.81 m/s^2, d = 1 mm) in mm^2/s^2, as in silo-results.
ENERGY_MM2_S2 = 9810.0

_spec = importlib.util.spec_from_file_location(
    "sensitivity_table", Path(__file__).with_name("sensitivity-table.py")
)
_table = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_table)
fmt, short = _table.fmt, _table.short


def number(text):
    return float(text) if text not in ("", None) else None


def error(r, column, within):
    """A series' error across its fills (`series.csv`'s `*_error`), or the
    within-fill one (`within`) from an analysis older than that column."""
    return number(r.get(column, r[within]))


def sig(x, digits=2):
    """x rounded to `digits` significant digits, the key series group by."""
    return float(f"{x:.{digits - 1}e}")


def tables(arg):
    """The series.csv files of one argument: an analysis folder's per-variant
    tables first (a replicated baseline is there, one table a replicate),
    then its own (the baseline of a sweep without replicates)."""
    path = Path(arg)
    if path.is_file():
        return [path]
    found = sorted((path / "variants").glob("*/series.csv"))
    if (path / "series.csv").is_file():
        found.append(path / "series.csv")
    if not found:
        sys.exit(f"{arg}: neither a series.csv nor an analysis folder with one")
    return found


def variant_of(series_path):
    """`series/contact.scaling=weight/D3_G10` is of `contact.scaling=weight`;
    `series/D3_G10` (a sweep without variants) and `series/replicate=1/...`
    of the baseline."""
    parts = series_path.split("/")
    name = parts[1] if len(parts) == 3 else "baseline"
    return "baseline" if name == "replicate=1" else name


def compact(x):
    """`1e6`, `1.02e5`, `3.33e4`: three significant digits, no `+0`."""
    return f"{x:.3g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def rows_of(args):
    finished, running, seen = [], [], set()
    for arg in args:
        for path in tables(arg):
            with open(path, newline="") as f:
                for r in csv.DictReader(f):
                    if "softness" not in r:
                        sys.exit(f"{path}: no softness column; analyze its sweep again with this silo")
                    # A pooled row ("A + B") repeats series listed on their own;
                    # a path is one series within its own analysis.
                    if " + " in r["path"] or (arg, r["path"]) in seen:
                        continue
                    seen.add((arg, r["path"]))
                    r["variant"] = variant_of(r["path"])
                    (finished if number(r["softness"]) else running).append(r)
    return finished, running


def order(r):
    e = number(r["restitution"])
    return (-sig(number(r["softness"])), sig(e) if e is not None else -1.0, number(r["gravity"]), r["path"])


def chi2_p(chi2, dof):
    """P(X >= chi2) for a chi-square of `dof` degrees of freedom: the upper
    regularised gamma function Q(dof/2, chi2/2), from the series of the
    lower one."""
    a, x = dof / 2, chi2 / 2
    if x <= 0:
        return 1.0
    term = total = 1.0 / a
    n = 0
    while term > 1e-15 * total and n < 10000:
        n += 1
        term *= x / (a + n)
        total += term
    return max(0.0, 1.0 - math.exp(a * math.log(x) - x - math.lgamma(a)) * total)


def group_key(r):
    e = number(r["restitution"])
    return (number(r["outlet"]), sig(number(r["softness"])), None if e is None else sig(e))


def agreement(rows):
    """The weighted mean <s> of series alike in softness and restitution,
    and the chi-square of their spread about it: (mean, err, chi2, dof)."""
    pts = [(number(r["mean_size"]), error(r, "mean_size_error", "mean_size_sem")) for r in rows]
    pts = [(m, e) for m, e in pts if m is not None and e]
    w = [1 / e**2 for _, e in pts]
    mean = sum(wi * m for wi, (m, _) in zip(w, pts)) / sum(w)
    chi2 = sum(((m - mean) / e) ** 2 for m, e in pts)
    return mean, 1 / math.sqrt(sum(w)), chi2, len(pts) - 1


def lag1(args):
    # Every series the analyses read, with a softness or not (series older
    # than the `contact` record have none).
    finished, older = rows_of(args)
    finished += older
    r = [number(x["size_lag1_correlation"]) for x in finished]
    r = [x for x in r if x is not None]
    if len(r) < 2:
        sys.exit("fewer than two series with a lag-1 correlation")
    mean = sum(r) / len(r)
    sd = math.sqrt(sum((x - mean) ** 2 for x in r) / (len(r) - 1))
    warned = sum("successive avalanche sizes are correlated" in x["warning"] for x in finished)
    top = max(r, key=abs)
    print("| series | mean lag-1 correlation of sizes | largest | warned of (beyond 3 / sqrt(pairs)) |")
    print("|---|---|---|---|")
    print(f"| {len(r)} | {fmt(mean, sd / math.sqrt(len(r))).replace('-', '−')} | {top:+.3f} | {warned} |".replace("+-", "−").replace("-", "−"))


def fills(args):
    print("| pooled series | fills | Birge factor, `<s>` (p) | Q | E_k (p) |")
    print("|---|---|---|---|---|")
    seen = set()
    for arg in args:
        for path in tables(arg):
            with open(path, newline="") as f:
                for r in csv.DictReader(f):
                    if " + " not in r["path"] or (arg, r["path"]) in seen:
                        continue
                    seen.add((arg, r["path"]))
                    cells = [
                        f"D = {number(r['outlet']):g}, Γ = {number(r['gravity']):g}",
                        r["fills"],
                        f"{number(r['fills_size_scale']):.3g} ({number(r['fills_size_p']):.2g})",
                        f"{number(r['fills_flow_scale']):.3g}",
                        f"{number(r['fills_energy_scale']):.3g} ({number(r['fills_energy_p']):.2g})",
                    ]
                    print("| " + " | ".join(cells) + " |")


def main(args):
    if args[0] == "--lag1":
        return lag1(args[1:])
    if args[0] == "--fills":
        return fills(args[1:])
    finished, running = rows_of(args)
    if not finished and not running:
        sys.exit("no series in " + " ".join(args))
    print("| `kappa` | `e` | series | D | `Gamma` | `<s>` (n) | `E_k / Gamma` (m Γg d) | `Q / Gamma^0.5` (per tau) |")
    print("|---" * 8 + "|")
    for r in sorted(finished, key=order):
        g = number(r["gravity"])
        e = number(r["restitution"])
        ek, ek_err = number(r["kinetic_energy_mm2_s2"]), error(r, "kinetic_energy_mm2_s2_error", "kinetic_energy_mm2_s2_err")
        q, q_err = number(r["flow_rate_per_tau"]), error(r, "flow_rate_per_tau_error", "flow_rate_per_tau_err")
        per_weight = ENERGY_MM2_S2 * g
        cells = [
            compact(number(r["softness"])),
            "over-damped" if e is None else f"{e:.2g}",
            f"`{short(r['variant'])}`",
            f"{number(r['outlet']):g}",
            f"{g:g}",
            fmt(number(r["mean_size"]), error(r, "mean_size_error", "mean_size_sem")) + f" ({number(r['n']):.0f})",
            "–" if ek is None else fmt(ek / per_weight, (ek_err or 0.0) / per_weight),
            "–" if q is None else fmt(q / math.sqrt(g), (q_err or 0.0) / math.sqrt(g)),
        ]
        print("| " + " | ".join(cells) + " |")
    groups = {}
    for r in sorted(finished, key=order):
        groups.setdefault(group_key(r), []).append(r)
    alike = [(k, rows) for k, rows in groups.items() if len(rows) >= 2]
    if alike:
        print("\nSeries alike in softness and restitution (2 significant digits), their weighted")
        print("mean `<s>` and the chi-square of their spread about it:\n")
        print("| D | `kappa` | `e` | series | weighted `<s>` | chi-square / dof | p |")
        print("|---" * 7 + "|")
        for (d, kappa, e), rows in alike:
            mean, err, chi2, dof = agreement(rows)
            cells = [
                f"{d:g}",
                compact(kappa),
                "over-damped" if e is None else f"{e:.2g}",
                str(len(rows)),
                fmt(mean, err),
                f"{chi2:.2f} / {dof}",
                f"{chi2_p(chi2, dof):.2f}",
            ]
            print("| " + " | ".join(cells) + " |")
    if running:
        print("\nNot finished yet, so not in the table:")
        for r in sorted(running, key=lambda r: r["path"]):
            print(f"- `{r['path']}` ({number(r['n']):.0f} avalanches so far)")


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help") or sys.argv[1:] in (["--lag1"], ["--fills"]):
        sys.exit(__doc__)
    main(sys.argv[1:])

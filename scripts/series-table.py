#!/usr/bin/env python3
"""The tables of docs/gravity.md and docs/sensitivity.md that combine
series of several campaigns, from what `silo analyze` writes: each series'
`analysis.json` (its own and its variants', `variants/*/analysis.json`) and
`sensitivity.csv`.

    scripts/series-table.py NAME ANALYSIS [MORE ...]
    scripts/series-table.py --list

NAME is one of the tables below (`--list` names them); each ANALYSIS is a
campaign's analysis folder (`runs/<folder>/analysis`, what `silo analyze
runs/<folder>` writes). A campaign is known by its folder's name; an
analysis made with `--no-pool-replicates` (its variants compared with the
first baseline alone, not with the pool of the baseline and its
replicates) stands apart from the pooled one. scripts/doc-tables.py reads
`runs/<folder>/analysis-unpooled` as that analysis.

The script formats what the analysis computed: values with their errors
across fills (`*_error`), relative changes and their z from
`sensitivity.csv`. It computes ratios of two numbers of one series (a
pressure over the weight, an energy over the gravity) and nothing else.
Standard library only.
"""

import csv
import importlib.util
import json
import math
import sys
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "sensitivity_table", Path(__file__).with_name("sensitivity-table.py")
)
_table = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_table)
fmt, typeset, signed = _table.fmt, _table.typeset, _table.signed

# 1 m g d (m = 1, g = 9.81 m/s^2, d = 1 mm) in mm^2/s^2, as in silo-results.
ENERGY_MM2_S2 = 9810.0


class Campaign:
    """One analysis folder: its series by path, its comparisons."""

    def __init__(self, path):
        self.path = Path(path)
        top = json.loads((self.path / "analysis.json").read_text())
        self.pooled = top["options"].get("pool_replicates", True)
        name = self.path.resolve().parent.name
        self.name = name.removesuffix(".unpooled")
        self.series = {}
        for f in [self.path / "analysis.json"] + sorted(self.path.glob("variants/*/analysis.json")):
            for s in json.loads(f.read_text())["series"]:
                self.series.setdefault(s["path"], s)
        self.rows = []
        if (self.path / "sensitivity.csv").is_file():
            with open(self.path / "sensitivity.csv", newline="") as f:
                self.rows = list(csv.DictReader(f))

    def s(self, path):
        if path not in self.series:
            sys.exit(f"{self.path}: no series {path!r}")
        return self.series[path]

    def cmp(self, variant, quantity, outlet=None, gravity=None):
        for r in self.rows:
            if (
                r["variant"] == variant
                and r["quantity"] == quantity
                and num(r["outlet"]) == outlet
                and num(r["gravity"]) == gravity
            ):
                return r
        sys.exit(f"{self.path}: no comparison of {variant} on {quantity} at D = {outlet}, Γ = {gravity}")


def num(text):
    return float(text) if text not in ("", None) else None


CAMPAIGNS = {}


def c(name, pooled=True):
    key = (name, pooled)
    if key not in CAMPAIGNS:
        sys.exit(f"no analysis of runs/{name}{'' if pooled else ' (--no-pool-replicates)'} given")
    return CAMPAIGNS[key]


# --- cells -------------------------------------------------------------


def pm(value, err):
    return typeset(fmt(value, err))


def size(s):
    """`<s>` ± its error across fills."""
    return pm(s["mean_size"], s["mean_size_error"])


def flow(s, err=True):
    return pm(s["flow_rate_per_s"], s["flow_rate_per_s_error"] if err else None)


def energy(s, err=True):
    return pm(s["kinetic_energy_mm2_s2"], s["kinetic_energy_mm2_s2_error"] if err else None)


def plain(x, digits=None):
    """A number without an error: 4 significant digits, or `digits` decimals."""
    if x is None:
        return "–"
    return typeset(f"{x:.{digits}f}" if digits is not None else f"{x:.4g}")


def share(s):
    """What the walls carry of the settled fill: 1 − bottom / weight."""
    return f"{100 * (1 - s['bottom_pressure'] / s['weight_per_width']):.1f} %".replace("-", "−")


def change(r):
    """A comparison of sensitivity.csv: `+85.9 % (+7.3)`, or for a slope or
    an exponent its difference, `−0.02 ± 0.09 (−0.2)`; bold beyond 3σ."""
    z = num(r["z"])
    if r["quantity"] in _table.DIFFERENCES:
        diff = fmt(num(r["difference"]), num(r["difference_err"]))
        text = f"{signed(num(r['difference']), 0)[0]}{diff.lstrip('-')} ({signed(z, 1)})"
    else:
        text = f"{signed(100 * num(r['relative_change']), 1)} % ({signed(z, 1)})"
    return f"**{text}**" if r["verdict"] == "moves" else text


def value(r):
    return pm(num(r["value"]), num(r["err"]))


def base(r):
    return pm(num(r["baseline_value"]), num(r["baseline_err"]))


def table(head, rows):
    print("| " + " | ".join(head) + " |")
    print("|---" * len(head) + "|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


# --- gravity.md --------------------------------------------------------

GRAVITY = "sensitivity-gravity"
POOL_G = "series/baseline/D3_G{g} + series/replicate=2/D3_G{g}"


def limit_seeds():
    """The `limit` rule's three fills at Γ = 0.1, beside the pooled baseline."""
    rows = [
        ("2027 (the screening)", c("sensitivity-screening").s("series/contact.sliding_spring=limit/D3_G0.1")),
        ("2031 (the gravity campaign)", c(GRAVITY).s("series/contact.sliding_spring=limit/D3_G0.1")),
        ("2033 (`runs/sensitivity-gravity-limit`)", c("sensitivity-gravity-limit").s("series/D3_G0.1")),
        ("the baseline, pooled", c(GRAVITY).s(POOL_G.format(g="0.1"))),
    ]
    table(
        ["seed", "avalanches", "`<s>`", "Q (1/s)", "E_k (mm²/s²)"],
        [[label, str(s["n"]), size(s), flow(s), energy(s)] for label, s in rows],
    )


def variant_of(path):
    parts = path.split("/")
    return "baseline" if len(parts) != 3 or parts[1] == "replicate=1" else parts[1]


def stored_energy():
    """Per series at Γ = 10 (and the baseline at 0.1): its softness, the
    elastic energy a column of 35 rows stores, N h²/(2 kappa) summed over
    h (about N 35²/3 / (2 kappa), m Γg d), and the rise of E_k / Γ from
    Γ = 0.1 to 10 of the same variant."""
    rows = [
        (GRAVITY, "baseline, `Gamma = 0.1`", POOL_G.format(g="0.1"), None),
        (GRAVITY, "`\"weight_stiffness\"`, both", "series/contact.scaling=weight_stiffness/D3_G{g}", True),
        ("sensitivity-gravity-d35", "`\"weight_stiffness\"` at `D = 3.5`, both", "series/contact.scaling=weight_stiffness/D3.5_G{g}", True),
        (GRAVITY, "baseline (two seeds), `Gamma = 10`", POOL_G, True),
        (GRAVITY, "`\"weight_damping\"`, `Gamma = 10`, over-damped", "series/contact.scaling=weight_damping/D3_G{g}", True),
        ("sensitivity-gravity-d35", "`\"weight_damping\"` at `D = 3.5`, `Gamma = 10`, over-damped", "series/contact.scaling=weight_damping/D3.5_G{g}", True),
        (GRAVITY, "reduced-mass damping, `Gamma = 10`, `e = 0.33`", "series/contact.damping=reduced_mass/D3_G{g}", True),
        ("sensitivity-gravity-d35", "baseline at `D = 3.5`, `Gamma = 10`", "series/baseline/D3.5_G{g}", True),
    ]
    out = []
    for camp, label, path, excess in rows:
        k = c(camp)
        s = k.s(path.format(g="10") if excess else path)
        kappa = s["softness"]
        stored = 630 * 35**2 / 3 / (2 * kappa)
        cell = "–"
        if excess:
            lo = k.s(path.format(g="0.1"))
            per = lambda x: x["kinetic_energy_mm2_s2"] / (ENERGY_MM2_S2 * x["gravity"])
            cell = f"{per(s) - per(lo):.1f}" + (" (at `Gamma = 10`)" if "both" in label else "")
        out.append([f"{kappa:.0e}".replace("e+0", "e"), label, f"{stored:.2g}", cell])
    table(["`kappa`", "where", "stored energy (m Γg d, estimate)", "excess `E_k / Gamma` over `Gamma = 0.1`"], out)


def hours(seconds):
    return f"{seconds / 3600:.1f} h"


def span(values):
    lo, hi = min(values) / 3600, max(values) / 3600
    return f"{lo:.1f}–{hi:.1f} h"


def cost():
    """Wall time per series (summary.json's `wall_seconds`), by kind."""
    g, d35, lim = c(GRAVITY), c("sensitivity-gravity-d35"), c("sensitivity-gravity-limit")
    own = lambda k: {p: s for p, s in k.series.items() if " + " not in p}
    gs, ds = own(g), own(d35)
    step = lambda p: "steps_per_contact" in p

    def pick(series, gravity, stepped):
        return [s["wall_seconds"] for p, s in series.items() if s["gravity"] == gravity and step(p) == stepped]

    rows = [
        ["`Gamma = 0.1`", span(pick(gs, 0.1, False))],
        ["`Gamma = 10` (step `t_c / 568`)", span(pick(gs, 10, False))],
        ["either, step `t_c / 100`", span(pick(gs, 0.1, True) + pick(gs, 10, True))],
        ["`D = 3.5`, `Gamma = 0.1`", span(pick(ds, 0.1, False))],
        ["`D = 3.5`, `Gamma = 10`", span(pick(ds, 10, False))],
        [f"the campaign at `D = 3` (the {len(gs)} series that ran)", hours(sum(s["wall_seconds"] for s in gs.values()))],
        [f"the campaign at `D = 3.5` ({len(ds)} series)", hours(sum(s["wall_seconds"] for s in ds.values()))],
        ["the `limit` rule's third seed", hours(sum(s["wall_seconds"] for s in own(lim).values()))],
    ]
    table(["series", "one core (the finished series, two at a time on 2 cores)"], rows)


# --- sensitivity.md ----------------------------------------------------

SCREEN = "sensitivity-screening"
CONFIRM = "sensitivity-confirmation"
D4 = "height-at-d4"


def sp(variant, g, d=3):
    return f"series/{'baseline' if variant == 'baseline' else variant}/D{d:g}_G{g:g}"


def first_baseline():
    """The screening's first baseline, series by series."""
    k = c(SCREEN)
    rows = []
    for g in (0.1, 3):
        s = k.s(sp("baseline", g))
        rows.append(
            [
                f"D = 3, Γ = {g:g}",
                str(s["n"]),
                size(s),
                flow(s),
                plain(s["outlet_pressure"], 2 if g < 1 else 0),
                plain(s["bottom_pressure"], 2 if g < 1 else 0),
                plain(s["weight_per_width"], 2 if g < 1 else 0),
                f"{s['wall_seconds']:.0f}",
            ]
        )
    table(["series", "avalanches", "`<s>`", "Q", "outlet pressure", "bottom pressure", "N Γ / W", "wall s"], rows)


def first_baseline_fit():
    """The first baseline's fits: its variant's limit_sizes.csv and scalings.csv."""
    here = c(SCREEN).path / "variants" / "replicate=1"
    with open(here / "limit_sizes.csv", newline="") as f:
        lim = next(csv.DictReader(f))
    with open(here / "scalings.csv", newline="") as f:
        sc = {r["relation"]: r for r in csv.DictReader(f)}
    q, e = sc["Q vs Gamma"], sc["E_k vs Gamma"]
    table(
        ["fit of the first baseline", "value"],
        [
            ["`<s0>`", pm(num(lim["s0_used"]), num(lim["s0_used_err"]))],
            ["slope of `ln <s>` against Γ^0.5", pm(num(lim["b"]), num(lim["b_err"]))],
            ["Q against Γ", f"Γ^({fmt(num(q['exponent']), num(q['exponent_err']))})"],
            ["E_k against Γ", f"Γ^({fmt(num(e['exponent']), num(e['exponent_err']))})"],
        ],
    )


def outlet_spread():
    """The settled fill's outlet pressure across the screening's variants of
    the contact law and the protocol (the same silo as the baseline's)."""
    k = c(SCREEN)
    rows = []
    for g in (0.1, 3):
        own = [(v, k.s(sp(v, g))["outlet_pressure"]) for v in CONTACT_AND_PROTOCOL]
        lo, hi = min(own, key=lambda x: x[1]), max(own, key=lambda x: x[1])
        mean = sum(x for _, x in own) / len(own)
        rows.append(
            [
                f"{g:g}",
                f"{lo[1]:.3g} (`{lo[0]}`)",
                f"{hi[1]:.3g} (`{hi[0]}`)",
                f"{mean:.3g}",
                f"{k.s(sp('baseline', g))['outlet_pressure']:.3g}",
            ]
        )
    table(["Γ", "lowest across the variants' fills", "highest", "mean", "baseline"], rows)


def versus(camp, variant, points, first="variant"):
    """Rows of quantities at points: the variant, the baseline, the change."""
    rows = []
    for q, d, g in points:
        r = camp.cmp(variant, q, d, g)
        at = ", ".join(x for x in (f"D = {d:g}" if d is not None else "", f"Γ = {g:g}" if g is not None else "") if x)
        name = f"`{q}`" if q.startswith("<") else q
        rows.append([name + (f", {at}" if at else ""), value(r), base(r), change(r)])
    return rows


def confirmation(variant, head, outlets=(3, 3.5)):
    k = c(CONFIRM)
    points = []
    for d in outlets:
        gs = (0.1, 3) if d == 3 else (3,)
        points += [("<s>", d, g) for g in gs]
        if d == 3:
            points += [("slope", 3, None), ("<s0>", 3, None)]
        points += [("Q", d, g) for g in gs] + [("E_k", d, g) for g in gs]
    if len(outlets) > 1:
        points += [("Q exponent", None, 3), ("E_k exponent", None, 3)]
    table(["", head, "baseline", "change (z)"], versus(k, variant, points))


def short_pile():
    confirmation("silo.grains=315", "N = 315", outlets=(3,))


def short_pile_d35():
    confirmation("silo.grains=315", "N = 315", outlets=(3.5,))


def wide_confirmation():
    confirmation("silo.grains=1050,silo.width=30.0", "W = 30")


def centres_confirmation():
    confirmation("silo.outlet_convention=centres", "centres")


def frictional_short():
    k = c(SCREEN)
    rows = []
    for g in (0.1, 3):
        smooth = k.s(sp("silo.grains=315", g))
        rough = k.s(sp("silo.grains=315,silo.wall_friction=0.5", g))
        r = k.cmp("silo.grains=315,silo.wall_friction=0.5", "<s>", 3, g)
        rows.append([f"{g:g}", size(smooth), size(rough), change(r), share(rough)])
    table(["Γ", "`<s>`, N = 315, smooth", "N = 315, μ_wall = 0.5", "against the pool", "walls carry (settled fill)"], rows)


def frictional_full():
    k = c(SCREEN)
    rows = []
    for g in (0.1, 3):
        s = k.s(sp("silo.wall_friction=0.5", g))
        r = k.cmp("silo.wall_friction=0.5", "<s>", 3, g)
        rows.append([f"{g:g}", size(s), change(r), flow(s, False), plain(s["kinetic_energy_mm2_s2"], 0), share(s)])
    table(["Γ", "`<s>`, μ_wall = 0.5", "against the pool", "Q", "E_k", "walls carry (fill)"], rows)


def twice_height(g):
    """Twice the height against the first baseline (the unpooled analysis)."""
    k, first = c(SCREEN, pooled=False), c(SCREEN)
    v = "silo.grains=1260"
    rows = versus(k, v, [("<s>", 3, g), ("Q", 3, g), ("E_k", 3, g)])
    tall, low = first.s(sp(v, g)), first.s(sp("baseline", g))
    pile = lambda s: s["pile_energy_mm2_s2"]
    rows.append(["the pile's own E_k", plain(pile(tall), 0), plain(pile(low), 0), f"{signed(100 * (pile(tall) / pile(low) - 1), 0)} %"])
    per = lambda s: s["outlet_pressure"] / s["gravity"]
    rows.append(["outlet pressure / Γ (m Γg / d)", plain(per(tall), 0), plain(per(low), 0), f"{signed(100 * (per(tall) / per(low) - 1), 0)} %"])
    if g == 3:
        rows += versus(k, v, [("slope", 3, None), ("<s0>", 3, None)])
    rows.append(
        [
            "bottom pressure / weight per width",
            f"{plain(tall['bottom_pressure'], 2 if g < 1 else 1)} / {plain(tall['weight_per_width'], 1)}",
            f"{plain(low['bottom_pressure'], 2 if g < 1 else 1)} / {plain(low['weight_per_width'], 1)}",
            "",
        ]
    )
    table([f"Γ = {g:g}", "N = 1260", "baseline (N = 630)", "change (z)"], rows)


def twice_height_low():
    twice_height(0.1)


def twice_height_high():
    twice_height(3)


def along_height():
    k = c(SCREEN)
    rows = []
    for walls, variants in (
        ("smooth", ("silo.grains=315", "baseline", "silo.grains=1260")),
        ("μ_wall = 0.5", ("silo.grains=315,silo.wall_friction=0.5", "silo.wall_friction=0.5", "silo.grains=1260,silo.wall_friction=0.5")),
    ):
        rows.append([walls] + [", ".join(size(k.s(sp(v, g))) for v in variants) for g in (0.1, 3)])
    table(["walls", "Γ = 0.1", "Γ = 3"], rows)


def rest_height():
    """The pile's rest after an avalanche's last passage at Γ = 3, up to the
    clog's detection (`series.csv`'s `rest_tau`, the clog window included)."""
    k = c(SCREEN)
    rows = []
    for walls, variants in (
        ("smooth", ("silo.grains=315", "baseline", "silo.grains=1260")),
        ("μ_wall = 0.5", ("silo.grains=315,silo.wall_friction=0.5", "silo.wall_friction=0.5", "silo.grains=1260,silo.wall_friction=0.5")),
    ):
        rows.append([walls] + [pm(k.s(sp(v, 3))["rest_tau"], k.s(sp(v, 3))["rest_tau_error"]) for v in variants])
    table(["walls", "15 d", "30 d", "60 d"], rows)


def rest_gravity():
    """The rest after the last passage, the tall pile against the baseline
    (its first seed) at both gravities."""
    k = c(SCREEN)
    rows = []
    for g in (0.1, 3):
        cells = [k.s(sp(v, g)) for v in ("baseline", "silo.grains=1260", "silo.grains=1260,silo.wall_friction=0.5")]
        rows.append([f"{g:g}"] + [pm(s["rest_tau"], s["rest_tau_error"]) for s in cells])
    table(["Γ", "baseline, smooth", "60 d, smooth", "60 d, μ_wall = 0.5"], rows)


def sci(x):
    """`5.5e-6`: two significant digits, the exponent unpadded."""
    mantissa, exp = f"{x:.1e}".split("e")
    return f"{mantissa}e{int(exp)}"


def opening_threshold():
    """The clog threshold under `rest_energy = "opening"` against the
    default, `1e-6 N Γ` (`series.csv`'s `clog_threshold`)."""
    k = c(SCREEN)
    rows = []
    for g in (0.1, 3):
        opening = k.s(sp("protocol.rest_energy=opening", g))["clog_threshold"]
        default = k.s(sp("baseline", g))["clog_threshold"]
        rows.append([f"{g:g}", sci(opening), sci(default), f"{default / opening:.3g}"])
    table(["Γ", '`"opening"` (m g d)', "`1e-6 N Γ` (m g d)", "ratio"], rows)


def height_d4():
    k = c(D4)
    rows = []
    for label, v in (
        ("15 d, smooth", "silo.grains=315"),
        ("baseline (30 d, smooth)", "baseline"),
        ("60 d, smooth", "silo.grains=1260"),
        ("30 d, μ_wall = 0.5", "silo.wall_friction=0.5"),
        ("60 d, μ_wall = 0.5", "silo.grains=1260,silo.wall_friction=0.5"),
    ):
        s = k.s(sp(v, 3, 4))
        rows.append(
            [
                label,
                size(s),
                flow(s, v == "baseline"),
                f"{s['kinetic_energy_mm2_s2']:.2e}".replace("e+0", "e"),
                f"{s['outlet_pressure']:.0f}",
                f"{s['wall_seconds']:.0f}",
            ]
        )
    table(["D = 4, Γ = 3", "`<s>`", "Q", "E_k", "outlet pressure", "wall s"], rows)


def wide_screening():
    """The wide silo in the screening: against the first baseline and the pool."""
    k, pool = c(SCREEN, pooled=False), c(SCREEN)
    v = "silo.grains=1050,silo.width=30.0"
    points = [("<s>", 3, 0.1), ("<s>", 3, 3), ("slope", 3, None), ("Q", 3, 0.1), ("Q", 3, 3), ("E_k", 3, 0.1), ("E_k", 3, 3)]
    rows = versus(k, v, points)
    for row, (q, d, g) in zip(rows, points):
        row.append(change(pool.cmp(v, q, d, g)))
    wide = [pool.s(sp(v, g)) for g in (0.1, 3)]
    rows.append(
        [
            "bottom / weight per width",
            ", ".join(f"{plain(s['bottom_pressure'], 2 if s['gravity'] < 1 else 1)} / {plain(s['weight_per_width'], 1)}" for s in wide),
            "",
            "",
            "",
        ]
    )
    table(["D = 3", "W = 30", "baseline (W = 18)", "change (z)", "against the pool"], rows)


def centres_screening():
    k = c(SCREEN, pooled=False)
    v = "silo.outlet_convention=centres"
    rows = []
    for g in (0.1, 3):
        s, q, e = (k.cmp(v, x, 3, g) for x in ("<s>", "Q", "E_k"))
        rows.append([f"{g:g}", value(s), base(s), change(s), plain(num(q["value"]), 1), change(q), plain(num(e["value"]), 0), change(e)])
    table(["Γ", "`<s>`, centres", "`<s>`, baseline (gap)", "change (z)", "Q", "change (z)", "E_k", "change (z)"], rows)


def base_spacing():
    first, pool = c(SCREEN, pooled=False), c(SCREEN)
    v = "silo.base_spacing=1.5"
    rows = [
        ["`<s>`"] + [size(pool.s(sp(v, g))) for g in (0.1, 3)],
        ["against the first baseline"] + [change(first.cmp(v, "<s>", 3, g)) for g in (0.1, 3)],
        ["against the pool"] + [change(pool.cmp(v, "<s>", 3, g)) for g in (0.1, 3)],
        ["bottom pressure"] + [plain(pool.s(sp(v, g))["bottom_pressure"], 2 if g < 1 else 1) for g in (0.1, 3)],
    ]
    table(["", "Γ = 0.1", "Γ = 3"], rows)


def reinjection():
    first, pool = c(SCREEN, pooled=False), c(SCREEN)
    v = "silo.reinjection=top"
    rows = []
    for g in (0.1, 3):
        top, low = pool.s(sp(v, g)), pool.s(sp("baseline", g))
        rel = lambda key: f"{signed(100 * (top[key] / low[key] - 1), 0)} %"
        rows.append(
            [
                f"{g:g}",
                size(top),
                change(pool.cmp(v, "<s>", 3, g)),
                plain(top["flow_rate_per_s"], 1),
                change(first.cmp(v, "Q", 3, g)),
                plain(top["kinetic_energy_mm2_s2"], 0),
                change(first.cmp(v, "E_k", 3, g)),
                f"{plain(top['pile_energy_mm2_s2'], 0)} ({rel('pile_energy_mm2_s2')})",
                rel("rotational_energy_mm2_s2"),
            ]
        )
    table(["Γ", "`<s>`, top", "against the pool", "Q", "change (z)", "E_k", "change (z)", "the pile's E_k", "rotational"], rows)


CONTACT_AND_PROTOCOL = [
    "contact.clamp_normal=true",
    "contact.damping=reduced_mass",
    "contact.scaling=weight",
    "contact.sliding_spring=limit",
    "contact.sliding_spring=spring_plus_dashpot",
    "numerics.dt_scale=0.5",
    "protocol.clog_window=40000",
    "protocol.removal=nearest",
    "protocol.removal=random",
    "protocol.rest_energy=opening",
    "protocol.rest_energy_per_grain=1e-8",
]


def pooled_baseline():
    k = c(SCREEN)
    cols = [("<s>", 0.1), ("Q", 0.1), ("<s>", 3), ("Q", 3), ("E_k", 3), ("slope", None)]
    rows = []
    for label, v, bold in (("baseline (`replicate=1`)", "replicate=1", False), ("`replicate=2`", "replicate=2", False), ("pool (200)", "baseline", True)):
        cells = [value(k.cmp(v, q, 3, g)) for q, g in cols]
        rows.append([f"**{x}**" if bold else x for x in [label] + cells])
    spread = []
    for q, g in cols[:-1]:
        xs = [num(k.cmp(v, q, 3, g)["value"]) for v in CONTACT_AND_PROTOCOL]
        digits = 1 if q != "E_k" else 0
        spread.append(f"{plain(min(xs), digits)}–{plain(max(xs), digits)}")
    rows.append([f"{len(CONTACT_AND_PROTOCOL)} variants of the contact law and protocol (range)"] + spread + [""])
    table(["run (100 avalanches each)", "`<s>`, Γ = 0.1", "Q, Γ = 0.1", "`<s>`, Γ = 3", "Q, Γ = 3", "E_k, Γ = 3", "slope"], rows)


def campaign_cost():
    rows = []
    for label, name in (("screening", SCREEN), ("confirmation", CONFIRM), ("height at D = 4", D4)):
        own = [s for p, s in c(name).series.items() if " + " not in p]
        walls = [s["wall_seconds"] for s in own]
        n = sorted({s["n"] for s in own})
        rows.append([label, str(len(own)), ", ".join(map(str, n)), hours(sum(walls)), f"{min(walls):.0f} to {max(walls):.0f} s"])
    table(["campaign", "series", "avalanches a series", "wall time", "per series"], rows)


def series_cost():
    s, k = c(SCREEN), c(CONFIRM)
    wall = lambda camp, v, g, d=3: f"{camp.s(sp(v, g, d))['wall_seconds']:.0f}"
    rows = [
        ["a D = 3 baseline series of 100 avalanches", ", ".join(wall(s, "baseline", g) for g in (0.1, 3))],
        ["the tall smooth pile at Γ = 3 (column ringing)", wall(s, "silo.grains=1260", 3)],
    ]
    for label, v in (
        ("short pile", "silo.grains=315"),
        ("centres", "silo.outlet_convention=centres"),
        ("baseline", "baseline"),
        ("wide silo", "silo.grains=1050,silo.width=30.0"),
    ):
        rows.append([f"confirmation, {label}, D = 3 (Γ = 0.1, 3) and 3.5", ", ".join([wall(k, v, 0.1), wall(k, v, 3), wall(k, v, 3, 3.5)])])
    table(["series", "wall s"], rows)


TABLES = {
    "limit-seeds": limit_seeds,
    "stored-energy": stored_energy,
    "cost": cost,
    "first-baseline": first_baseline,
    "first-baseline-fit": first_baseline_fit,
    "outlet-spread": outlet_spread,
    "short-pile": short_pile,
    "short-pile-d35": short_pile_d35,
    "frictional-short": frictional_short,
    "frictional-full": frictional_full,
    "twice-height-low": twice_height_low,
    "twice-height-high": twice_height_high,
    "along-height": along_height,
    "rest-gravity": rest_gravity,
    "rest-height": rest_height,
    "opening-threshold": opening_threshold,
    "height-d4": height_d4,
    "wide-screening": wide_screening,
    "wide-confirmation": wide_confirmation,
    "centres-screening": centres_screening,
    "centres-confirmation": centres_confirmation,
    "base-spacing": base_spacing,
    "reinjection": reinjection,
    "pooled-baseline": pooled_baseline,
    "campaign-cost": campaign_cost,
    "series-cost": series_cost,
}


def main(args):
    if args == ["--list"]:
        print("\n".join(TABLES))
        return
    if len(args) < 2 or args[0] not in TABLES:
        sys.exit(__doc__)
    for path in args[1:]:
        k = Campaign(path)
        CAMPAIGNS[(k.name, k.pooled)] = k
    TABLES[args[0]]()


if __name__ == "__main__":
    main(sys.argv[1:])

#!/usr/bin/env python3
"""A campaign's cost against its plan: the plan printed before it ran
(`runs/NAME/plan.txt`, the output of `silo sweep --grid studies/NAME.toml
--plan`) beside what each finished series cost (its `summary.json`).

    scripts/plan-check.py runs/NAME

Per finished series: the expected and measured <s>, the planned and
measured grain-steps per avalanche (millions) and their ratio, and the
planned and measured core-seconds per avalanche. Then the totals over the
finished series. Core-seconds are those of a core shared with whatever else
ran; grain-steps are exact. Standard library only.
"""

import json
import os
import sys


def plan_rows(path):
    rows = {}
    with open(path) as f:
        for line in f:
            if not line.startswith("series/"):
                continue
            cells = line.split()
            name = cells[0]
            # The columns from the right: core-h, fills, avalanches, E,
            # core-s, Mgs/aval; <s> is the sixth from the left.
            try:
                rows[name] = {
                    "s": float(cells[5]),
                    "mgs": float(cells[-6]),
                    "core_s": float(cells[-5]),
                }
            except ValueError:
                rows[name] = None  # a pilot: nothing planned
    return rows


def main(campaign):
    plan = plan_rows(os.path.join(campaign, "plan.txt"))
    print("| series | <s> planned | <s> measured | Mgs/avalanche planned | measured | ratio | core-s/avalanche planned | measured |")
    print("|---|---|---|---|---|---|---|---|")
    planned_total = measured_total = 0.0
    for name, p in sorted(plan.items()):
        summary = os.path.join(campaign, name, "summary.json")
        if not os.path.isfile(summary):
            continue
        with open(summary) as f:
            s = json.load(f)
        n = s["avalanches_recorded"]
        mgs = s["grain_steps"] / n / 1e6
        # The series' cost in core-seconds (its wall time where a series
        # written before does not record it).
        core_s = s.get("core_seconds", s["wall_seconds"]) / n
        if p is None:
            print(f"| {name} | pilot | {s['mean_size']:.1f} | – | {mgs:.0f} | – | – | {core_s:.1f} |")
            continue
        planned_total += p["mgs"] * n
        measured_total += mgs * n
        print(
            f"| {name} | {p['s']:.1f} | {s['mean_size']:.1f} | {p['mgs']:.0f} | {mgs:.0f} "
            f"| {p['mgs'] / mgs:.2f} | {p['core_s']:.1f} | {core_s:.1f} |"
        )
    if measured_total > 0:
        print()
        print(
            f"total over the finished series: {planned_total / 1e3:.1f} planned, "
            f"{measured_total / 1e3:.1f} measured (1e9 grain-steps), ratio {planned_total / measured_total:.2f}"
        )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])

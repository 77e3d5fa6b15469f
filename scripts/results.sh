#!/usr/bin/env bash
# The study's results (docs/results.md) regenerated from the series in git:
# `silo analyze runs/paper`, whose tables (runs/paper/analysis/*.csv, *.json,
# *.md) are kept in git; its figures copied into docs/figures/paper/; and
# its tables.md copied into docs/results.md, between the lines
# `<!-- tables.md -->` and `<!-- /tables.md -->`; and the README's plan of
# the study (`<!-- plan -->`, `<!-- plan-1000 -->`), whose cost model is
# fitted to the finished series of runs/ that git holds.
#
#   scripts/results.sh            regenerate the tables and the figures
#   scripts/results.sh --check    regenerate, then fail if a table in git changed
#
# Run it after committing finished series of runs/paper, and commit what it
# changes with them: `cargo test` checks the tables against the series.
set -euo pipefail
cd "$(dirname "$0")/.."

check=false
case "${1:-}" in
--check) check=true ;;
"") ;;
*)
    sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
    ;;
esac

cargo build --release --bin silo --quiet
target/release/silo analyze runs/paper
mkdir -p docs/figures/paper
rm -f docs/figures/paper/fig*.svg docs/figures/paper/fig*.png
cp runs/paper/analysis/fig*.svg runs/paper/analysis/fig*.png docs/figures/paper/
status=$(target/release/silo sweep status runs/paper)
# The plan is fitted to the finished series git holds (staged ones
# included), as a clean clone has them: not to series run here and left
# out of git, such as `silo run`'s default one.
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/studies"
cp studies/paper.toml "$scratch/studies/"
git ls-files -z -- runs | grep -z '/summary\.json$' | while IFS= read -r -d '' f; do
    d=$(dirname "$f")
    mkdir -p "$scratch/$d"
    cp "$d/summary.json" "$d/config.toml" "$scratch/$d/"
done
silo="$PWD/target/release/silo"
targets=(--target-error 0.1 --target-error 4.5:0.15 --target-error 5:0.25)
plan=$(cd "$scratch" && "$silo" sweep --grid studies/paper.toml --plan --jobs 2 "${targets[@]}" 2> /dev/null)
plan1000=$(cd "$scratch" && "$silo" sweep --grid studies/paper.toml --avalanches 1000 --plan --jobs 64 2> /dev/null)
STATUS="$status" PLAN="$plan" PLAN1000="$plan1000" python3 -c '
import os, re
doc = open("docs/results.md").read()

def put(doc, name, text):
    start, end = f"<!-- {name} -->\n", f"<!-- /{name} -->"
    i, j = doc.index(start) + len(start), doc.index(end)
    return doc[:i] + text + doc[j:]

total, done = re.search(r"(\d+) series: (\d+) done", os.environ["STATUS"]).groups()
if done == total:
    status = f"**Status: the campaign is finished: {done} of {total} points.**\n"
else:
    status = (
        f"**Status: {done} of {total} points finished; the campaign goes on.** The tables\n"
        "below hold the finished points. It continues from any clone with one\n"
        "command, `scripts/campaign.sh start paper` ([Reproduce](#reproduce)).\n"
    )
failed = [l.strip() for l in os.environ["STATUS"].splitlines() if " FAILED" in l]
if failed:
    status += "\nThe points that failed, with their reasons (`silo sweep status runs/paper`):\n\n```\n"
    status += "\n".join(failed) + "\n```\n"
doc = put(doc, "status", status)
doc = put(doc, "tables.md", "\n" + open("runs/paper/analysis/tables.md").read() + "\n")
open("docs/results.md", "w").write(doc)

# The README: an excerpt of the study'"'"'s plan, and its cost at 1000 avalanches.
plan = os.environ["PLAN"].splitlines()
rows = [l for l in plan if l.startswith("series/")]
keep = [plan[0]] + [l for l in rows if l.startswith("series/D3_")]
keep += [l for l in rows if l.split()[0] in ("series/D5_G0.01", "series/D5_G1")]
keep += ["..."] + [l for l in plan if l.strip() and not l.startswith("series")]
readme = open("README.md").read()
readme = put(readme, "plan", "```\n" + "\n".join(keep) + "\n```\n")
plan1000 = os.environ["PLAN1000"].splitlines()
hours = {l.split()[0]: float(l.split()[-1]) for l in plan1000 if l.startswith("series/")}
total = float(re.search(r"total: \d+ series, ([\d.]+) core-hours", os.environ["PLAN1000"]).group(1))
a, b = hours["series/D5_G0.001"], hours["series/D5_G0.01"]
readme = put(readme, "plan-1000", (
    f"The plan gives {total:.0f} core-hours (fitted to the series in `runs/`). Two\n"
    f"points are {100 * (a + b) / total:.0f} % of it: `D = 5` at `Gamma = 1e-3` ({a:.0f} core-hours)\n"
    f"and at `1e-2` ({b:.0f}). With one core a fill, the first task needs {a / 4:.0f} hours.\n"
))
open("README.md", "w").write(readme)
'

if $check; then
    git diff --exit-code --stat -- runs/paper/analysis docs/results.md README.md
fi

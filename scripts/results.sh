#!/usr/bin/env bash
# The study's results (docs/results.md) regenerated from the series in git:
# `silo analyze runs/paper`, whose tables (runs/paper/analysis/*.csv, *.json,
# *.md) are kept in git; its figures copied into docs/figures/paper/; and
# its tables.md copied into docs/results.md, between the lines
# `<!-- tables.md -->` and `<!-- /tables.md -->`.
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
STATUS="$status" python3 -c '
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
'

if $check; then
    git diff --exit-code --stat -- runs/paper/analysis docs/results.md
fi

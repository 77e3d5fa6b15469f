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
python3 -c '
doc = open("docs/results.md").read()
tables = open("runs/paper/analysis/tables.md").read()
start, end = "<!-- tables.md -->\n", "<!-- /tables.md -->"
i, j = doc.index(start) + len(start), doc.index(end)
open("docs/results.md", "w").write(doc[:i] + "\n" + tables + "\n" + doc[j:])
'

if $check; then
    git diff --exit-code --stat -- runs/paper/analysis docs/results.md
fi

#!/usr/bin/env bash
# A study's campaign (studies/NAME.toml into runs/NAME) run in the
# background on the machine's cores, resumable from any stop: the finished
# series and, at a stop, the .partial checkpoints are in git.
#
#   scripts/campaign.sh start NAME [SWEEP FLAGS...]   start or resume runs/NAME
#   scripts/campaign.sh stop NAME                     SIGINT its sweep and wait until
#                                                     each running series has checkpointed
#   scripts/campaign.sh status NAME                   where it stands
#   scripts/campaign.sh record NAME [--partial]       commit the series finished since
#                                                     the last commit, with what
#                                                     scripts/results.sh regenerates;
#                                                     --partial commits the checkpoints
#                                                     of the others too (safe while it
#                                                     runs: a checkpoint is written
#                                                     whole and holds its avalanches,
#                                                     and a resume mends the logs to it)
#
# The sweep runs a copy of the release binary, runs/bin/silo, so that a
# rebuild never changes the program under a running campaign; it is made
# once from the checkout (runs/bin/COMMIT says from which commit). The
# sweep is niced: builds and benchmarks keep the machine's priority.
# JOBS (default 2) sets the number of series run at once. Log: runs/NAME.log.
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/campaign-binary.sh

usage() {
    sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
}

# `record NAME PARTIAL`: stage and commit the finished series of
# runs/NAME not yet in git (and the .partial checkpoints they replace),
# with what scripts/results.sh regenerates (the study's results, and the
# README's plan, whose cost model any finished series moves); with
# PARTIAL, the checkpoints of the unfinished series. Refuses to mix in
# anything else: the index must be clean, and the files results.sh writes
# unedited.
record() {
    local name="$1" partial="$2" series="runs/$1/series"
    [[ -d "$series" ]] || { echo "no series in $series" >&2; exit 1; }
    if git check-ignore -q "$series/probe"; then
        echo "runs/$name is ignored by .gitignore: add !/runs/$name/ there to keep its series in git" >&2
        exit 1
    fi
    if ! git diff --cached --quiet; then
        echo "the index holds staged changes: commit or unstage them first" >&2
        exit 1
    fi
    local regenerated=(README.md docs/results.md docs/figures/paper runs/paper/analysis)
    if ! git diff --quiet -- "${regenerated[@]}"; then
        echo "uncommitted edits in ${regenerated[*]}: commit them first (scripts/results.sh rewrites these files)" >&2
        exit 1
    fi
    local finished=() d
    while IFS= read -r d; do
        d="${d%/summary.json}"
        [[ -n "$(git status --porcelain -- "$d")" ]] || continue
        git add -- "$d"
        git rm -r -q --cached --ignore-unmatch -- "$d.partial"
        finished+=("${d#"$series"/}")
    done < <(find "$series" -name summary.json -not -path '*.partial/*' | sort)
    if [[ ${#finished[@]} -gt 0 ]]; then
        scripts/results.sh
        git add -- "${regenerated[@]}"
    fi
    local kept=0
    if $partial; then
        while IFS= read -r d; do
            [[ -n "$(git status --porcelain --ignored -- "$d")" ]] || continue
            # Not the temporary file of a checkpoint being written (a
            # running series renames it over the checkpoint).
            find "$d" -type f ! -name '*.tmp' -print0 | xargs -0 git add -f --
            kept=$((kept + 1))
        done < <(find "$series" -type d -name '*.partial' -prune | sort)
    fi
    if git diff --cached --quiet; then
        echo "nothing to record in runs/$name"
        return 0
    fi
    local message="runs/$name:"
    if [[ ${#finished[@]} -gt 0 ]]; then
        message+=" $(printf '%s, ' "${finished[@]}" | sed 's/, $//') finished"
        message+="; results regenerated"
        [[ $kept -gt 0 ]] && message+=";"
    fi
    [[ $kept -gt 0 ]] && message+=" the checkpoints of $kept unfinished series"
    git commit -q -m "$message"
    echo "committed: $message"
}

[[ $# -ge 2 ]] || usage
action="$1"
name="$2"
shift 2
grid="studies/$name.toml"
[[ -f "$grid" ]] || { echo "no study $grid" >&2; exit 2; }
pattern="silo sweep --grid $grid --out runs/$name "

case "$action" in
start)
    if pgrep -f "$pattern" > /dev/null; then
        echo "runs/$name is already running" >&2
        exit 1
    fi
    binary
    setsid nohup nice -n 19 "$BIN" sweep --grid "$grid" --out "runs/$name" \
        --jobs "$JOBS" --quiet "$@" >> "runs/$name.log" 2>&1 < /dev/null &
    lowest_priority $!
    echo "started runs/$name (log: runs/$name.log)"
    ;;
stop)
    if ! pkill -INT -f "$pattern"; then
        echo "runs/$name is not running"
        exit 0
    fi
    # Each running series writes its checkpoint, then the sweep exits.
    for _ in $(seq 600); do
        pgrep -f "$pattern" > /dev/null || {
            echo "stopped runs/$name; its unfinished series are in runs/$name/series/*.partial"
            exit 0
        }
        sleep 1
    done
    echo "runs/$name still runs 10 minutes after SIGINT: see runs/$name.log" >&2
    exit 1
    ;;
record)
    partial=false
    case "${1:-}" in
    --partial) partial=true ;;
    "") ;;
    *) usage ;;
    esac
    record "$name" "$partial"
    ;;
status)
    # Status reads files only: the checkout's build, whose line "left"
    # may be newer than the campaign binary's.
    cargo build --release --bin silo --quiet
    target/release/silo sweep status "runs/$name"
    ;;
*)
    usage
    ;;
esac

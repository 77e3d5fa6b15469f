#!/usr/bin/env bash
# A study's campaign (studies/NAME.toml into runs/NAME) run in the
# background on the machine's cores, resumable from any stop: the finished
# series and, at a stop, the .partial checkpoints are in git.
#
#   scripts/campaign.sh start NAME [SWEEP FLAGS...]   start or resume runs/NAME
#   scripts/campaign.sh stop NAME                     SIGINT its sweep (each running
#                                                     series checkpoints and stops)
#   scripts/campaign.sh status NAME                   where it stands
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
    sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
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
    pkill -INT -f "$pattern" || echo "runs/$name is not running"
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

#!/usr/bin/env bash
# The sensitivity campaign of docs/sensitivity.md, run in the background on
# the machine's cores, resumable from any stop (a lost machine included:
# the finished series and the force-added .partial checkpoints are in git).
#
#   scripts/sensitivity-campaign.sh screening      start or resume the screening
#   scripts/sensitivity-campaign.sh confirmation   start or resume the confirmation
#   scripts/sensitivity-campaign.sh gravity        start or resume the gravity channels
#   scripts/sensitivity-campaign.sh gravity-d35    start or resume the gravity baseline at D = 3.5
#   scripts/sensitivity-campaign.sh gravity-limit  start or resume a third seed of the limit rule
#   scripts/sensitivity-campaign.sh stop           SIGINT every sweep (each running
#                                                  series checkpoints and stops)
#   scripts/sensitivity-campaign.sh status         progress of every campaign
#
# The sweeps run a copy of the release binary, runs/bin/silo, so that a
# rebuild never changes the program under a running campaign; it is made
# once from the checkout (runs/bin/COMMIT says from which commit). The
# engine has not changed since the campaign began, so any build regenerates
# its series bit for bit. Logs: runs/sensitivity-*.log. JOBS (default 2)
# sets the number of series run at once.
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/campaign-binary.sh

# Starts `silo sweep` detached and niced (builds and benchmarks keep the
# machine's priority), appending to its log.
start() {
    local name="$1"
    shift
    if pgrep -f "silo sweep --grid studies/sensitivity-$name.toml" > /dev/null; then
        echo "the $name is already running" >&2
        exit 1
    fi
    binary
    setsid nohup nice -n 19 "$BIN" sweep --grid "studies/sensitivity-$name.toml" \
        --out "runs/sensitivity-$name" --jobs "$JOBS" --quiet "$@" \
        >> "runs/sensitivity-$name.log" 2>&1 < /dev/null &
    lowest_priority $!
    echo "started the $name (log: runs/sensitivity-$name.log)"
}

case "${1:-}" in
screening)
    # The pile's height first (twice the height, then the cheap half
    # height, whose lost series complete the curves along the height, then
    # twice the height with frictional walls), then the silo's width, the
    # replicate and the rest in plan order. --start-first changes only the
    # order in which series start, never a result.
    start screening --in-plan-order \
        --start-first silo.grains=1260 \
        --start-first silo.grains=315 --start-first silo.grains=315,silo.wall_friction=0.5 \
        --start-first silo.grains=1260,silo.wall_friction=0.5 \
        --start-first silo.grains=1050,silo.width=30.0 \
        --start-first silo.grains=1050,silo.wall_friction=0.5,silo.width=30.0 \
        --start-first replicate=2
    ;;
confirmation)
    # The series that decide the open question first: the wide silo's and
    # the baseline's at Gamma = 3, where the screening saw +52 %; then the
    # rest of the wide silo (its slope) and the baseline at D = 3; then the
    # baseline at D = 3.5 (some hours, so it starts while the second job
    # runs the cheap short pile and outlet convention, under an hour a
    # series), then plan order.
    start confirmation --in-plan-order \
        --start-first silo.grains=1050,silo.width=30.0/D3_G3 --start-first baseline/D3_G3 \
        --start-first silo.grains=1050,silo.width=30.0 --start-first baseline/D3_G0.1 \
        --start-first baseline/D3.5_G3 \
        --start-first silo.grains=315 --start-first silo.outlet_convention=centres
    ;;
gravity)
    # The baseline first, then the readings of the constants, then the
    # contact-time step at Gamma = 10, the gravity-free control (its slope
    # must be zero), the clog window and the replicate (the baseline's own
    # scatter), then the hints, in plan order.
    start gravity --in-plan-order \
        --start-first numerics.steps_per_contact=100.0 \
        --start-first contact.scaling=weight,numerics.steps_per_contact=100.0 \
        --start-first protocol.clog_window_time=2.0 \
        --start-first replicate=2
    ;;
gravity-d35)
    start gravity-d35 --in-plan-order
    ;;
gravity-limit)
    start gravity-limit
    ;;
stop)
    pkill -INT -f "silo sweep --grid studies/sensitivity-" || echo "no campaign is running"
    ;;
status)
    binary
    for c in screening confirmation gravity gravity-d35 gravity-limit; do
        if [[ -d "runs/sensitivity-$c" ]]; then
            # The counts, then the series under way (running or interrupted).
            "$BIN" sweep status "runs/sensitivity-$c" | awk 'NR == 1 || / running / || /\.partial:/'
        else
            echo "runs/sensitivity-$c: not started"
        fi
    done
    ;;
*)
    sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
    ;;
esac

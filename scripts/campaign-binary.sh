# Sourced by the campaign scripts: the binary a campaign runs, runs/bin/silo,
# a copy of the release build made once from the checkout (runs/bin/COMMIT
# says from which commit), so that a rebuild never changes the program under
# a running campaign. JOBS (default 2) sets the series run at once.
JOBS="${JOBS:-2}"
BIN=runs/bin/silo

binary() {
    if [[ ! -x "$BIN" ]]; then
        cargo build --release --bin silo
        mkdir -p runs/bin
        cp target/release/silo "$BIN"
        git rev-parse --short HEAD > runs/bin/COMMIT
    fi
}

# The sweep just started in the background ($1: its pid) at the machine's
# lowest priority. `nice` alone is not enough: setsid gives the sweep a
# session, hence (with the kernel's autogroup scheduling) a group of its
# own, and a group's share of the cores ignores the nice of its
# processes. The group's own nice is set too, where the kernel has one.
lowest_priority() {
    [[ -w "/proc/$1/autogroup" ]] || return 0
    # Only once the sweep is in its own group: before setsid it shares
    # this shell's, whose nice must not change.
    local mine
    mine="$(cut -d' ' -f1 < "/proc/$$/autogroup")"
    for _ in $(seq 50); do
        local its
        its="$(cut -d' ' -f1 < "/proc/$1/autogroup" 2> /dev/null)" || return 0
        if [[ "$its" != "$mine" ]]; then
            echo 19 > "/proc/$1/autogroup" 2> /dev/null || true
            return 0
        fi
        sleep 0.1
    done
}

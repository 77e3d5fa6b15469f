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

#!/usr/bin/env bash
# The clog-by-clog loads of docs/sensitivity.md ("The walls at the clog"):
# the probe examples/clog_loads.rs on each screening series' own
# configuration (hence its own trajectory), 10 avalanches, two at a time.
# A probe whose CSV is already here is skipped; delete it to redo it.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --example clog_loads
PROBE=target/release/examples/clog_loads
S=runs/sensitivity-screening/series
probe() { # variant gravity
    local name="${1//,/+}_G$2"
    local cfg="$S/$1/D3_G$2/config.toml"
    [[ -f "$cfg" ]] || cfg="$S/$1/D3_G$2.partial/config.toml"
    [[ -s "runs/clog-loads/$name.csv" ]] ||
        "$PROBE" "$cfg" 10 > "runs/clog-loads/$name.csv" 2> "runs/clog-loads/$name.log"
}
(probe silo.wall_friction=0.5 3; probe silo.wall_friction=0.5 0.1; probe silo.grains=315,silo.wall_friction=0.5 3; probe silo.grains=315,silo.wall_friction=0.5 0.1; probe baseline 3) &
(probe silo.grains=1260,silo.wall_friction=0.5 0.1; probe silo.grains=1260,silo.wall_friction=0.5 3; probe silo.grains=1260 3) &
(probe silo.grains=1050,silo.wall_friction=0.5,silo.width=30.0 3; probe silo.grains=1050,silo.wall_friction=0.5,silo.width=30.0 0.1) &
wait

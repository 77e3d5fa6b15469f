#!/usr/bin/env bash
# Where E_k lives (docs/sensitivity.md, "Where the kinetic energy is"): the
# probe examples/energy_split.rs on screening series' own configurations
# (hence their own trajectories), or on the configurations in configs/,
# 20 avalanches past the transient, sampled every 100 steps, with the
# height profile; one probe at a time. A probe whose profile is here
# (written when it finishes) is skipped; delete it to redo that probe.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --example energy_split
PROBE=target/release/examples/energy_split
S=runs/sensitivity-screening/series
run_probe() { # name config [avalanches, default 20]
    [[ -s "runs/energy-split/$1.profile.csv" ]] ||
        "$PROBE" "$2" "${3:-20}" 100 "runs/energy-split/$1.profile.csv" \
            > "runs/energy-split/$1.csv" 2> "runs/energy-split/$1.log"
}
probe() { # variant gravity: the screening series' own configuration
    run_probe "${1//,/+}_G$2" "$S/$1/D3_G$2/config.toml"
}
probe baseline 3
probe silo.grains=1260 3
probe baseline 0.1
probe silo.grains=1260 0.1
# The tall pile with contacts as stiff relative to the weight at Gamma = 3
# as the reference contacts are at Gamma = 1 (its series' configuration
# with contact.scaling = "weight").
run_probe silo.grains=1260+contact.scaling=weight_G3 runs/energy-split/configs/silo.grains=1260+contact.scaling=weight_G3.toml
probe silo.grains=1050,silo.width=30.0 3
probe silo.grains=1050,silo.width=30.0 0.1
probe silo.grains=315 3
# The baseline with contacts as stiff relative to the weight at Gamma = 3
# as at Gamma = 1 (the configuration of the screening's series
# contact.scaling=weight/D3_G3, hence its trajectory).
run_probe contact.scaling=weight_G3 runs/energy-split/configs/contact.scaling=weight_G3.toml
# The limit sliding rule at Gamma = 0.1, two fills (docs/gravity.md): the
# gravity campaign's seed, whose E_k stayed 17 % low for 200 avalanches, and
# the third seed's, 30 avalanches each.
run_probe contact.sliding_spring=limit+seed2031_G0.1 \
    runs/sensitivity-gravity/series/contact.sliding_spring=limit/D3_G0.1/config.toml 30
run_probe contact.sliding_spring=limit+seed2033_G0.1 \
    runs/sensitivity-gravity-limit/series/D3_G0.1/config.toml 30

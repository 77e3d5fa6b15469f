#!/usr/bin/env bash
# The clog-by-clog loads of docs/sensitivity.md ("The walls at the clog"):
# each series' own configuration (hence its trajectory), 10 avalanches.
cd "$(dirname "$0")/../.."
S=runs/sensitivity-screening/series
probe() { # variant gravity
    local name="${1//,/+}_G$2"
    local cfg="$S/$1/D3_G$2/config.toml"
    [[ -f "$cfg" ]] || cfg="$S/$1/D3_G$2.partial/config.toml"
    [[ -s "runs/clog-loads/$name.csv" ]] || runs/bin/clog_loads "$cfg" 10 > "runs/clog-loads/$name.csv" 2> "runs/clog-loads/$name.log"
}
(probe silo.wall_friction=0.5 3; probe silo.wall_friction=0.5 0.1; probe silo.grains=315,silo.wall_friction=0.5 3; probe silo.grains=315,silo.wall_friction=0.5 0.1; probe baseline 3) &
(probe silo.grains=1260,silo.wall_friction=0.5 0.1; probe silo.grains=1260,silo.wall_friction=0.5 3; probe silo.grains=1260 3) &
wait

#!/usr/bin/env bash
# Side by side: LAMMPS (the decks of bench/lammps/) and `silo bench` on the
# same silo (630 grains, D = 5, Gamma = 1, dt = 1e-4), the same number of
# discharge steps, on the machine it runs on, alternating runs; prints both
# throughputs (grain-steps per second, one core) and their ratio.
#   bench/vs-lammps.sh [STEPS] [RUNS]     (defaults 200000, 3)
#   SILO_ISA=portable bench/vs-lammps.sh ...  times silo's portable code
#   (`silo bench --isa`; default auto: the AVX2 twins where the CPU has AVX2)
set -euo pipefail
steps=${1:-200000}
runs=${2:-3}
here=$(cd "$(dirname "$0")/.." && pwd)
decks=${LAMMPS_DECKS:-$here/bench/lammps}
if ! command -v lmp >/dev/null; then
  echo "lmp not found: install Debian's LAMMPS with 'apt-get install -y lammps' (GRANULAR included)" >&2
  exit 1
fi
[ -f "$decks/silo2d_fill.in" ] || { echo "LAMMPS decks not found in $decks (set LAMMPS_DECKS)" >&2; exit 1; }
cargo build --release --quiet --manifest-path "$here/Cargo.toml"
silo=$here/target/release/silo
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$decks"/*.in "$work/"
cd "$work"
# Fill and settle once; every LAMMPS run starts from this restart.
lmp -in silo2d_fill.in -var out settled.restart -log fill.log -screen none
lammps=(); ours=()
for r in $(seq "$runs"); do
  lmp -in silo2d_flow.in -var D 5 -var nflow "$steps" -var halt 0 -var in settled.restart \
      -var out flow.restart -log "flow$r.log" -screen none
  t=$(awk '/^Loop time of/ {print $4}' "flow$r.log" | tail -1)
  lammps+=("$(awk -v s="$steps" -v t="$t" 'BEGIN {printf "%.4e", s * 630 / t}')")
  ours+=("$("$silo" bench --steps "$steps" --isa "${SILO_ISA:-auto}" --series-avalanches 0 --rest-steps 1000 --json \
      | sed -E 's/.*"grain_steps_per_second":([0-9.eE+-]+).*/\1/')")
  echo "run $r: LAMMPS ${lammps[-1]}  silo ${ours[-1]} grain-steps/s" >&2
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
ml=$(median "${lammps[@]}"); ms=$(median "${ours[@]}")
echo "LAMMPS (1 core, median of $runs): $ml grain-steps/s"
echo "silo   (1 core, median of $runs): $ms grain-steps/s"
awk -v a="$ms" -v b="$ml" 'BEGIN {printf "ratio silo/LAMMPS: %.2f\n", a / b}'

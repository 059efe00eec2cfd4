#!/usr/bin/env bash
# Regenerates tsuji_impact.csv: LAMMPS' restitution of the two-sphere impact of tsuji_impact.in
# for each restitution argument of `damping tsuji` (needs `lmp`: apt-get install lammps).
set -euo pipefail
cd "$(dirname "$0")"
{
  echo "# LAMMPS $(lmp -h | sed -n 's/^Large-scale.*- \(.*\)$/\1/p' | head -1): lmp -in tsuji_impact.in -var e E -var dt 1e-5"
  echo "e_set,e_lammps"
  for e in 0.3 0.5 0.7 0.9; do
    lmp -in tsuji_impact.in -var e "$e" -var dt 1e-5 -log none | awk '/^restitution/ {print $2 "," $3}'
  done
} > tsuji_impact.csv
cat tsuji_impact.csv

#!/usr/bin/env bash
# Reproduce the paper's Section V: three variants × SEEDS × STEPS on the two-wheeled robot
# (d_sc = 3, d_ca = 4, d_sc_max = d_ca_max = 5, the paper's SAC hyperparameters), then draw
# Figs. 3-6 with the authors' curves overlaid.  Re-running continues unfinished runs
# (each variant resumes from its newest checkpoint), so STEPS can be raised later.
#
#   examples/paper_section5/run.sh                      # the paper: 15 seeds × 600k steps
#   SEEDS=0-4 STEPS=300000 examples/paper_section5/run.sh
#   VARIANTS='tau_delta_preprocess tau_preprocess' SEEDS=0-2 examples/paper_section5/run.sh
set -euo pipefail
SEEDS=${SEEDS:-0-14}
STEPS=${STEPS:-600000}
OUT=${OUT:-runs/paper_section5}
cd "$(dirname "$0")/../.."

common=(specs/two_wheeled_robot.stl --d-sc 3 --d-ca 4 --d-sc-max 5 --d-ca-max 5
        --seeds "$SEEDS" --steps "$STEPS" --eval-every 10000
        --set threads=1 --set checkpoint_every=25000 --progress log)

variant() {  # name, extra stlc-train flags...
  local name=$1; shift
  mkdir -p "$OUT"
  if [ -f "$OUT/$name/run.json" ]; then
    stlc train --resume "$OUT/$name" --steps "$STEPS" --progress log
  else
    stlc train "${common[@]}" "$@" --out "$OUT/$name"
  fi > "$OUT/$name.log" 2>&1
}

VARIANTS=${VARIANTS:-tau_delta_preprocess tau_delta_nopreprocess tau_preprocess}
for name in $VARIANTS; do
  case $name in
    tau_delta_preprocess)   variant "$name" & ;;
    tau_delta_nopreprocess) variant "$name" --no-preprocess & ;;
    tau_preprocess)         variant "$name" --no-past-actions & ;;
    *) echo "unknown variant $name" >&2; exit 2 ;;
  esac
done
wait
python examples/paper_section5/figures.py "$OUT" --out examples/paper_section5/figures
python examples/paper_section5/table.py "$OUT"

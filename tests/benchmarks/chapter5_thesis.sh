#!/usr/bin/env bash
# Chapter 5 by the thesis' protocol (tensorsyn/sampling/evaluation.py) at the default scale (48 generated
# grasps per object x grasp type): Tables 5.2 / 5.3 (Models 1-3, vMF and NN heads) with SEEDS training
# seeds, the heuristic on the same draws, both test-time offset rules; Table 5.5's variants 2-7 and the
# deterministic placement spin (generation.heuristic.spin=palm, its own generated data) beside them.
# Resumable: a finished run dir (metrics.json) is skipped. Then:
#   python launchers/report.py report=thesis sweep_dir=$(dirname OUT) 'report.chapters=[chapter5]'
# Usage: [SEEDS=0,1,2] [VARIANT_SEEDS=...] [VARIANTS=variant4,...] tests/benchmarks/chapter5_thesis.sh OUT [main|spin|variants|all]
set -euo pipefail
OUT=${1:?usage: chapter5_thesis.sh OUT [main|spin|variants|all]}
PART=${2:-all}
SEEDS=${SEEDS:-0,1,2}
VARIANT_SEEDS=${VARIANT_SEEDS:-$SEEDS}
VARIANTS=${VARIANTS:-variant4,variant5,variant7,variant2,variant3,variant6}   # Table 5.5's claims first
PY=${PY:-.venv/bin/python}
C="generation.execution.nthread=1 progress=false"
run() {  # run <sweep dir> <overrides...>: a multirun, skipping the jobs whose run dir has metrics.json
  local dir=$1; shift
  $PY launchers/sampler.py -m "$@" $C hydra.sweep.dir="$dir"
}
missing() {  # missing <sweep dir> <seed> <prefix...>: the prefixes (e.g. model1_vmf) without <prefix>_seed<k>/metrics.json
  local dir=$1 k=$2 left=(); shift 2
  for p in "$@"; do [ -f "$dir/${p}_seed$k/metrics.json" ] || left+=("${p%_*}"); done
  (IFS=,; echo "${left[*]}")
}
# Seed by seed, so that a cut-short run leaves every method with as many seeds as possible.
main() {
  for k in ${SEEDS//,/ }; do
    m=$(missing "$OUT/n48" "$k" model1_vmf model2_vmf model3_vmf); [ -z "$m" ] || run "$OUT/n48" sampler=$m seed=$k
    m=$(missing "$OUT/n48" "$k" model3_nn); [ -z "$m" ] || run "$OUT/n48" sampler=model3 sampler.rotation_head=nn seed=$k
  done
}
spin() {
  for k in ${SEEDS//,/ }; do
    for h in vmf nn; do
      m=$(missing "$OUT/spin_palm" "$k" model3_$h)
      [ -z "$m" ] || run "$OUT/spin_palm" sampler=model3 sampler.rotation_head=$h generation.heuristic.spin=palm seed=$k
    done
  done
}
variants() {
  for k in ${VARIANT_SEEDS//,/ }; do
    m=$(missing "$OUT/n48" "$k" $(for v in ${VARIANTS//,/ }; do echo ${v}_vmf; done))
    [ -z "$m" ] || run "$OUT/n48" sampler=$m seed=$k 'also_offsets=[]'
  done
}
case $PART in
  main) main ;; spin) spin ;; variants) variants ;;
  all) main; spin; variants ;;
  *) echo "part: main | spin | variants | all, not $PART" >&2; exit 2 ;;
esac

# python launchers/report.py report=hands sweep_dir=outputs/benchmarks/hands
# Writes docs/results/hands.md from the cross-hand benchmark's run dirs (launchers/benchmark.py benchmark=hands):
# dataset yield, reconstruction and smoothness per hand x model (intervals over seeds), the iCub next to
# the thesis' Table 3.2, regrasp success, the force smoke run and the time per hand.
_target_: tensorsyn.hands_report.write_report
out: docs/results/hands.md
smoothness_grids: ${smoothness_grids}   # conf/evaluation/chapter3.yaml

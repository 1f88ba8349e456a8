# Benchmarks: launcher runs over hands and seeds, resumable (a finished step is skipped) and timed
# (tensorsyn/benchmark.py). Then the benchmark's report writes its results page.
#   python launchers/benchmark.py                                   # the cross-hand synergy benchmark
#   python launchers/benchmark.py 'benchmark.axes.hand=[shadow,icub]' 'benchmark.axes.seed=[0]'
#   python launchers/benchmark.py dry_run=true                      # print the calls, run nothing
#   python launchers/report.py report=hands sweep_dir=outputs/benchmarks/hands   # docs/results/hands.md
defaults:
  - benchmark: hands
  - _self_

out_dir: outputs/benchmarks/${hydra:runtime.choices.benchmark}
dry_run: false
hydra:
  run:
    dir: ${out_dir}
  job:
    chdir: false
  output_subdir: null

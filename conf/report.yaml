# python launchers/report.py sweep_dir=outputs/multirun/synergy/<date>              (chapter 3)
# python launchers/report.py report=<regrasp|sampler|tog|...> sweep_dir=<multirun dir>
defaults:
  - report: synergy
  - evaluation: chapter3     # smoothness_grids of the chapter-3 reports
  - _self_

sweep_dir: ???
hydra:
  run:
    dir: ${sweep_dir}/report
  job:
    chdir: false

# python launchers/report.py sweep_dir=outputs/multirun/synergy/<date>              (chapter 3)
# python launchers/report.py report=<regrasp|sampler|tog|...> sweep_dir=<multirun dir>
# python launchers/report.py report=thesis sweep_dir=outputs/thesis   (docs/results/chapter3-5.md)
defaults:
  - report: synergy
  - evaluation: chapter3     # smoothness_grids of the chapter-3 reports
  - hand: shadow             # report=thesis: the hand whose bundled dataset the pages describe
  - _self_

sweep_dir: ???
hydra:
  run:
    dir: ${sweep_dir}/report
  job:
    chdir: false

# python launchers/report.py sweep_dir=outputs/multirun/synergy/<date>
sweep_dir: ???
smoothness_grids: [5, 15, 25]
hydra:
  run:
    dir: ${sweep_dir}/report
  job:
    chdir: false

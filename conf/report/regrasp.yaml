# python launchers/report.py report=regrasp sweep_dir=<regrasp run dir or multirun dir>
_target_: tensorsyn.regrasp.report.write_report
smoothness_grids: ${smoothness_grids}   # conf/evaluation/chapter3.yaml
correlation_grid: 15       # the smoothness grid the correlation plot and the verdict use

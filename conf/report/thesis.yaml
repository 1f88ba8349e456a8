# python launchers/report.py report=thesis sweep_dir=<dir with chapter3/{synergy,regrasp}, chapter4, chapter5>
# Writes docs/results/chapter3.md, chapter4.md, chapter5.md: tables, commands, intervals over seeds,
# the departures from the thesis' protocol and a verdict per claim (tensorsyn/stats.py judge).
_target_: tensorsyn.thesis_report.write_report
out_dir: docs/results
hand: ${hand}                           # the hand whose bundled dataset the pages describe
smoothness_grids: ${smoothness_grids}   # conf/evaluation/chapter3.yaml
chapters: [chapter3, chapter4, chapter5, chapter6]

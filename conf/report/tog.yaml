# Chapter 6 tables (6.1-6.4), training curves (Fig. 6.6 / 6.8) and distances to targets (Fig. 6.7) of one
# multirun dir (tog_tables.md, mean ± std over runs). The results page with intervals over seeds and the
# verdicts (docs/results/chapter6.md): report=thesis sweep_dir=outputs/thesis 'report.chapters=[chapter6]'
_target_: tensorsyn.rl.report.write_report

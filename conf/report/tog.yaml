# Chapter 6 tables (6.1-6.4), training curves (Fig. 6.6 / 6.8) and distances to targets (Fig. 6.7).
_target_: tensorsyn.rl.report.write_report

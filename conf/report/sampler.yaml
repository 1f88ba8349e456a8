# Chapter 5: Tables 5.2 (models), 5.3 (rotation head), 5.5 (conditioning variants) + a bar plot,
# from a launchers/sampler.py multirun; the thesis' numbers are printed beside ours.
_target_: tensorsyn.sampling.report.write_report

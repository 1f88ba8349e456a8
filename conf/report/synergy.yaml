# Chapter 3: smoothness table (Tables 3.1/3.2) and reconstruction error vs latent dim (Figure 3.5).
_target_: tensorsyn.synergy.report.write_report
smoothness_grids: ${smoothness_grids}   # conf/evaluation/chapter3.yaml

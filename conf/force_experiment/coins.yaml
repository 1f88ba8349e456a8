# Thesis 4.3.3 (5), Figure 4.9: a person hands the robot a plastic cup and throws coins into it in
# three additions (the figure's pink, green and red stages), then the robot hands it back; success
# as in the other experiments. A handful of ten 7.5 g coins (a 1-euro coin) per addition, poured in
# over 0.5 s, then 2 s still: the cup grows from 8 g to 233 g (the thesis' heaviest prop: 380 g).
defaults:                # the shared values (base.yaml), where the prop starts and where it goes (start/, ending/)
  - base
  - start: person
  - ending: handover
  - _self_
_target_: tasks.force.ForceExperiment
name: coins
props: [plastic_cup]
grasp_type: tripod
coins: 3
coin_mass: 0.075
durations: {coin: 2.0}

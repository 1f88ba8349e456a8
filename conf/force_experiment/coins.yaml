# Thesis 4.3.3 (5): a person hands the robot a plastic cup, coins make it heavier, then the robot
# hands it back. 25 coins of 20 g, each poured in smoothly over 0.5 s (durations.pour): the cup
# grows from 8 g to 508 g (the thesis' heaviest prop is 380 g).
_target_: tasks.force.ForceExperiment
name: coins
props: [plastic_cup]
grasp_type: tripod
start: person
ending: handover
coins: 25
coin_mass: 0.02
squeeze: 0.015          # m: the latent's pads must close 15 mm below the cup (runner.squeeze: 5 mm); held 0.19-0.21 kg vs 0.17 (seeds 0-1)

# Thesis 4.3.3 (5): a person hands the robot a plastic cup, coins make it heavier in steps up to
# the heaviest prop (mustard bottle, 380 g), then the robot hands it back.
_target_: tasks.force.ForceExperiment
name: coins
props: [plastic_cup]
grasp_type: tripod
start: person
ending: handover
mass_steps: [0.05, 0.12, 0.2, 0.29, 0.38]

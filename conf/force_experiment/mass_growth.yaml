# The mass-growth measurement (issue 15; not a thesis experiment): the coins experiment's cup held
# in the air while 25 coins of 20 g are poured in one by one, each over 0.5 s (durations.pour), from
# 8 g to 508 g, then handed back. Scored by the mass held when the cup first slipped 2 cm
# (results.py mass_table, mass_growth.png), per method.
defaults:                # the shared values (base.yaml), where the prop starts and where it goes (start/, ending/)
  - base
  - start: person
  - ending: handover
  - _self_
_target_: tasks.force.ForceExperiment
name: mass_growth
props: [plastic_cup]
grasp_type: tripod
coins: 25
coin_mass: 0.02
squeeze: 0.015          # m: the latent's pads must close 15 mm below the cup (runner.squeeze: 5 mm): room for the grip 0.5 kg needs

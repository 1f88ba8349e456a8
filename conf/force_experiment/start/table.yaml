# Pick the prop from a support on the table, lift it, carry it to the place point (tasks/force/modes.py).
_target_: tasks.force.modes.TableStart
height: 0.08          # m: the pick support (the fingers clear the table)
lift_height: 0.08     # m

# The person hands the prop over in the air and lets go once the hand holds it (tasks/force/modes.py).
_target_: tasks.force.modes.PersonStart
air_height: 0.25      # m: where the hand takes it

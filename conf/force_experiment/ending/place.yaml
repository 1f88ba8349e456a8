# Set the prop down on a support under the place point (tasks/force/modes.py).
_target_: tasks.force.modes.PlaceEnding
support_height: 0.08  # m; 0: the table
press_depth: 0.015    # m: the recorded descent ends this far below first contact

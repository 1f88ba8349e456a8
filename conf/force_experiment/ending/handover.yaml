# Hold the prop out for the simulated person (conf/force_task/person/), who takes it from below.
_target_: tasks.force.modes.HandoverEnding

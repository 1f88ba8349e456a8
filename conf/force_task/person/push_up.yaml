# The handover partner (tasks/force/person.py): takes the object from below and pushes it up.
_target_: tasks.force.Person
_partial_: true
push: 0.02                # m the person lifts the object while taking it
frequency: 3.0            # Hz of the critically damped spring that holds it
ramp: 0.5                 # s to take over (or give up) the object's weight

# FTS-3 fingertip force sensors (thesis 4.3.1), tasks/force/sensors.py. A partial: the task
# completes it with the compiled model.
_target_: tasks.force.FingertipForceSensors
_partial_: true
tips: null                # fingertips with a sensor; null = every fingertip of the hand config
noise_std: 0.002          # N per axis, Gaussian
frame: contact            # pad | contact: z on the contact normal. The Shadow fingertips are capsules: a prop
                          # touched off the pad centre reads as tangential force in the fixed pad frame

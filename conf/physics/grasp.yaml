# A group shared by datagen, force, graspgen, regrasp, sampler and tog (one option, kept out of their primaries).
# MuJoCo solver settings that can hold a precision grasp (docs/simulation.md: the default
# pyramidal cone with impratio 1 held 0/48 test grasps; elliptic + impratio 10 + Newton held 42/48).
_target_: tensorsyn.physics.PhysicsOptions
timestep: 0.002
cone: elliptic
impratio: 10.0
solver: newton
iterations: 50
noslip_iterations: 0
gravity: [0.0, 0.0, -9.81]

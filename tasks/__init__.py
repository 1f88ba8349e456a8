"""dm-control composer worlds: the hand and prop entities, the arena, the grasp scene, tasks, and
the adapter that turns composer environments into TorchRL environments."""

import tensorsyn  # noqa: F401,E402  first: picks the headless GL backend before mujoco is imported

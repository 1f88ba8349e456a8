"""Simulation pieces that both the library's batched physics checks and the composer tasks in
``tasks/`` need: MJCF scene assembly (arena, hand, prop entities), rollout plumbing and the
operational space controller. Import the submodules directly (``tensorsyn.sim.scene``); this
package imports nothing so that its light modules stay cheap to import."""

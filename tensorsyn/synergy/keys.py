"""TensorDict keys the synergy modules read and write (docs/design.md, "The one interface")."""

from tensorsyn.data.schema import POSTURE

CONDITION = "condition"
SYNERGY_LOC = ("synergy", "loc")
SYNERGY_SCALE = ("synergy", "scale")
SYNERGY_Z = ("synergy", "z")
TRAJECTORY = "trajectory"

__all__ = ["POSTURE", "CONDITION", "SYNERGY_LOC", "SYNERGY_SCALE", "SYNERGY_Z", "TRAJECTORY"]

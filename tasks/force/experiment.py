"""One experiment of thesis 4.3.3 (``conf/force_experiment/*.yaml``): what the hand does with which props."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

from tasks.force.modes import Ending, Start

ROTATIONS = ("none", "grasp_axis", "vertical")


# the phases an experiment's ``durations`` (s) times, all of them given by conf/force_experiment/base.yaml
PHASES = ("close", "lift", "transport", "hold", "place", "handover", "open", "retreat", "backoff", "let_go", "coin", "pour")


@dataclass
class ForceExperiment:
    """One experiment of 4.3.3; durations in seconds, lengths in metres, masses in kg. No defaults: the
    shared values are conf/force_experiment/base.yaml, each experiment's own its file there."""

    name: str
    props: Sequence[str]
    start: Start                         # from a support on the table, or handed over in the air (tasks/force/modes.py)
    ending: Ending                       # set down on the place support, or handed to the person
    grasp_type: str
    prop_grasp_types: dict               # prop -> grasp type where it differs from ``grasp_type``
    rotation: str                        # about the grasp (thumb-finger) axis or the vertical
    rotation_deg: float
    place_offset: Sequence[float]        # from the pick to the place point (a table start carries it there)
    retreat_height: float
    backoff: float                       # m the hand backs away from fingertips still touching the released prop, before the retreat,
    backoff_force: float                 # N: ... when they still push with more than this (net); otherwise straight up
    coins: int                           # start in the air (PersonStart): additions of coins poured in, one per ``coin`` s
    coin_mass: float                     # kg per addition
    squeeze: float | None                # m: the latent's pads must close this far below the prop's width (None: runner.squeeze)
    touch_only_grasp_fingers: bool       # the prop collides with the grasp fingertips only (see ForceTask)
    durations: dict                      # phase -> s, every one of PHASES

    def __post_init__(self) -> None:
        if self.rotation not in ROTATIONS:
            raise ValueError(f"experiment {self.name!r}: rotation={self.rotation!r}, expected one of {ROTATIONS}")
        self.start.check(self)
        if self.squeeze is not None and self.squeeze < 0:
            raise ValueError(f"experiment {self.name!r}: squeeze={self.squeeze} must be >= 0 (or null)")
        if self.coins < 0 or self.coin_mass <= 0:
            raise ValueError(f"experiment {self.name!r}: coins={self.coins} must be >= 0 and coin_mass={self.coin_mass} positive")
        unknown, missing = sorted(set(self.durations) - set(PHASES)), sorted(set(PHASES) - set(self.durations))
        if unknown or missing:
            raise ValueError(f"experiment {self.name!r}: durations {unknown} are not phases, {missing} are missing; "
                             f"expected exactly {list(PHASES)}")
        unknown = sorted(set(self.prop_grasp_types) - set(self.props))
        if unknown:
            raise ValueError(f"experiment {self.name!r}: prop_grasp_types names {unknown}, which are not among its props {list(self.props)}")
        self.props = list(self.props)
        self.prop_grasp_types = dict(self.prop_grasp_types)
        self.place_offset = tuple(self.place_offset)
        self.durations = dict(self.durations)

    def for_prop(self, prop: str) -> "ForceExperiment":
        """This experiment as run on ``prop``: with the prop's own grasp type where it has one."""
        return replace(self, grasp_type=self.prop_grasp_types.get(prop, self.grasp_type))

"""One experiment of thesis 4.3.3 (``conf/force_experiment/*.yaml``): what the hand does with which props."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

from tasks.force.modes import Ending, Start

ROTATIONS = ("none", "grasp_axis", "vertical")


# s per phase; coin: one addition of coins (poured in over `pour`, then still)
DURATIONS = dict(close=5.0, lift=6.0, transport=1.5, hold=0.5, place=2.0, handover=2.5, open=0.5, retreat=0.8, backoff=0.5,
                 let_go=1.0, coin=0.8, pour=0.5)


@dataclass
class ForceExperiment:
    """One experiment of 4.3.3; durations in seconds, lengths in metres, masses in kg."""

    name: str
    props: Sequence[str]
    start: Start                         # from a support on the table, or handed over in the air (tasks/force/modes.py)
    ending: Ending                       # set down on the place support, or handed to the person
    grasp_type: str = "tripod"
    prop_grasp_types: dict = field(default_factory=dict)  # prop -> grasp type where it differs from ``grasp_type``
    rotation: str = "none"               # about the grasp (thumb-finger) axis or the vertical
    rotation_deg: float = 0.0
    place_offset: Sequence[float] = (0.0, 0.15, 0.0)  # from the pick to the place point (a table start carries it there)
    retreat_height: float = 0.08
    backoff: float = 0.02                # m the hand backs away from fingertips still touching the released prop, before the retreat,
    backoff_force: float = 0.05          # N: ... when they still push with more than this (net); otherwise straight up
    coins: int = 0                       # start in the air (PersonStart): additions of coins poured in, one per ``coin`` s
    coin_mass: float = 0.02              # kg per addition
    squeeze: float | None = None         # m: the latent's pads must close this far below the prop's width (None: runner.squeeze);
                                         # a heavier load needs more (the coins: the grip is ~6 mm of aperture per newton)
    touch_only_grasp_fingers: bool = True  # the prop collides with the grasp fingertips only (see ForceTask)
    # close 5 s: the stable loop gain (conf/force.yaml controller.K) closes the free hand at ~2 mm/s,
    # and g_max is ~5-10 mm of aperture from contact; lift: 6 s for 8 cm (1.3 cm/s): at 3.2 cm/s the
    # fingertips slid up the props before the 50 Hz loop built grip (docs/simulation.md)
    durations: dict = field(default_factory=dict)  # phase -> s; entries given replace those of DURATIONS

    def __post_init__(self) -> None:
        if self.rotation not in ROTATIONS:
            raise ValueError(f"experiment {self.name!r}: rotation={self.rotation!r}, expected one of {ROTATIONS}")
        self.start.check(self)
        if self.squeeze is not None and self.squeeze < 0:
            raise ValueError(f"experiment {self.name!r}: squeeze={self.squeeze} must be >= 0 (or null)")
        if self.coins < 0 or self.coin_mass <= 0:
            raise ValueError(f"experiment {self.name!r}: coins={self.coins} must be >= 0 and coin_mass={self.coin_mass} positive")
        unknown = sorted(set(self.durations) - set(DURATIONS))
        if unknown:
            raise ValueError(f"experiment {self.name!r}: durations {unknown} are not phases of {sorted(DURATIONS)}")
        unknown = sorted(set(self.prop_grasp_types) - set(self.props))
        if unknown:
            raise ValueError(f"experiment {self.name!r}: prop_grasp_types names {unknown}, which are not among its props {list(self.props)}")
        self.props = list(self.props)
        self.prop_grasp_types = dict(self.prop_grasp_types)
        self.durations = {**DURATIONS, **self.durations}

    def for_prop(self, prop: str) -> "ForceExperiment":
        """This experiment as run on ``prop``: with the prop's own grasp type where it has one."""
        return replace(self, grasp_type=self.prop_grasp_types.get(prop, self.grasp_type))

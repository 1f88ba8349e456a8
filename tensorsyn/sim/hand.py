"""The configured hand as a composer entity, with a choice of how its mount is held in the world.

The MJCF comes from :func:`tensorsyn.hands.hand_spec_to_mjspec` (the one place that turns a
:class:`HandSpec` into MuJoCo), so the composer worlds, the raw-MuJoCo grasp checks and the torch
kinematics all see the same hand.

Touch: whatever touch sensors the hand's MJCF carries (the Shadow hand's: five fingertip sensors)
are exposed as the ``touch`` observable. Gymnasium's 92-sensor file is not merged: its sensors name
sites that exist only in its ``robot_touch_sensors_92.xml`` hand, not in the hand loaded here.
"""

from __future__ import annotations

from dm_control import composer, mjcf
from dm_control.composer.observation import observable

from tensorsyn.hands import HandSpec, hand_spec_to_mjspec
from tensorsyn.rotations import quat_to_matrix

MOUNTS = ("fixed", "mocap", "slides", "weld")


class HandEntity(composer.Entity):
    """A hand from a :class:`HandSpec`; ``mount`` says how :meth:`attach_to` holds its root body.

    * ``fixed``: rigidly at the attachment pose.
    * ``mocap``: the attachment frame is a mocap body, so a task moves the wrist along waypoints by
      writing ``mocap_pos`` / ``mocap_quat``.
    * ``slides``: three slide joints along the world x, y, z axes with position actuators
      (targets in metres from the attachment pose), for shake tests.
    * ``weld``: a free joint, held by a weld equality to a mocap target body (``mount_target``): the
      task moves the target. Unlike ``mocap`` the hand then has real velocities, so its contacts can
      drag an object by friction (MuJoCo gives a mocap body, and all it carries, zero velocity).
    """

    def _build(self, hand: HandSpec, mount: str = "fixed", name: str | None = None,
               slide_range: float = 0.1, slide_kp: float = 5000.0, slide_damping: float = 300.0):
        if mount not in MOUNTS:
            raise ValueError(f"mount={mount!r}: expected one of {MOUNTS}")
        self._hand, self._mount = hand, mount
        self._slide = dict(range=slide_range, kp=slide_kp, damping=slide_damping)
        xml = hand_spec_to_mjspec(hand).to_xml()
        self._mjcf_root = mjcf.from_xml_string(xml, model_dir=str(hand.mjcf_path.parent))
        self._mjcf_root.model = name or hand.name
        find = self._mjcf_root.find
        self._joints = [find("joint", j) for j in hand.joints]
        self._mount_body = find("body", hand.root_body)
        self._fingertips = [find("site", s) for s in hand.fingertips.values()]
        self._point_geoms = {n: find("geom", p.geom) for n, p in hand.contact_points.items()}
        missing = [n for n, e in zip(hand.joints, self._joints) if e is None]
        missing += [n for n, e in self._point_geoms.items() if e is None]
        missing += [s for s, e in zip(hand.fingertips.values(), self._fingertips) if e is None]
        if missing:
            raise ValueError(f"hand {hand.name!r}: {missing} not found in {hand.mjcf_path}")
        self._actuators = list(self._mjcf_root.find_all("actuator"))
        self._touch_sensors = [s for s in self._mjcf_root.find_all("sensor") if s.tag == "touch"]
        self._mount_joints: list = []
        self._mount_actuators: list = []
        self._mount_target = None

    def _build_observables(self):
        return HandObservables(self)

    def attach_to(self, parent: composer.Entity, pos=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0)):
        """Attach to ``parent`` (normally the arena's worldbody) at pose ``pos, quat``; returns the frame."""
        frame = parent.attach(self)
        frame.pos, frame.quat = list(pos), list(quat)
        if self._mount == "mocap":
            frame.mocap = "true"
        elif self._mount == "weld":
            self._mount_joints.append(frame.add("freejoint", name="mount_free"))
            self._mount_target = parent.mjcf_model.worldbody.add(
                "body", name=f"{self.mjcf_model.model}_mount_target", mocap="true", pos=list(pos), quat=list(quat))
            parent.mjcf_model.equality.add("weld", name=f"{self.mjcf_model.model}_mount_weld",
                                           body1=self._mount_target, body2=frame, solref=[0.005, 1.0])
        elif self._mount == "slides":
            world_axes = quat_to_matrix(quat)  # row i of R = R^T e_i: world axis i in frame coordinates
            actuator = frame.root.actuator
            r = self._slide["range"]
            for axis_name, axis in zip("xyz", world_axes):
                j = frame.add("joint", name=f"mount_{axis_name}", type="slide", axis=axis,
                              range=[-r, r], limited="true", damping=self._slide["damping"])
                self._mount_joints.append(j)
                self._mount_actuators.append(actuator.add(
                    "position", name=f"{self.mjcf_model.model}_mount_{axis_name}", joint=j,
                    kp=self._slide["kp"], ctrlrange=[-r, r], ctrllimited="true"))
        return frame

    @property
    def hand(self) -> HandSpec:
        return self._hand

    @property
    def mount(self) -> str:
        return self._mount

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def joints(self) -> list:
        """Hinge joints in ``hand.joints`` (posture) order."""
        return self._joints

    @property
    def actuators(self) -> list:
        """The hand's own position actuators (not the mount's), in MJCF order."""
        return self._actuators

    @property
    def mount_body(self):
        """The hand's root body (``hand.root_body``): the hand frame when it is the ``frame_body``."""
        return self._mount_body

    @property
    def mount_joints(self) -> list:
        """Slide joints of a ``slides`` mount (in the parent model), else empty."""
        return self._mount_joints

    @property
    def mount_target(self):
        """The mocap body a ``weld`` mount follows, else None."""
        return self._mount_target

    @property
    def mount_actuators(self) -> list:
        return self._mount_actuators

    @property
    def fingertip_sites(self) -> list:
        return self._fingertips

    @property
    def point_geoms(self) -> dict:
        """Contact point name -> the collision geom it lies on."""
        return self._point_geoms

    @property
    def touch_sensors(self) -> list:
        return self._touch_sensors


class HandObservables(composer.Observables):
    """Joint angles (posture order), fingertip positions in the hand mount frame, fingertip touch."""

    @composer.observable
    def joint_positions(self):
        return observable.MJCFFeature("qpos", self._entity.joints)

    @composer.observable
    def fingertip_positions(self):
        def in_mount_frame(physics):
            mount = physics.bind(self._entity.mount_body)
            tips = physics.bind(self._entity.fingertip_sites).xpos
            return (tips - mount.xpos) @ mount.xmat.reshape(3, 3)
        return observable.Generic(in_mount_frame)

    @composer.observable
    def touch(self):
        return observable.MJCFFeature("sensordata", self._entity.touch_sensors)

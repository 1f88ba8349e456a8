"""Turn a URDF hand (e.g. the iCub hand that the ``icub-models`` package ships) into a hand MJCF.

MuJoCo compiles URDF, but a URDF hand is not yet a hand tensorsyn can grasp with: its collision
geometry is the visual STL meshes (poor, slow contacts), it has no actuators, the coupled joints of
a tendon-driven hand are independent, placeholder inertias (the iCub's are 0.01 kg m^2 for 10 g
links) make the fingers sluggish, and its root link is oriented however the CAD was. The conversion:

* keeps the meshes as visual geoms (group 1, no contacts) and fits a collision primitive to each
  link's mesh: a capsule along the principal axis of its vertices, or, for the links named in
  ``boxes`` (palm-like parts, whose meshes' principal axes are oblique), a box aligned with the
  mount frame at the zero posture, bounding the 2nd-98th percentile of the vertices (group 3,
  contype 1, conaffinity 0: they touch objects, not each other, like the Shadow hand's collision
  capsules);
* keeps each link's URDF mass and centre of mass; its inertia is that of its collision primitive
  scaled to the URDF mass;
* adds a ``mount`` body holding the palm such that the fingers point along the mount's +z and the
  palm faces its -y (the Shadow hand's mount frame, so hand poses and palm-down rotations carry
  over); both directions come from ``reference_finger`` (its base joint flexes the tip towards the
  palm);
* couples each joint of ``coupled`` to its driver by an equality constraint (joint = ratio * driver)
  and gives every other joint a position actuator (``kp`` N m/rad, force limit ``force_range`` N m,
  control range = joint range); joints get ``damping`` N m s/rad and ``armature`` kg m^2;
* adds a fingertip site ``S_<tip>tip`` at the far end of each ``tips`` link's capsule.

The result is cached (``$TENSORSYN_CACHE`` or ``~/.cache/tensorsyn``, file name keyed by a hash of
the URDF, its meshes' paths and every parameter), so it is built once per machine at the first
load; nothing is downloaded. Meshes stay where the URDF's package installed them.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import uuid
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping, Sequence

import mujoco
import numpy as np

from tensorsyn.hands.fitting import (BOX_QUANTILES, CAPSULE_RADIUS_QUANTILE, cache_dir, fit_primitive, geom_vertices,
                                     mat_quat, mount_rotation)

CONVERTER_VERSION = 2
_PACKAGE_URI = re.compile(r'filename="package://([^/"]+)/([^"]+)"')


def convert_urdf_hand(urdf: str | Path, *, name: str, mount: str, reference_finger: Mapping[str, str],
                      coupled: Mapping[str, Mapping[str, float]], tips: Mapping[str, str], boxes: Sequence[str],
                      kp: float, force_range: float, damping: float, armature: float) -> str:
    """Path of the converted MJCF (built and cached on first use); see the module docstring.

    ``reference_finger``: ``{joint, tip}``, a flexion joint and the link of that finger's tip.
    ``coupled``: ``{joint: {driver, ratio}}`` as in the hand YAML. ``tips``: ``{fingertip: link}``.
    """
    urdf = Path(urdf)
    if not urdf.is_file():
        raise FileNotFoundError(f"hand {name!r}: URDF {urdf} does not exist")
    text = _resolve_package_uris(urdf)
    params = dict(name=name, mount=mount, reference_finger=dict(reference_finger),
                  coupled={k: dict(v) for k, v in dict(coupled).items()}, tips=dict(tips), boxes=list(boxes),
                  kp=float(kp), force_range=float(force_range), damping=float(damping), armature=float(armature))
    fit = [CAPSULE_RADIUS_QUANTILE, BOX_QUANTILES]
    key = hashlib.sha256(json.dumps([CONVERTER_VERSION, text, params, fit], sort_keys=True).encode()).hexdigest()[:16]
    out = cache_dir() / f"{name}-{key}.xml"
    if out.is_file():
        return str(out)
    xml = _convert(text, **params)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp-{uuid.uuid4().hex}")
    tmp.write_text(xml)
    os.replace(tmp, out)
    return str(out)


def _resolve_package_uris(urdf: Path) -> str:
    """The URDF text with ``package://<pkg>/<rest>`` mesh paths made absolute: ``<pkg>`` is the
    nearest directory of that name above the URDF (the ROS package layout the models install in)."""
    text = urdf.read_text()

    def absolute(match: re.Match) -> str:
        package, rest = match.group(1), match.group(2)
        for parent in urdf.resolve().parents:
            if parent.name == package and (parent / rest).is_file():
                return f'filename="{parent / rest}"'
        raise FileNotFoundError(f"{urdf}: mesh package://{package}/{rest} not found in a directory {package!r} above it")

    return _PACKAGE_URI.sub(absolute, text)


def _compile_urdf(text: str) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
    tag = '<mujoco><compiler strippath="false" fusestatic="false" discardvisual="true" balanceinertia="true"/></mujoco>'
    text = re.sub(r"(<robot\b[^>]*>)", lambda m: m.group(1) + tag, text, count=1)
    spec = mujoco.MjSpec.from_string(text)
    return spec, spec.compile()


def _primitive_inertia(fit: dict, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Principal inertia (solid box / cylinder approximation of the capsule) and its frame."""
    if fit["type"] == "box":
        a, b, c = 2 * fit["size"]
        diag = mass / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    else:
        r, h = fit["size"]
        length = 2 * (h + r)
        diag = mass * np.array([(3 * r * r + length * length) / 12] * 2 + [r * r / 2])
    return diag, fit["rot"]


def _fmt(values) -> str:
    return " ".join(f"{float(x):.6g}" for x in np.ravel(values))


def _mount_rotation(model: mujoco.MjModel, root: int, joint: str, tip: str) -> np.ndarray:
    """Rotation from the root link's frame to the mount frame: fingers -> +z, palm normal -> -y."""
    data = mujoco.MjData(model)
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    t = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, tip)
    if j < 0 or t < 0:
        raise ValueError(f"reference_finger: joint {joint!r} or tip link {tip!r} is not in the URDF")
    mujoco.mj_kinematics(model, data)
    root_rot, root_pos = data.xmat[root].reshape(3, 3), data.xpos[root].copy()
    base, tip0 = data.xanchor[j].copy(), data.xpos[t].copy()
    data.qpos[model.jnt_qposadr[j]] = 0.2
    mujoco.mj_kinematics(model, data)
    # the tip flexes towards the palm: its motion is the outward palm normal's direction
    return mount_rotation(root_rot.T @ (tip0 - base), root_rot.T @ (data.xpos[t] - tip0))


def _convert(text: str, *, name: str, mount: str, reference_finger: dict, coupled: dict, tips: dict,
             boxes: list, kp: float, force_range: float, damping: float, armature: float) -> str:
    spec, model = _compile_urdf(text)
    root = ET.fromstring(spec.to_xml())
    root.set("model", name)
    worldbody = root.find("worldbody")
    links = {b.get("name"): b for b in worldbody.iter("body")}
    for link in list(boxes) + list(tips.values()):
        if link not in links:
            raise ValueError(f"hand {name!r}: link {link!r} (boxes/tips) is not in the URDF")
    top = [b for b in worldbody.findall("body")]
    if len(top) != 1:
        raise ValueError(f"hand {name!r}: the URDF must have one root link, found {[b.get('name') for b in top]}")
    palm = top[0]
    rot = _mount_rotation(model, 1, reference_finger["joint"], reference_finger["tip"])
    zero = mujoco.MjData(model)
    mujoco.mj_kinematics(model, zero)
    fits = {}
    for b in range(1, model.nbody):
        link = model.body(b).name
        body = links[link]
        meshes = [g for g in np.flatnonzero(model.geom_bodyid == b) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
        v = np.concatenate([geom_vertices(model, g) for g in meshes]) if meshes else np.zeros((0, 3))
        if len(v) < 4:
            raise ValueError(f"hand {name!r}: link {link!r} has no collision mesh to fit a primitive to")
        mount_axes = (rot @ zero.xmat[b].reshape(3, 3)).T  # the mount's axes in link coordinates
        fit = fits[link] = fit_primitive(v, mount_axes if link in boxes else None)
        for geom in body.findall("geom"):
            geom.attrib.update(contype="0", conaffinity="0", group="1")
        mass = float(model.body_mass[b])
        diag, frame = _primitive_inertia(fit, mass)
        inertial = body.find("inertial")
        inertial.attrib.clear()
        inertial.attrib.update(pos=_fmt(model.body_ipos[b]), mass=f"{mass:.6g}", diaginertia=_fmt(diag),
                               quat=_fmt(mat_quat(frame)))
        index = list(body).index(inertial) + 1
        for joint in body.findall("joint"):
            joint.attrib.pop("actuatorfrcrange", None)
            joint.attrib.update(damping=f"{damping:g}", armature=f"{armature:g}")
            index = list(body).index(joint) + 1
        geom = ET.Element("geom", name=f"C_{link}", type=fit["type"], size=_fmt(fit["size"]), pos=_fmt(fit["pos"]),
                          quat=_fmt(mat_quat(fit["rot"])), contype="1", conaffinity="0", group="3",
                          condim="4" if link in tips.values() else "3", rgba="0.4 0.5 0.6 0.3")
        body.insert(index, geom)
    for key, link in tips.items():
        fit = fits[link]
        axis = fit["rot"][:, 2] * (fit["size"][1] + fit["size"][0])
        end = max((fit["pos"] + axis, fit["pos"] - axis), key=np.linalg.norm)  # the end away from the joint
        ET.SubElement(links[link], "site", name=f"S_{key}tip", pos=_fmt(end), size="0.003", group="3")
    worldbody.remove(palm)
    mount_body = ET.SubElement(worldbody, "body", name=mount)
    ET.SubElement(mount_body, "inertial", pos="0 0 0", mass="0.01", diaginertia="1e-6 1e-6 1e-6")
    palm.set("quat", _fmt(mat_quat(rot)))
    palm.attrib.pop("pos", None)
    mount_body.append(palm)
    joints = {model.joint(j).name: j for j in range(model.njnt)}
    for joint, c in coupled.items():
        if joint not in joints or c["driver"] not in joints:
            raise ValueError(f"hand {name!r}: coupled joint {joint!r} or its driver {c['driver']!r} is not in the URDF")
    if coupled:
        equality = ET.SubElement(root, "equality")
        for joint, c in coupled.items():
            ET.SubElement(equality, "joint", joint1=joint, joint2=c["driver"], polycoef=f"0 {float(c['ratio']):g} 0 0 0")
    actuator = ET.SubElement(root, "actuator")
    for joint, j in joints.items():
        if joint in coupled:
            continue
        lo, hi = model.jnt_range[j]
        ET.SubElement(actuator, "position", name=f"A_{joint}", joint=joint, kp=f"{kp:g}",
                      ctrlrange=f"{lo:.6g} {hi:.6g}", forcerange=f"{-force_range:g} {force_range:g}")
    ET.indent(root)
    xml = ET.tostring(root, encoding="unicode")
    mujoco.MjModel.from_xml_string(xml)  # fail here, not at the first use, if the result does not compile
    return xml

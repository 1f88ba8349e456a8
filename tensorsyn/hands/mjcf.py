"""Load a configured hand's MJCF as a clean, self-contained hand model.

The source MJCF (e.g. gymnasium-robotics' ``reach.xml``) comes with a floor, target sites and a
light; only the configured ``root_body`` subtree (plus its defaults, assets, tendons, actuators and
contact pairs) is kept, with the mount at the origin. ``hand_spec_to_mjspec`` is the single place
that turns a :class:`HandSpec` into MuJoCo; the composer entity and the physics checks both use it.

A hand MJCF loads as published: attributes this MuJoCo rejects as unrecognized (removed ones such as
``<option apirate>``) are dropped with a warning; ``mount`` turns the root body's contents into the
mount frame (fingers +z, palm -y); every mesh collision geom of the ``palm_body`` subtree becomes a
fitted capsule (a box for ``collision_boxes``) under the mesh geom's name, the mesh staying as a
visual geom (mesh collision geoms above the palm, like the Shadow forearm's, are kept: physics
collides with them, the grasp IK does not model them); fingertip sites the MJCF lacks are added at
their pad points.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import uuid
import warnings
from pathlib import Path

import mujoco
import numpy as np
import torch

from tensorsyn.hands import fitting
from tensorsyn.hands.spec import HandSpec

log = logging.getLogger(__name__)

FIT_VERSION = 1
# A fit covers its mesh when MIN_COVERAGE of the vertices lie inside it inflated by COVERAGE_MARGIN
# (m) and its volume is at most MAX_VOLUME_RATIO times the vertices' bounding box (in its frame).
COVERAGE_MARGIN = 0.003
MIN_COVERAGE = 0.95
MAX_VOLUME_RATIO = 1.5
FINGERTIP_SITE_SIZE = 0.003  # m, the radius of a derived fingertip site
_UNRECOGNIZED = re.compile(r"unrecognized attribute: '([^']+)'\s*Element '([^']+)', line (\d+)")


def hand_spec_to_mjspec(hand: HandSpec) -> mujoco.MjSpec:
    """An ``MjSpec`` holding only the hand, its mount body at the world origin with identity pose."""
    spec = _load_spec(hand.mjcf_path)
    root = spec.body(hand.root_body)
    if root is None:
        raise ValueError(f"hand {hand.name!r}: root_body {hand.root_body!r} not found in {hand.mjcf_path}")
    for body in list(spec.worldbody.bodies):
        if body.name != hand.root_body:
            spec.delete(body)
    for element in list(spec.worldbody.geoms) + list(spec.worldbody.sites) + list(spec.worldbody.lights):
        spec.delete(element)
    root.pos = [0.0, 0.0, 0.0]
    root.quat = [1.0, 0.0, 0.0, 0.0]
    root.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # drop the source euler
    # MuJoCo's parent-child contact filter skips a parent welded to the world, as a fixed-mounted root
    # is (a mocap or free mount is not): exclude root-child contacts for every mount alike (the MPL's
    # forearm stub overlaps its wrist by 1 cm at every posture).
    for child in root.bodies:
        spec.add_exclude(bodyname1=root.name, bodyname2=child.name)
    if hand.gravcomp:
        stack = [root]
        while stack:
            body = stack.pop()
            body.gravcomp = 1.0
            stack.extend(body.bodies)
    if hand.actuator is not None:
        kp, limit = hand.actuator["kp"], hand.actuator["force_range"]
        for act in spec.actuators:
            if act.gainprm[0] != -act.biasprm[1] or act.biasprm[1] == 0:
                raise ValueError(f"hand {hand.name!r}: `actuator` sets position servos, but {act.name!r} in "
                                 f"{hand.mjcf_path} is not a position actuator")
            act.gainprm[0], act.biasprm[1] = kp, -kp
            act.forcerange = [-limit, limit]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    spec.meshdir = str((hand.mjcf_path.parent / spec.meshdir).resolve())
    spec.texturedir = str((hand.mjcf_path.parent / spec.texturedir).resolve())
    if hand.mount is not None:
        _mount(hand, spec, root)
    _fit_mesh_collisions(hand, spec)
    _derive_fingertip_sites(hand, spec)
    return spec


def _mount(hand: HandSpec, spec: mujoco.MjSpec, root: mujoco.MjsBody) -> None:
    """Make the root body's frame the mount frame: its child bodies, geoms and sites (and explicit
    inertia) are re-expressed by the ``mount`` pose, the root itself stays at the origin (the scene
    attaches the hand by its root, which must be its frame). Orientations given as euler, axes or
    ``fromto`` are resolved by a compile first and written back as quaternions."""
    if root.joints or root.frames or root.cameras or root.lights:
        raise ValueError(f"hand {hand.name!r}: `mount` re-frames the contents of root_body {hand.root_body!r}, which "
                         f"must hold no joints, frames, cameras or lights; make root_body a body above them")
    mpos, mquat = np.asarray(hand.mount["pos"], dtype=float), np.asarray(hand.mount["quat"], dtype=float)

    def place(element, pos, quat) -> None:
        new_pos, new_quat = np.zeros(3), np.zeros(4)
        mujoco.mju_rotVecQuat(new_pos, np.asarray(pos, dtype=float), mquat)
        mujoco.mju_mulQuat(new_quat, mquat, np.asarray(quat, dtype=float))
        element.pos, element.quat = new_pos + mpos, new_quat
        element.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT

    model = spec.compile()
    for body in root.bodies:
        place(body, model.bind(body).pos, model.bind(body).quat)
    for element in list(root.geoms) + list(root.sites):
        compiled = model.bind(element)
        pos, quat = np.array(compiled.pos), np.array(compiled.quat)
        if isinstance(element, mujoco.MjsGeom) and element.type == mujoco.mjtGeom.mjGEOM_MESH:
            # the compiled frame includes the mesh's own offset, which the compiler adds again
            m = model.geom_dataid[compiled.id]
            inverse, offset = np.zeros(4), np.zeros(3)
            mujoco.mju_negQuat(inverse, model.mesh_quat[m])
            mujoco.mju_mulQuat(quat, np.array(compiled.quat), inverse)
            mujoco.mju_rotVecQuat(offset, model.mesh_pos[m], quat)
            pos = pos - offset
        elif not np.isnan(element.fromto[0]):
            element.size, element.fromto[0] = np.array(compiled.size), np.nan
        place(element, pos, quat)
    if root.explicitinertial:
        ipos, iquat = np.zeros(3), np.zeros(4)
        mujoco.mju_rotVecQuat(ipos, np.asarray(root.ipos, dtype=float), mquat)
        mujoco.mju_mulQuat(iquat, mquat, np.asarray(root.iquat, dtype=float))
        root.ipos, root.iquat = ipos + mpos, iquat


def _load_spec(path: Path) -> mujoco.MjSpec:
    """The MJCF parsed; if MuJoCo rejects attributes as unrecognized (removed in this version), a copy
    without them (cached, with absolute include/mesh/texture paths), each dropped one warned about."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as e:
        error = e
    text = _absolute_paths(path.read_text(), path.parent.resolve())
    while True:
        match = _UNRECOGNIZED.search(str(error))
        if match is None:
            raise error
        attr, element, line = match.group(1), match.group(2), int(match.group(3))
        lines = text.splitlines(keepends=True)
        head, tail = "".join(lines[:line - 1]), "".join(lines[line - 1:])
        pattern = rf"(<{re.escape(element)}\b[^>]*?)\s+{re.escape(attr)}\s*=\s*(\"[^\"]*\"|'[^']*')"
        tail, n = re.subn(pattern, r"\1", tail, count=1)
        if n == 0:  # not in this file (an included one): nothing to drop here
            raise error
        text = head + tail
        warnings.warn(f"{path}: dropped the attribute {attr}= of <{element}> (line {line}), which MuJoCo "
                      f"{mujoco.__version__} does not accept; loading a cleaned copy", stacklevel=3)
        try:
            mujoco.MjSpec.from_string(text)
            break
        except ValueError as e:
            error = e
    out = fitting.cache_dir() / f"{path.stem}-clean-{hashlib.sha256(text.encode()).hexdigest()[:16]}.xml"
    if not out.is_file():
        _write_atomic(out, text)
    return mujoco.MjSpec.from_file(str(out))


def _absolute_paths(text: str, base: Path) -> str:
    """The MJCF text with include files and compiler mesh/texture/asset dirs absolute (relative to
    ``base``), so a copy elsewhere loads the same files; line numbers are kept."""
    def absolute(m: re.Match) -> str:
        return f'{m.group(1)}="{(base / m.group(3)).resolve()}"'

    text = re.sub(r"\b(meshdir|texturedir|assetdir)\s*=\s*([\"'])(.*?)\2", absolute, text)
    text = re.sub(r"(<include\b[^>]*?\bfile)\s*=\s*([\"'])(.*?)\2", absolute, text)
    # files of a model without meshdir/texturedir are relative to the model's directory
    compiler = f'<compiler meshdir="{base}" texturedir="{base}"/>'
    return re.sub(r"(<mujoco\b[^>]*>)", lambda m: m.group(1) + compiler, text, count=1)


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{uuid.uuid4().hex}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _mesh_collision_geoms(hand: HandSpec, spec: mujoco.MjSpec) -> list[tuple[mujoco.MjsBody, mujoco.MjsGeom, str]]:
    """(body, geom, name of its fitted primitive) for every mesh collision geom of the palm subtree, in
    MJCF order; an unnamed geom's primitive is ``C_<body>`` (``C_<body>_<k>`` for several)."""
    palm = spec.body(hand.palm_body)
    if palm is None:
        raise ValueError(f"hand {hand.name!r}: palm_body {hand.palm_body!r} not found in {hand.mjcf_path}")
    out, stack = [], [palm]
    while stack:
        body = stack.pop(0)
        geoms = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH and (g.contype or g.conaffinity)]
        unnamed = [g for g in geoms if not g.name]
        for g in geoms:
            name = g.name or (f"C_{body.name}" if len(unnamed) == 1 else f"C_{body.name}_{unnamed.index(g)}")
            out.append((body, g, name))
        stack = list(body.bodies) + stack
    return out


def _fit_mesh_collisions(hand: HandSpec, spec: mujoco.MjSpec) -> None:
    """Replace the palm subtree's mesh collision geoms by fitted primitives (cached, coverage-checked)."""
    targets = _mesh_collision_geoms(hand, spec)
    boxes = set(hand.collision_boxes)
    unknown = boxes - {name for _, _, name in targets} - {body.name for body, _, _ in targets}
    if unknown:
        raise ValueError(f"hand {hand.name!r}: collision_boxes names {sorted(unknown)}, which are neither mesh "
                         f"collision geoms of the {hand.palm_body!r} subtree of {hand.mjcf_path} nor bodies holding one")
    if not targets:
        return
    fits = _cached_fits(hand, spec, targets, boxes)
    for (body, geom, name), fit in zip(targets, fits):
        geom.name = f"{geom.name}_visual" if geom.name else ""
        prim = body.add_geom()
        prim.name = name
        prim.type = mujoco.mjtGeom.mjGEOM_BOX if fit["type"] == "box" else mujoco.mjtGeom.mjGEOM_CAPSULE
        prim.size = list(fit["size"]) + [0.0] * (3 - len(fit["size"]))
        prim.pos, prim.quat = fit["pos"], fit["quat"]
        for attr in ("contype", "conaffinity", "condim", "friction", "priority", "solref", "solimp", "adhesion",
                     "margin", "gap"):
            setattr(prim, attr, getattr(geom, attr))
        prim.group, prim.rgba = 3, [0.4, 0.5, 0.6, 0.3]
        prim.density = 0.0  # the mesh keeps giving the body its mass
        geom.contype, geom.conaffinity, geom.group = 0, 0, 1


def _cached_fits(hand: HandSpec, spec: mujoco.MjSpec, targets: list, boxes: set) -> list[dict]:
    """The fits of ``targets`` (type, size, pos, quat in the body frame), from the cache keyed by the
    MJCF text, its mesh files (size, mtime), the fit parameters, mount and boxes; else fitted now."""
    mesh_files = sorted(str(Path(spec.meshdir) / m.file) for m in spec.meshes if m.file)
    stats = [(f, os.stat(f).st_size, os.stat(f).st_mtime_ns) if os.path.isfile(f) else (f, None, None) for f in mesh_files]
    params = [FIT_VERSION, fitting.CAPSULE_RADIUS_QUANTILE, fitting.BOX_QUANTILES, COVERAGE_MARGIN, MIN_COVERAGE,
              MAX_VOLUME_RATIO, hand.root_body, hand.palm_body, hand.mount, sorted(boxes)]
    key = hashlib.sha256(json.dumps([hand.mjcf_path.read_text(), stats, params]).encode()).hexdigest()[:16]
    out = fitting.cache_dir() / f"{hand.name}-fits-{key}.json"
    names = [name for _, _, name in targets]
    if out.is_file():
        cached = json.loads(out.read_text())
        if [f["name"] for f in cached] == names:
            return cached
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    fits = []
    for body, geom, name in targets:
        g = model.bind(geom).id
        v = fitting.geom_vertices(model, g)
        box = name in boxes or body.name in boxes
        # a box takes the mount frame's axes at the zero posture, in body coordinates
        fit = fitting.fit_primitive(v, data.xmat[model.geom_bodyid[g]].reshape(3, 3).T.copy() if box else None)
        covered, volume = fitting.coverage(v, fit, COVERAGE_MARGIN)
        if covered < MIN_COVERAGE or volume > MAX_VOLUME_RATIO:
            raise ValueError(
                f"hand {hand.name!r}: the {fit['type']} fitted to mesh collision geom {name!r} (body {body.name!r}, "
                f"{hand.mjcf_path}) does not cover its mesh: {covered:.1%} of {len(v)} vertices inside it inflated "
                f"by {COVERAGE_MARGIN * 1e3:g} mm (need {MIN_COVERAGE:.0%}), volume {volume:.2f} x the vertices' "
                f"bounding box (at most {MAX_VOLUME_RATIO:g}); list it in `collision_boxes` for a box, or split the mesh")
        fits.append({"name": name, "type": fit["type"], "size": np.asarray(fit["size"]).tolist(),
                     "pos": np.asarray(fit["pos"]).tolist(), "quat": fitting.mat_quat(fit["rot"]).tolist(),
                     "coverage": covered, "volume_ratio": volume})
    _write_atomic(out, json.dumps(fits, indent=1))
    return fits


def _derive_fingertip_sites(hand: HandSpec, spec: mujoco.MjSpec) -> None:
    """Add each fingertip site the MJCF lacks at its pad point (``pads`` -> ``points``: body and pos)."""
    existing = {site.name for site in spec.sites}
    for tip, site in dict(hand.fingertips).items():
        if site in existing:
            continue
        point = hand.contact_points[hand.pads[tip]]
        body = spec.body(point.body)
        if body is None:
            raise ValueError(f"hand {hand.name!r}: fingertip {tip!r} has no site {site!r} in {hand.mjcf_path}, "
                             f"and its pad point's body {point.body!r} is not there either")
        body.add_site(name=site, pos=list(point.pos), size=[FINGERTIP_SITE_SIZE] * 3, group=3)
        log.info("hand %r: fingertip site %r derived at pad point %r (body %r, pos %s)", hand.name, site,
                 hand.pads[tip], point.body, list(point.pos))


def hand_model(hand: HandSpec) -> mujoco.MjModel:
    """The compiled hand-only model, cached on the hand description. Treat it as read-only."""
    model = hand.__dict__.get("_mj_model")
    if model is None:
        model = hand_spec_to_mjspec(hand).compile()
        missing = [j for j in hand.joints if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) < 0]
        if missing:
            raise ValueError(f"hand {hand.name!r}: joints {missing} are not in {hand.mjcf_path}")
        missing = [b for b in hand.body_names if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) < 0]
        if missing:
            raise ValueError(f"hand {hand.name!r}: bodies {missing} (conf/hand/{hand.name}.yaml) are not in "
                             f"the {hand.root_body!r} subtree of {hand.mjcf_path}")
        hand.__dict__["_mj_model"] = model
    return model


def joint_limits(hand: HandSpec) -> torch.Tensor:
    """[n_joints, 2] lower/upper limits (radians) in the hand's joint order, from the MJCF."""
    model = hand_model(hand)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in hand.joints]
    return torch.as_tensor(np.asarray(model.jnt_range[ids]), dtype=torch.float32)

# MPL (Modular Prosthetic Limb, JHU/APL) right hand, from the MJCF that the `dexterity` package ships
# (models/vendor/mpl/.../mjcf/mpl_right.xml, Roboti's MJCF conversion, v1.31), loaded as published:
# its `<option apirate>` (removed from MuJoCo) is dropped with a warning, the 21 unnamed mesh collision
# geoms of the palm subtree become fitted primitives named C_<body> (capsules; boxes for
# `collision_boxes`; the wrist meshes stay), the fingertip sites it lacks are derived from the pad
# points, and the forearm's stub cylinder, which overlaps the wrist by 1 cm, does not collide with its
# child (root-child contacts are excluded; tensorsyn/hands/mjcf.py). docs/adding_a_hand.md, "Worked
# example: the MPL hand", explains the choices below; docs/results/hands.md has the datagen yield.
# 22 hinge joints, 13 position actuators (kp 10 in the MJCF): wrist x3, thumb x4, index ABD + MCP,
# middle MCP, ring MCP, little ABD + MCP. Each finger's PIP and DIP follow its MCP (fixed tendons held
# by equality constraints), the ring abduction follows the little finger's (a joint equality).
_target_: tensorsyn.hands.HandSpec
name: mpl
mjcf: pkg://dexterity/models/vendor/mpl/mpl_hand_description/mjcf/mpl_right.xml
root_body: forearm
frame_body: forearm
# In the MJCF the fingers point along the forearm's -y and the palm faces its -z; the mount turns
# them to the Shadow convention (fingers +z, palm -y) the launchers assume.
mount: {fingers: [0, -1, 0], palm: [0, 0, -1]}
# Boxes for the palm (a capsule covers 89% of its vertices within 3 mm: the loader's coverage check
# fails), the thumb's base segments and the knuckles (their capsules would overlap the neighbours).
collision_boxes: [palm, thumb0, thumb1, thumb2, index0, middle0, ring0, pinky0]
# All 22 hinge joints, in the order of the `posture` vector.
joints: [wrist_PRO, wrist_UDEV, wrist_FLEX,
         thumb_ABD, thumb_MCP, thumb_PIP, thumb_DIP,
         index_ABD, index_MCP, index_PIP, index_DIP,
         middle_MCP, middle_PIP, middle_DIP,
         ring_ABD, ring_MCP, ring_PIP, ring_DIP,
         pinky_ABD, pinky_MCP, pinky_PIP, pinky_DIP]
# From the MJCF's equality constraints (joint = ratio * driver, the driver being the actuated joint):
#   T_<f>21_cpl: 0.01 PIP - 0.01 MCP = 0            -> PIP = 1.0 x MCP
#   T_<f>32_cpl: 0.00705 DIP - 0.00805 PIP = 0      -> DIP = 1.1418 x PIP = 1.1418 x MCP
#   ring_pinky_cpl: ring_ABD = 0.5 x pinky_ABD
coupled:
  index_PIP: {driver: index_MCP, ratio: 1.0}
  index_DIP: {driver: index_MCP, ratio: 1.1418}
  middle_PIP: {driver: middle_MCP, ratio: 1.0}
  middle_DIP: {driver: middle_MCP, ratio: 1.1418}
  ring_PIP: {driver: ring_MCP, ratio: 1.0}
  ring_DIP: {driver: ring_MCP, ratio: 1.1418}
  pinky_PIP: {driver: pinky_MCP, ratio: 1.0}
  pinky_DIP: {driver: pinky_MCP, ratio: 1.1418}
  ring_ABD: {driver: pinky_ABD, ratio: 0.5}
# Joints held at 0 by the grasp synthesizer (the wrist is not part of a precision grasp).
fixed_joints: [wrist_PRO, wrist_UDEV, wrist_FLEX]
# The MJCF has no fingertip sites: these are derived at the pad points (`pads`).
fingertips: {th: S_thtip, ff: S_fftip, mf: S_mftip, rf: S_rftip, lf: S_lftip}
grasp_size_tips: [th, ff]
roles: {thumb: th, index: ff, middle: mf}   # digit roles by fingertip name (HandSpec.roles)
# The palm faces -y of the mount frame (the forearm frame as the mount re-expresses it).
palm_body: palm
palm_normal: [0, -1, 0]
# The mount's orientation in the world (w, x, y, z; gravity -z): 120 deg about (1, 1, 1) takes the
# mount's palm normal -y to world -z (palm down) and its fingers +z to world +x. Every launcher
# and task places the hand so (hand.world_quat=... tilts it everywhere at once).
world_quat: [0.5, 0.5, 0.5, 0.5]
# Each digit's bodies, base to tip (the knuckles <f>0 carry the abduction and collide).
digits:
  th: [thumb0, thumb1, thumb2, thumb3]
  ff: [index0, index1, index2, index3]
  mf: [middle0, middle1, middle2, middle3]
  rf: [ring0, ring1, ring2, ring3]
  lf: [pinky0, pinky1, pinky2, pinky3]
pads: {th: th_pad, ff: ff_pad, mf: mf_pad, rf: rf_pad, lf: lf_pad}
# On the fitted capsules C_<body> (as the iCub's): pads 30% of the half-length towards the tip, tips
# 45 deg between pad normal and finger axis, mid / radial / ulnar at the capsule's centre. Angles
# about the capsule axis from the flexion side (joint axis x capsule axis) towards the radial side
# (the thumb's, +x of the finger bodies): ff_pad, mf_pad, their tips 30 deg, mf_radial 50 deg (the
# writing and lateral tripods' support), ff_radial, mf_side 60 deg (the adduction grip's, against
# ff_ulnar at -90 deg), th_pad/th_tip -10 deg (the angles found by trying 0-150 deg in the grasp IK). The MPL's thumb flexes in one plane (three
# parallel joints) turned by thumb_ABD alone, and the index abducts only away from the middle
# finger, so pads on the flexion side never face each other (the grasp IK's pad-normal imbalance
# stayed >= 0.38, tolerance 0.3, for tip pinch and tripod): a human pinch too takes the radial side of
# the index pad. The thumb's distal mesh is short and wide: its capsule's axis leans 32 deg towards
# the thumb's back, so its pad normal leans towards the tip by as much.
points:
  th_pad:    {body: thumb3, geom: C_thumb3, pos: [0.0190, -0.0085, 0.0020], normal: [0.5273, -0.8318, 0.1735]}
  th_tip:    {body: thumb3, geom: C_thumb3, pos: [0.0276, 0.0010, 0.0009], normal: [0.9720, -0.2135, 0.0982]}
  ff_pad:    {body: index3, geom: C_index3, pos: [0.0040, -0.0114, -0.0064], normal: [0.5000, -0.0534, -0.8644]}
  ff_tip:    {body: index3, geom: C_index3, pos: [0.0029, -0.0208, -0.0037], normal: [0.3599, -0.7433, -0.5640]}
  ff_mid:    {body: index2, geom: C_index2, pos: [-0.0006, -0.0103, -0.0081], normal: [0.0000, 0.0673, -0.9977]}
  ff_radial: {body: index2, geom: C_index2, pos: [0.0066, -0.0105, -0.0040], normal: [0.8660, 0.0321, -0.4990]}
  ff_ulnar:  {body: index3, geom: C_index3, pos: [-0.0079, -0.0095, 0.0004], normal: [-1.0000, -0.0089, 0.0006]}
  mf_pad:    {body: middle3, geom: C_middle3, pos: [0.0040, -0.0114, -0.0064], normal: [0.5000, -0.0534, -0.8644]}
  mf_tip:    {body: middle3, geom: C_middle3, pos: [0.0029, -0.0208, -0.0037], normal: [0.3599, -0.7433, -0.5640]}
  mf_radial: {body: middle3, geom: C_middle3, pos: [0.0061, -0.0097, -0.0047], normal: [0.7660, -0.0361, -0.6418]}
  mf_side:   {body: middle3, geom: C_middle3, pos: [0.0069, -0.0096, -0.0036], normal: [0.8660, -0.0257, -0.4994]}
  rf_pad:    {body: ring3, geom: C_ring3, pos: [0.0000, -0.0116, -0.0075], normal: [0.0000, -0.0668, -0.9978]}
  lf_pad:    {body: pinky3, geom: C_pinky3, pos: [0.0000, -0.0113, -0.0076], normal: [0.0000, -0.0446, -0.9990]}
# The eight precision grasp types (docs/grasp_types.md) with the Shadow hand's virtual fingers. The MPL
# curls each finger by its MCP alone (PIP, DIP follow) and has no little-finger cupping (LFJ4);
# thumb_ABD turns the thumb out of the palm plane (the Shadow's THJ4). `rest`: radians, drivers only.
# datagen (grasps_per_cell=2) verifies all but parallel_extension, whose four pads on one face of the
# object the IK never places (surface and normal checks).
grasp_types:
  tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {ring_MCP: 1.0, pinky_MCP: 1.0}
  palmar_pinch:
    contacts: {th_pad: -1, ff_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {middle_MCP: 0.3, ring_MCP: 0.3, pinky_MCP: 0.3}
  lateral:
    contacts: {th_pad: -1, ff_radial: 1}
    opposition: [th_tip, ff_radial]
    rest: {index_MCP: 1.0, middle_MCP: 1.0, ring_MCP: 1.0, pinky_MCP: 1.0, thumb_ABD: 0.3}
  writing_tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_radial: 1}
    opposition: [th_tip, ff_tip]
    rest: {thumb_ABD: 1.3, ring_MCP: 1.0, pinky_MCP: 1.0}
  parallel_extension:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1, rf_pad: 1, lf_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {}
  adduction_grip:
    contacts: {ff_ulnar: -1, mf_side: 1}
    opposition: [ff_ulnar, mf_side]
    rest: {thumb_ABD: 0.0, thumb_MCP: 0.0, thumb_PIP: 0.0, thumb_DIP: 0.0, ring_MCP: 1.0, pinky_MCP: 1.0,
           index_MCP: 0.3, middle_MCP: 0.3}
  tip_pinch:
    contacts: {th_tip: -1, ff_tip: 1}
    opposition: [th_tip, ff_tip]
    rest: {middle_MCP: 1.0, ring_MCP: 1.0, pinky_MCP: 1.0}
  lateral_tripod:
    contacts: {th_pad: -1, mf_radial: 1, ff_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {thumb_ABD: 0.3, ring_MCP: 1.0, pinky_MCP: 1.0}
# Finger servo strength set on every position actuator (all chapters): the MJCF ships kp 10 N m/rad
# without force limits; the hands share the Shadow's grasp-benchmark rule.
actuator: {kp: 5.0, force_range: 3.0, source: "the Shadow hand's grasp-benchmark rule (kp 5 N m/rad, +-3 N m); the MPL MJCF ships kp 10 without force limits"}
# Hand bodies get gravity compensation so the position-controlled hand does not sag.
gravcomp: true

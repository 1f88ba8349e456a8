# Shadow Dexterous Hand, from the MJCF that gymnasium-robotics ships (meshes, five fingertip touch sensors).
# Adding another hand = a new file like this one (see docs/adding_a_hand.md).
_target_: tensorsyn.hands.HandSpec
name: shadow
# MJCF file; "pkg://<python package>/<path>" resolves inside an installed package, so nothing is downloaded.
mjcf: pkg://gymnasium_robotics/envs/assets/hand/reach.xml
# The subtree kept from the MJCF; everything else in its worldbody (floor, targets, lights) is dropped.
root_body: robot0:hand mount
# Frame in which postures' fingertip positions, object positions and rotations are expressed.
frame_body: robot0:hand mount
# All 24 hinge joints, in the order of the `posture` vector.
joints: [robot0:WRJ1, robot0:WRJ0,
         robot0:FFJ3, robot0:FFJ2, robot0:FFJ1, robot0:FFJ0,
         robot0:MFJ3, robot0:MFJ2, robot0:MFJ1, robot0:MFJ0,
         robot0:RFJ3, robot0:RFJ2, robot0:RFJ1, robot0:RFJ0,
         robot0:LFJ4, robot0:LFJ3, robot0:LFJ2, robot0:LFJ1, robot0:LFJ0,
         robot0:THJ4, robot0:THJ3, robot0:THJ2, robot0:THJ1, robot0:THJ0]
# The distal J0 joints have no actuator: a fixed tendon (T_xxJ1c, range +-1 mm) keeps
# 0.00705*J0 ~= 0.00805*J1, i.e. J0 = ratio * J1. The other 20 joints are position-actuated.
coupled:
  robot0:FFJ0: {driver: robot0:FFJ1, ratio: 1.1418}
  robot0:MFJ0: {driver: robot0:MFJ1, ratio: 1.1418}
  robot0:RFJ0: {driver: robot0:RFJ1, ratio: 1.1418}
  robot0:LFJ0: {driver: robot0:LFJ1, ratio: 1.1418}
# Joints held at 0 by the grasp synthesizer (the wrist is not part of a precision grasp).
fixed_joints: [robot0:WRJ1, robot0:WRJ0]
fingertips:
  th: robot0:S_thtip
  ff: robot0:S_fftip
  mf: robot0:S_mftip
  rf: robot0:S_rftip
  lf: robot0:S_lftip
# The palm: the body an arm controls (end effector) and its outward normal in the frame_body (mount)
# frame (the palm faces -y of the mount).
palm_body: robot0:palm
palm_normal: [0, -1, 0]
# The mount's orientation in the world (w, x, y, z; gravity -z): 120 deg about (1, 1, 1) takes the
# mount's palm normal -y to world -z (palm down) and its fingers +z to world +x. Every launcher
# and task places the hand so (hand.world_quat=... tilts it everywhere at once).
world_quat: [0.5, 0.5, 0.5, 0.5]
# Each digit's bodies, base to tip (contacts on these are finger contacts, on palm_body palm contacts).
digits:
  th: [robot0:thproximal, robot0:thhub, robot0:thmiddle, robot0:thdistal]
  ff: [robot0:ffproximal, robot0:ffmiddle, robot0:ffdistal]
  mf: [robot0:mfproximal, robot0:mfmiddle, robot0:mfdistal]
  rf: [robot0:rfproximal, robot0:rfmiddle, robot0:rfdistal]
  lf: [robot0:lfproximal, robot0:lfmiddle, robot0:lfdistal]
# Each fingertip's pad contact point (a name in `points`): fingertip force sensors and force control.
pads: {th: th_pad, ff: ff_pad, mf: mf_pad, rf: rf_pad, lf: lf_pad}
# Grasp size = distance between these two fingertip sites (thumb tip to index tip).
grasp_size_tips: [th, ff]
# Which fingertip plays each digit role a task asks for (the TOG reward's thumb, index and middle tips,
# the thumb of a grasp): by name, never by the order of `fingertips`.
roles: {thumb: th, index: ff, middle: mf}
# Contact points on the hand's segments: body, point and outward surface normal in the body frame.
# The synthesizer puts these on the object surface; physics verification checks the named geoms touch it.
points:
  th_pad:    {body: robot0:thdistal, geom: robot0:C_thdistal, pos: [-0.0092, 0, 0.015], normal: [-1, 0, 0]}
  th_tip:    {body: robot0:thdistal, geom: robot0:C_thdistal, pos: [-0.0065, 0, 0.0325], normal: [-0.707, 0, 0.707]}
  ff_pad:    {body: robot0:ffdistal, geom: robot0:C_ffdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
  ff_tip:    {body: robot0:ffdistal, geom: robot0:C_ffdistal, pos: [0, -0.00495, 0.02895], normal: [0, -0.707, 0.707]}
  ff_mid:    {body: robot0:ffmiddle, geom: robot0:C_ffmiddle, pos: [0, -0.008, 0.0125], normal: [0, -1, 0]}
  ff_radial: {body: robot0:ffmiddle, geom: robot0:C_ffmiddle, pos: [0.008, 0, 0.0125], normal: [1, 0, 0]}
  ff_ulnar:  {body: robot0:ffdistal, geom: robot0:C_ffdistal, pos: [-0.0071, 0, 0.012], normal: [-1, 0, 0]}
  mf_pad:    {body: robot0:mfdistal, geom: robot0:C_mfdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
  mf_tip:    {body: robot0:mfdistal, geom: robot0:C_mfdistal, pos: [0, -0.00495, 0.02895], normal: [0, -0.707, 0.707]}
  mf_radial: {body: robot0:mfdistal, geom: robot0:C_mfdistal, pos: [0.0071, 0, 0.012], normal: [1, 0, 0]}
  rf_pad:    {body: robot0:rfdistal, geom: robot0:C_rfdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
  lf_pad:    {body: robot0:lfdistal, geom: robot0:C_lfdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
# The eight precision grasp types (docs/grasp_types.md). `contacts`: point -> side of the object
# (-1 / +1 along the opposition axis); `opposition`: the two points whose midpoint places the object
# (thesis 5.1.1); `rest`: characteristic pose of the fingers that do not touch (radians).
grasp_types:
  tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {robot0:RFJ2: 1.3, robot0:RFJ1: 1.2, robot0:LFJ2: 1.3, robot0:LFJ1: 1.2, robot0:LFJ4: 0.3}
  palmar_pinch:
    contacts: {th_pad: -1, ff_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {robot0:FFJ1: 0.15, robot0:MFJ2: 0.3, robot0:MFJ1: 0.2, robot0:RFJ2: 0.3, robot0:RFJ1: 0.2, robot0:LFJ2: 0.3, robot0:LFJ1: 0.2}
  lateral:
    contacts: {th_pad: -1, ff_radial: 1}
    opposition: [th_tip, ff_radial]
    rest: {robot0:FFJ2: 1.2, robot0:FFJ1: 1.3, robot0:MFJ2: 1.4, robot0:MFJ1: 1.4, robot0:RFJ2: 1.4, robot0:RFJ1: 1.4, robot0:LFJ2: 1.4, robot0:LFJ1: 1.4, robot0:LFJ4: 0.4}
  # Writing and lateral tripod share their virtual fingers (thumb pad against index pad + middle
  # distal radial side); the taxonomy tells them apart by the thumb: abducted/opposed (THJ4 high)
  # for the writing tripod, adducted along the index for the lateral tripod.
  writing_tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_radial: 1}
    opposition: [th_tip, ff_tip]
    rest: {robot0:THJ4: 1.1, robot0:RFJ2: 1.3, robot0:RFJ1: 1.3, robot0:LFJ2: 1.3, robot0:LFJ1: 1.3, robot0:LFJ4: 0.3}
  parallel_extension:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1, rf_pad: 1, lf_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {robot0:FFJ1: 0.1, robot0:MFJ1: 0.1, robot0:RFJ1: 0.1, robot0:LFJ1: 0.1}
  adduction_grip:
    contacts: {ff_ulnar: -1, mf_radial: 1}
    opposition: [ff_ulnar, mf_radial]
    rest: {robot0:THJ4: 0.0, robot0:THJ3: 0.0, robot0:THJ1: 0.0, robot0:THJ0: 0.0, robot0:RFJ2: 1.3, robot0:RFJ1: 1.3, robot0:LFJ2: 1.3, robot0:LFJ1: 1.3, robot0:FFJ2: 0.3, robot0:MFJ2: 0.3}
  tip_pinch:
    contacts: {th_tip: -1, ff_tip: 1}
    opposition: [th_tip, ff_tip]
    rest: {robot0:MFJ2: 1.3, robot0:MFJ1: 1.3, robot0:RFJ2: 1.4, robot0:RFJ1: 1.4, robot0:LFJ2: 1.4, robot0:LFJ1: 1.4, robot0:LFJ4: 0.4}
  lateral_tripod:
    contacts: {th_pad: -1, mf_radial: 1, ff_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {robot0:THJ4: 0.3, robot0:RFJ2: 1.3, robot0:RFJ1: 1.3, robot0:LFJ2: 1.3, robot0:LFJ1: 1.3, robot0:LFJ4: 0.3}
# Finger servo strength, set on every position actuator when the hand model is built (all chapters).
# The gymnasium-robotics MJCF ships kp = 1 N m/rad with +-0.72-0.9 N m on the fingers (about 1 N at a
# fingertip), too weak for 50-120 g objects. No published Shadow joint stiffness is used; the rule is
# the grasp benchmarks' for this MuJoCo hand: DexGraspBench (BODex, ICRA 2025; its README: "raising
# the hand's kp from 1 to 5", objects 100 g) -> kp 5 N m/rad, with a uniform +-3 N m force range.
# tests/test_hand_servo.py checks that each servo still tracks a step without oscillating.
actuator: {kp: 5.0, force_range: 3.0, source: "grasp-benchmark rule for the Shadow hand (DexGraspBench, BODex): kp 5 N m/rad, +-3 N m"}
# Hand bodies get gravity compensation so the position-controlled hand does not sag.
gravcomp: true

# ADROIT hand (Vikash Kumar's 24-DoF Shadow-hand model) from the MJCF that gymnasium-robotics ships
# (adroit_hand/adroit_pen.xml; only the `forearm` subtree is kept, the table, pen and target go).
# Kinematically it is the Shadow hand (same link lengths and joint axes; fingertips at the same
# places relative to the palm), with other names, wider joint limits (e.g. FFJ3 +-0.436 rad,
# WRJ0 -0.785..0.611), no actuator force limits and an actuator on every joint, J0 included.
# All eight grasp types are declared: the hand can form each of them (the bundled dataset's yield per
# type: docs/results/hands.md).
_target_: tensorsyn.hands.HandSpec
name: adroit
mjcf: pkg://gymnasium_robotics/envs/assets/adroit_hand/adroit_pen.xml
root_body: forearm
frame_body: forearm
# All 24 hinge joints, in the order of the `posture` vector.
joints: [WRJ1, WRJ0,
         FFJ3, FFJ2, FFJ1, FFJ0,
         MFJ3, MFJ2, MFJ1, MFJ0,
         RFJ3, RFJ2, RFJ1, RFJ0,
         LFJ4, LFJ3, LFJ2, LFJ1, LFJ0,
         THJ4, THJ3, THJ2, THJ1, THJ0]
# As on the Shadow hand a fixed tendon (T_xxJ1c, range +-1 mm) keeps 0.00705*J0 ~= 0.00805*J1,
# i.e. J0 = ratio * J1; ADROIT's J0 actuators are then commanded the coupled value.
coupled:
  FFJ0: {driver: FFJ1, ratio: 1.1418}
  MFJ0: {driver: MFJ1, ratio: 1.1418}
  RFJ0: {driver: RFJ1, ratio: 1.1418}
  LFJ0: {driver: LFJ1, ratio: 1.1418}
# Joints held at 0 by the grasp synthesizer (the wrist is not part of a precision grasp).
fixed_joints: [WRJ1, WRJ0]
fingertips:
  th: S_thtip
  ff: S_fftip
  mf: S_mftip
  rf: S_rftip
  lf: S_lftip
# The palm: the body an arm controls (end effector) and its outward normal in the frame_body (mount)
# frame (the palm faces -y of the forearm, like the Shadow hand's mount).
palm_body: palm
palm_normal: [0, -1, 0]
# The mount's orientation in the world (w, x, y, z; gravity -z): 120 deg about (1, 1, 1) takes the
# mount's palm normal -y to world -z (palm down) and its fingers +z to world +x. Every launcher
# and task places the hand so (hand.world_quat=... tilts it everywhere at once).
world_quat: [0.5, 0.5, 0.5, 0.5]
# Each digit's bodies, base to tip (contacts on these are finger contacts, on palm_body palm contacts).
digits:
  th: [thproximal, thhub, thmiddle, thdistal]
  ff: [ffproximal, ffmiddle, ffdistal]
  mf: [mfproximal, mfmiddle, mfdistal]
  rf: [rfproximal, rfmiddle, rfdistal]
  lf: [lfproximal, lfmiddle, lfdistal]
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
  th_pad:    {body: thdistal, geom: C_thdistal, pos: [-0.0092, 0, 0.015], normal: [-1, 0, 0]}
  th_tip:    {body: thdistal, geom: C_thdistal, pos: [-0.0065, 0, 0.0325], normal: [-0.707, 0, 0.707]}
  ff_pad:    {body: ffdistal, geom: C_ffdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
  ff_tip:    {body: ffdistal, geom: C_ffdistal, pos: [0, -0.00495, 0.02895], normal: [0, -0.707, 0.707]}
  ff_mid:    {body: ffmiddle, geom: C_ffmiddle, pos: [0, -0.008, 0.0125], normal: [0, -1, 0]}
  ff_radial: {body: ffmiddle, geom: C_ffmiddle, pos: [0.008, 0, 0.0125], normal: [1, 0, 0]}
  ff_ulnar:  {body: ffdistal, geom: C_ffdistal, pos: [-0.0071, 0, 0.012], normal: [-1, 0, 0]}
  mf_pad:    {body: mfdistal, geom: C_mfdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
  mf_tip:    {body: mfdistal, geom: C_mfdistal, pos: [0, -0.00495, 0.02895], normal: [0, -0.707, 0.707]}
  mf_radial: {body: mfdistal, geom: C_mfdistal, pos: [0.0071, 0, 0.012], normal: [1, 0, 0]}
  rf_pad:    {body: rfdistal, geom: C_rfdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
  lf_pad:    {body: lfdistal, geom: C_lfdistal, pos: [0, -0.0071, 0.014], normal: [0, -1, 0]}
# The eight precision grasp types (docs/grasp_types.md), as on the Shadow hand. `contacts`: point -> side of the object
# (-1 / +1 along the opposition axis); `opposition`: the two points whose midpoint places the object
# (thesis 5.1.1); `rest`: characteristic pose of the fingers that do not touch (radians).
grasp_types:
  tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {RFJ2: 1.3, RFJ1: 1.2, LFJ2: 1.3, LFJ1: 1.2, LFJ4: 0.3}
  palmar_pinch:
    contacts: {th_pad: -1, ff_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {FFJ1: 0.15, MFJ2: 0.3, MFJ1: 0.2, RFJ2: 0.3, RFJ1: 0.2, LFJ2: 0.3, LFJ1: 0.2}
  lateral:
    contacts: {th_pad: -1, ff_radial: 1}
    opposition: [th_tip, ff_radial]
    rest: {FFJ2: 1.2, FFJ1: 1.3, MFJ2: 1.4, MFJ1: 1.4, RFJ2: 1.4, RFJ1: 1.4, LFJ2: 1.4, LFJ1: 1.4, LFJ4: 0.4}
  # Writing and lateral tripod share their virtual fingers (thumb pad against index pad + middle
  # distal radial side); the taxonomy tells them apart by the thumb: abducted/opposed (THJ4 high)
  # for the writing tripod, adducted along the index for the lateral tripod.
  writing_tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_radial: 1}
    opposition: [th_tip, ff_tip]
    rest: {THJ4: 1.1, RFJ2: 1.3, RFJ1: 1.3, LFJ2: 1.3, LFJ1: 1.3, LFJ4: 0.3}
  parallel_extension:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1, rf_pad: 1, lf_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {FFJ1: 0.1, MFJ1: 0.1, RFJ1: 0.1, LFJ1: 0.1}
  adduction_grip:
    contacts: {ff_ulnar: -1, mf_radial: 1}
    opposition: [ff_ulnar, mf_radial]
    rest: {THJ4: 0.0, THJ3: 0.0, THJ1: 0.0, THJ0: 0.0, RFJ2: 1.3, RFJ1: 1.3, LFJ2: 1.3, LFJ1: 1.3, FFJ2: 0.3, MFJ2: 0.3}
  tip_pinch:
    contacts: {th_tip: -1, ff_tip: 1}
    opposition: [th_tip, ff_tip]
    rest: {MFJ2: 1.3, MFJ1: 1.3, RFJ2: 1.4, RFJ1: 1.4, LFJ2: 1.4, LFJ1: 1.4, LFJ4: 0.4}
  lateral_tripod:
    contacts: {th_pad: -1, mf_radial: 1, ff_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {THJ4: 0.3, RFJ2: 1.3, RFJ1: 1.3, LFJ2: 1.3, LFJ1: 1.3, LFJ4: 0.3}
# Finger servo strength set on every position actuator (all chapters): the Shadow hand's rule
# (conf/hand/shadow.yaml), this being the same hand; ADROIT's MJCF ships kp 1 without force limits.
actuator: {kp: 5.0, force_range: 3.0, source: "as the Shadow hand (same kinematics): grasp-benchmark rule kp 5 N m/rad, +-3 N m"}
# Hand bodies get gravity compensation so the position-controlled hand does not sag.
gravcomp: true

# iCub hand (the thesis' second hand): the Mk3 left hand URDF that the `icub-models` package ships
# (robots/left_hand_mk3/model.urdf, 11 revolute finger joints, STL meshes), converted to MJCF at the
# first load by tensorsyn.hands.urdf.convert_urdf_hand (collision capsules/boxes fitted to the
# meshes, position actuators, coupled distal joints, a mount body; cached, see that module).
#
# The thesis' iCub data has 7 controlled joints, the iCub's 7 motors (its Mk3 coupling
# "icub_hand_mk3": thumb_oppose, thumb_rotate, thumb, hand_finger, index, middle, pinky). Here:
#   thumb_oppose  -> l_hand_metacarpus_joint        (0..80 deg)
#   thumb_rotate  -> l_hand_thumb_rotation_joint    (-70..0 deg)
#   thumb         -> l_hand_thumb_proximal_joint    (distal coupled, below; the motor's 0..140 deg
#                    is the sum proximal + distal, 85 + 55 deg at the limits)
#   hand_finger   -> l_hand_index_adduction_joint   (0..10 deg)
#   index         -> l_hand_index_proximal_joint    (distal coupled; 95 + 105.3 deg = 200.3 deg)
#   middle        -> l_hand_medium_proximal_joint   (distal coupled)
#   pinky         -> l_hand_pinky_proximal_joint    (distal coupled; ring and little finger are one link chain)
# The posture vector holds all 11 joints (the 4 distal ones follow their drivers), like the Shadow
# hand's 24 with its 4 coupled J0. A 7-joint recording maps to it by the table above, each motor's
# angle split over proximal/distal in the ratio of their ranges (the `coupled` ratios).
_target_: tensorsyn.hands.HandSpec
name: icub
mjcf:
  _target_: tensorsyn.hands.urdf.convert_urdf_hand
  urdf: {_target_: icub_models.get_model_file, robot_name: left_hand_mk3}
  name: icub_left_hand_mk3
  mount: icub_mount
  reference_finger: {joint: l_hand_medium_proximal_joint, tip: l_hand_medium_fingertip_link}
  coupled: ${..coupled}
  tips: {th: l_hand_thumb_fingertip_link, ff: l_hand_index_fingertip_link, mf: l_hand_medium_fingertip_link,
         lf: l_hand_pinky_fingertip_link}
  boxes: [l_hand_palm_link, l_hand_metacarpus_link]
  kp: ${..actuator.kp}
  force_range: ${..actuator.force_range}
  damping: 0.1        # N m s/rad
  armature: 0.001     # kg m^2
root_body: icub_mount
frame_body: icub_mount
joints: [l_hand_metacarpus_joint, l_hand_thumb_rotation_joint, l_hand_thumb_proximal_joint, l_hand_thumb_distal_joint,
         l_hand_index_adduction_joint, l_hand_index_proximal_joint, l_hand_index_distal_joint,
         l_hand_medium_proximal_joint, l_hand_medium_distal_joint,
         l_hand_pinky_proximal_joint, l_hand_pinky_distal_joint]
# distal = ratio * proximal, ratio = distal range / proximal range (thumb 55/85 deg, fingers 105.3/95 deg).
coupled:
  l_hand_thumb_distal_joint: {driver: l_hand_thumb_proximal_joint, ratio: 0.6471}
  l_hand_index_distal_joint: {driver: l_hand_index_proximal_joint, ratio: 1.1084}
  l_hand_medium_distal_joint: {driver: l_hand_medium_proximal_joint, ratio: 1.1084}
  l_hand_pinky_distal_joint: {driver: l_hand_pinky_proximal_joint, ratio: 1.1084}
fixed_joints: []
# Sites added by the conversion at the end of each fingertip capsule.
fingertips: {th: S_thtip, ff: S_fftip, mf: S_mftip, lf: S_lftip}
grasp_size_tips: [th, ff]
# Which fingertip plays each digit role a task asks for (the TOG reward's thumb, index and middle tips,
# the thumb of a grasp): by name, never by the order of `fingertips`.
roles: {thumb: th, index: ff, middle: mf}
palm_body: l_hand_palm_link
palm_normal: [0, -1, 0]   # the conversion orients the palm so that it faces the mount's -y
# The mount's orientation in the world (w, x, y, z; gravity -z): 120 deg about (1, 1, 1) takes the
# mount's palm normal -y to world -z (palm down) and its fingers +z to world +x. Every launcher
# and task places the hand so (hand.world_quat=... tilts it everywhere at once).
world_quat: [0.5, 0.5, 0.5, 0.5]
digits:
  th: [l_hand_thumb_proximal_link, l_hand_thumb_medial_link, l_hand_thumb_fingertip_link]
  ff: [l_hand_index_proximal_link, l_hand_index_medial_link, l_hand_index_fingertip_link]
  mf: [l_hand_medium_medial_link, l_hand_medium_fingertip_link]
  lf: [l_hand_pinky_medial_link, l_hand_pinky_fingertip_link]
pads: {th: th_pad, ff: ff_pad, mf: mf_pad, lf: lf_pad}
# On the fitted capsules (C_<link>): pads 30% of the half-length towards the tip on the flexion side,
# tips 45 deg between pad and finger axis, radial = towards the thumb side of the index.
points:
  th_pad:    {body: l_hand_thumb_fingertip_link, geom: C_l_hand_thumb_fingertip_link, pos: [0.0109, -0.0003, 0.0050], normal: [0.0623, 0.0021, 0.9981]}
  th_tip:    {body: l_hand_thumb_fingertip_link, geom: C_l_hand_thumb_fingertip_link, pos: [0.0240, -0.0004, 0.0015], normal: [0.7498, -0.0023, 0.6617]}
  ff_pad:    {body: l_hand_index_fingertip_link, geom: C_l_hand_index_fingertip_link, pos: [0.0181, 0.0000, 0.0037], normal: [0, 0, 1]}
  ff_tip:    {body: l_hand_index_fingertip_link, geom: C_l_hand_index_fingertip_link, pos: [0.0341, 0.0000, 0.0016], normal: [0.7071, 0, 0.7071]}
  ff_mid:    {body: l_hand_index_medial_link, geom: C_l_hand_index_medial_link, pos: [0.0143, 0.0001, 0.0046], normal: [-0.0756, 0.0004, 0.9971]}
  ff_radial: {body: l_hand_index_medial_link, geom: C_l_hand_index_medial_link, pos: [0.0150, 0.0085, -0.0039], normal: [0.0014, 1.0, -0.0003]}
  ff_ulnar:  {body: l_hand_index_fingertip_link, geom: C_l_hand_index_fingertip_link, pos: [0.0136, -0.0075, -0.0037], normal: [0, -1, 0]}
  mf_pad:    {body: l_hand_medium_fingertip_link, geom: C_l_hand_medium_fingertip_link, pos: [0.0181, 0.0000, 0.0037], normal: [0, 0, 1]}
  mf_tip:    {body: l_hand_medium_fingertip_link, geom: C_l_hand_medium_fingertip_link, pos: [0.0341, 0.0000, 0.0016], normal: [0.7071, 0, 0.7071]}
  mf_radial: {body: l_hand_medium_fingertip_link, geom: C_l_hand_medium_fingertip_link, pos: [0.0136, 0.0075, -0.0037], normal: [0, 1, 0]}
  lf_pad:    {body: l_hand_pinky_fingertip_link, geom: C_l_hand_pinky_fingertip_link, pos: [0.0181, 0.0000, 0.0037], normal: [0, 0, 1]}
# The eight precision grasp types of the thesis (the iCub data has all eight), with the Shadow
# hand's virtual fingers: the iCub's ring and little finger are one (lf) and it has no separate
# finger abduction but the index's (hand_finger). `rest`: radians, drivers only (distal joints follow).
grasp_types:
  tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {l_hand_pinky_proximal_joint: 1.4, l_hand_metacarpus_joint: 0.9}
  palmar_pinch:
    contacts: {th_pad: -1, ff_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {l_hand_medium_proximal_joint: 0.3, l_hand_pinky_proximal_joint: 0.3, l_hand_metacarpus_joint: 0.8}
  lateral:
    contacts: {th_pad: -1, ff_radial: 1}
    opposition: [th_tip, ff_radial]
    rest: {l_hand_index_proximal_joint: 1.2, l_hand_medium_proximal_joint: 1.4, l_hand_pinky_proximal_joint: 1.4, l_hand_metacarpus_joint: 0.2}
  writing_tripod:
    contacts: {th_pad: -1, ff_pad: 1, mf_radial: 1}
    opposition: [th_tip, ff_tip]
    rest: {l_hand_metacarpus_joint: 1.2, l_hand_pinky_proximal_joint: 1.4}
  parallel_extension:
    contacts: {th_pad: -1, ff_pad: 1, mf_pad: 1, lf_pad: 1}
    opposition: [th_tip, ff_mid]
    rest: {l_hand_metacarpus_joint: 0.9}
  adduction_grip:
    contacts: {ff_ulnar: -1, mf_radial: 1}
    opposition: [ff_ulnar, mf_radial]
    rest: {l_hand_metacarpus_joint: 0.0, l_hand_thumb_rotation_joint: 0.0, l_hand_thumb_proximal_joint: 0.0,
           l_hand_pinky_proximal_joint: 1.4, l_hand_index_proximal_joint: 0.3, l_hand_medium_proximal_joint: 0.3}
  tip_pinch:
    contacts: {th_tip: -1, ff_tip: 1}
    opposition: [th_tip, ff_tip]
    rest: {l_hand_medium_proximal_joint: 1.4, l_hand_pinky_proximal_joint: 1.4, l_hand_metacarpus_joint: 0.9}
  lateral_tripod:
    contacts: {th_pad: -1, mf_radial: 1, ff_pad: 1}
    opposition: [th_tip, ff_tip]
    rest: {l_hand_metacarpus_joint: 0.3, l_hand_pinky_proximal_joint: 1.4}
# Finger servo strength (all chapters); the conversion builds the actuators with it.
actuator: {kp: 5.0, force_range: 3.0, source: "the Shadow hand's grasp-benchmark rule (kp 5 N m/rad, +-3 N m); the iCub's own motors are weaker"}
gravcomp: true

# Human keypoints (ContactPose / OpenPose order: 0 wrist; thumb 1-4; index 5-8; middle 9-12;
# ring 13-16; little 17-20) -> the iCub Mk3 hand's 7 motors (thesis 6.1.1; conf/hand/icub.yaml).
# Each joint's angle is the angle between the bones u = kp[u0] -> kp[u1] and v = kp[v0] -> kp[v1];
# `human` is the range of that angle that maps linearly onto `robot` (default: the joint's MJCF
# limits). The distal joints follow their proximal drivers (hand config `coupled`); the ring and
# little fingers share the iCub's pinky motor, read from the little finger.
# A first map by analogy with conf/retarget/shadow.yaml, not yet checked against recorded iCub
# grasps: in particular the direction of the thumb rotation (-70..0 deg) is unverified.
_target_: tensorsyn.hands.retarget.Retargeter
mappings:
  - {joint: l_hand_metacarpus_joint, u: [0, 5], v: [1, 2], human: [0.2, 1.2]}
  - {joint: l_hand_thumb_rotation_joint, u: [0, 1], v: [1, 2], human: [0.0, 1.0]}
  - {joint: l_hand_thumb_proximal_joint, u: [1, 2], v: [2, 3], human: [0.0, 0.8]}
  - {joint: l_hand_index_adduction_joint, u: [5, 6], v: [9, 10], human: [0.0, 0.35]}
  - {joint: l_hand_index_proximal_joint, u: [0, 5], v: [5, 6], human: [0.0, 1.571]}
  - {joint: l_hand_medium_proximal_joint, u: [0, 9], v: [9, 10], human: [0.0, 1.571]}
  - {joint: l_hand_pinky_proximal_joint, u: [0, 17], v: [17, 18], human: [0.0, 1.571]}

# Human keypoints (ContactPose / OpenPose order: 0 wrist; thumb 1-4; index 5-8; middle 9-12;
# ring 13-16; little 17-20) -> ADROIT joints (thesis 6.1.1; the Shadow map, ADROIT has the same kinematics under other names). Each joint's angle is the angle between
# the bones u = kp[u0] -> kp[u1] and v = kp[v0] -> kp[v1]; `human` is the range of that angle that
# maps linearly onto `robot` (default: the joint's MJCF limits). Unlisted joints stay at 0 (clipped
# into their limits); the coupled J0 joints follow J1 (hand config `coupled`).
_target_: tensorsyn.hands.retarget.Retargeter
mappings:
  - {joint: FFJ3, u: [5, 6], v: [9, 10], human: [0.0, 0.35], robot: [0.0, 0.349]}
  - {joint: FFJ2, u: [0, 5], v: [5, 6], human: [0.0, 1.571]}
  - {joint: FFJ1, u: [5, 6], v: [6, 7], human: [0.0, 1.571]}
  - {joint: MFJ2, u: [0, 9], v: [9, 10], human: [0.0, 1.571]}
  - {joint: MFJ1, u: [9, 10], v: [10, 11], human: [0.0, 1.571]}
  - {joint: RFJ3, u: [13, 14], v: [9, 10], human: [0.0, 0.35], robot: [0.0, -0.349]}
  - {joint: RFJ2, u: [0, 13], v: [13, 14], human: [0.0, 1.571]}
  - {joint: RFJ1, u: [13, 14], v: [14, 15], human: [0.0, 1.571]}
  - {joint: LFJ3, u: [17, 18], v: [13, 14], human: [0.0, 0.35], robot: [0.0, -0.349]}
  - {joint: LFJ2, u: [0, 17], v: [17, 18], human: [0.0, 1.571]}
  - {joint: LFJ1, u: [17, 18], v: [18, 19], human: [0.0, 1.571]}
  - {joint: THJ4, u: [0, 5], v: [1, 2], human: [0.2, 1.2], robot: [0.0, 1.047]}
  - {joint: THJ3, u: [0, 1], v: [1, 2], human: [0.0, 1.0]}
  - {joint: THJ1, u: [1, 2], v: [2, 3], human: [0.0, 0.8], robot: [0.0, 0.524]}
  - {joint: THJ0, u: [2, 3], v: [3, 4], human: [0.0, 1.2], robot: [0.0, -1.571]}

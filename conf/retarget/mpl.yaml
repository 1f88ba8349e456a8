# Human keypoints (ContactPose / OpenPose order: 0 wrist; thumb 1-4; index 5-8; middle 9-12;
# ring 13-16; little 17-20) -> the MPL hand's 10 actuated finger joints (thesis 6.1.1; conf/hand/mpl.yaml).
# Each joint's angle is the angle between the bones u = kp[u0] -> kp[u1] and v = kp[v0] -> kp[v1];
# `human` is the range of that angle that maps linearly onto `robot` (default: the joint's MJCF
# limits). Unlisted joints stay at 0 (clipped into their limits): the wrist (held at 0 like the
# Shadow's), and the joints the hand config couples, which follow their drivers (`coupled`): each
# finger's PIP and DIP its MCP, the ring abduction the little finger's.
# A first map by analogy with conf/retarget/shadow.yaml (MCP <- the Shadow's J2 bones, the abductions
# <- J3 / LFJ3, thumb_ABD <- THJ4, the three thumb flexions <- THJ3, THJ1, THJ0), not yet checked
# against recorded grasps: as the MPL curls a finger by its MCP alone, a human finger bent only at
# the PIP does not move the robot's.
_target_: tensorsyn.hands.retarget.Retargeter
mappings:
  - {joint: index_ABD, u: [5, 6], v: [9, 10], human: [0.0, 0.35]}
  - {joint: index_MCP, u: [0, 5], v: [5, 6], human: [0.0, 1.571], robot: [0.0, 1.571]}
  - {joint: middle_MCP, u: [0, 9], v: [9, 10], human: [0.0, 1.571], robot: [0.0, 1.571]}
  - {joint: ring_MCP, u: [0, 13], v: [13, 14], human: [0.0, 1.571], robot: [0.0, 1.571]}
  - {joint: pinky_ABD, u: [17, 18], v: [13, 14], human: [0.0, 0.35]}
  - {joint: pinky_MCP, u: [0, 17], v: [17, 18], human: [0.0, 1.571], robot: [0.0, 1.571]}
  - {joint: thumb_ABD, u: [0, 5], v: [1, 2], human: [0.2, 1.2], robot: [0.0, 1.571]}
  - {joint: thumb_MCP, u: [0, 1], v: [1, 2], human: [0.0, 1.0]}
  - {joint: thumb_PIP, u: [1, 2], v: [2, 3], human: [0.0, 0.8]}
  - {joint: thumb_DIP, u: [2, 3], v: [3, 4], human: [0.0, 1.2], robot: [0.0, 1.28]}

# UR5: the tool frame (tool0) on a straight 0.3 m line with its orientation held fixed, from rest
# to rest, under the URDF's joint torque and velocity limits.  The path is the seed paper's
# idea carried to Cartesian space: n−1 = 5 implicit equations in the 6 joint angles (2 for the
# line, 3 for the orientation), progress = distance along the line; Newton only at the end.
name: ur5_line
system:
  robot: ur5
path:
  frame: tool0
  start: {q: [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]}
  line: {direction: [0.0, 1.0, 0.0], length: 0.3}   # world coordinates, metres
  orientation: fixed
limits:
  torque: urdf
  velocity: urdf
  acceleration: [8, 8, 8, 12, 12, 12]

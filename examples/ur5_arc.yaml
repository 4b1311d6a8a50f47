# UR5: the tool frame (tool0) on a circular arc of 120° about a vertical axis, with its
# orientation held fixed, from rest to rest, under the URDF's joint torque and velocity limits.
# Progress = the angle about the axis (rad); the radius is the start point's distance from it.
name: ur5_arc
system:
  robot: ur5
path:
  frame: tool0
  start: {q: [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]}
  arc:
    center: [0.45, 0.1, 0.3]        # a point on the axis (world coordinates, m)
    axis: [0.0, 0.0, 1.0]
    angle: "2*pi/3"
  orientation: fixed
limits:
  torque: urdf
  velocity: urdf
  acceleration: [8, 8, 8, 12, 12, 12]

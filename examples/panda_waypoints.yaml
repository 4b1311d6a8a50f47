# Franka Emika Panda through 5 joint waypoints (cubic spline, not-a-knot, knots uniform on [0, 1])
# under its published limits: joint torques and velocities from the URDF, and the joint
# acceleration limits of Franka's datasheet (15, 7.5, 10, 12.5, 15, 20, 20 rad/s²).
name: panda_waypoints
system:
  robot: panda            # the two finger joints are locked (at 0) by default
path:
  waypoints:
    - [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    - [0.4, -0.4, 0.3, -2.0, 0.2, 1.8, 0.5]
    - [0.8, -0.2, 0.1, -1.6, -0.3, 2.0, 0.9]
    - [1.0, -0.5, -0.3, -1.9, -0.1, 1.7, 1.2]
    - [1.2, -0.785, -0.2, -2.356, 0.2, 1.571, 0.785]
limits:
  torque: urdf
  velocity: urdf
  acceleration: [15, 7.5, 10, 12.5, 15, 20, 20]

# The seed paper's two-link arm turned into a vertical plane (gravity 9.81 m/s² along -y),
# moving through four joint-space waypoints (a not-a-knot cubic spline, knots uniform on
# [0, 1]) under torque limits with viscous and Coulomb friction, joint velocity and joint
# acceleration limits. It starts and ends at rest.
name: arm_spline_vertical
system:
  coordinates: [q1, q2]
  parameters: {m: 1.0, l: 1.0, g: 9.81}
  mass_matrix:
    - ["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"]
    - ["m*l**2*(1 + cos(q2))", "m*l**2"]
  # links of mass m with their mass at the far end: Π = m g l (2 sin q1 + sin(q1 + q2))
  potential: "m*g*l*(2*sin(q1) + sin(q1 + q2))"
path:
  waypoints:
    - [-1.2, 0.4]
    - [-0.6, 1.1]
    - [0.2, 0.9]
    - [0.9, -0.3]
limits:
  torque: [60.0, 25.0]
  viscous_friction: [0.5, 0.3]
  coulomb_friction: [1.0, 0.5]
  velocity: [2.0, 3.0]
  acceleration: [8.0, 12.0]

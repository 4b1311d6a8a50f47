# UR5 through 4 joint waypoints (cubic spline, not-a-knot) driven by DC motors through 101:1
# gears (harmonic drives). The drive parameters are plausible for the UR5's size class, not
# Universal Robots' data (which is not published): large motors on the base, shoulder and
# elbow, small ones on the wrist. Limits: a 36 V supply, the motors' current ratings, the
# URDF's joint torque (gear output) and velocity limits. At the big joints' velocity limit
# (3.15 rad/s) the back-EMF k_e N q' alone would be 35 V: the supply voltage binds first.
name: ur5_drives
system:
  robot: ur5
path:
  waypoints:
    - [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]
    - [0.6, -1.5, 1.2, -1.5, -1.2, 0.5]
    - [1.2, -1.0, 0.8, -1.2, -1.5, 1.0]
    - [1.6, -1.4, 1.4, -1.8, -1.0, 1.5]
drives:
  gear_ratio: 101                                      # N, every joint
  torque_constant: [0.11, 0.11, 0.11, 0.07, 0.07, 0.07]    # k_t, N m/A
  back_emf_constant: [0.11, 0.11, 0.11, 0.07, 0.07, 0.07]  # k_e, V s/rad
  resistance: [0.35, 0.35, 0.35, 0.9, 0.9, 0.9]           # R, ohm
  rotor_inertia: [4.0e-5, 4.0e-5, 4.0e-5, 1.0e-5, 1.0e-5, 1.0e-5]  # J, kg m^2
  viscous_friction: [2.0e-5, 2.0e-5, 2.0e-5, 5.0e-6, 5.0e-6, 5.0e-6]  # B, N m s/rad
  coulomb_friction: [2.0, 2.0, 1.5, 0.5, 0.5, 0.5]        # F, N m (joint side)
limits:
  voltage: [36, 36, 36, 36, 36, 36]      # U_max, V
  current: [15, 15, 15, 6, 6, 6]         # I_max, A
  torque: urdf
  velocity: urdf

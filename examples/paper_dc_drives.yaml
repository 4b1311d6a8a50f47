# The seed paper's example (Section 5, case a: two-link arm in a horizontal plane, tip on the
# line x + y = 2l, rest to rest) with the DC drives of its Section 6 (eqs. 28-30): the controls
# are the drive voltages, |U_i| <= 12 V. Each drive: N k_t i = N^2 J q'' + N^2 B q' + F sign(q')
# + tau and U = R i + k_e N q' (inductance neglected). The back-EMF k_e N q' takes up to 2.5 V
# of joint 1's 12 V here, so the drive's torque falls with speed.
name: paper_dc_drives
system:
  coordinates: [q1, q2]
  parameters: {m: 1.0, l: 1.0}
  mass_matrix:
    - ["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"]
    - ["m*l**2*(1 + cos(q2))", "m*l**2"]
  potential: "0"
path:
  constraints: ["l*(cos(q1) + cos(q1 + q2) + sin(q1) + sin(q1 + q2)) - 2*l"]
  progress: "q1"
  start: {q: ["15.8279*pi/180", "86.4167*pi/180"]}
  end: {q: ["33.8038*pi/180", "75.5225*pi/180"]}
drives:                      # per joint; symbols and units in the README ("DC drives")
  gear_ratio: [50, 50]               # N, motor turns per joint turn
  torque_constant: [0.06, 0.06]      # k_t, N m/A
  back_emf_constant: [0.06, 0.06]    # k_e, V s/rad
  resistance: [6.0, 9.0]             # R, ohm
  rotor_inertia: [2.0e-5, 1.0e-5]    # J, kg m^2 (motor side)
  viscous_friction: [1.0e-5, 1.0e-5] # B, N m s/rad (motor side)
  coulomb_friction: [0.05, 0.03]     # F, N m (joint side)
limits:
  voltage: [12.0, 12.0]          # U_max, V

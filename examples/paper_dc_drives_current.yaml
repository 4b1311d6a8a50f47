# The seed paper's arm with DC drives (as paper_dc_drives.yaml) under a voltage limit of 10 V
# and a current limit (1.6 A, 0.5 A; joint 1's current limit is 4.8 N m at the joint).
# The motion starts current-limited, becomes voltage-limited as the back-EMF grows (U = R i +
# k_e N q' reaches 10 V), and brakes current-limited.
name: paper_dc_drives_current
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
  voltage: [10.0, 10.0]          # U_max, V
  current: [1.6, 0.5]            # I_max, A

# Seed paper, Section 5, case (a), with the end points exactly as in eq. (23): the tip's x is
# the progress variable (it decreases from 0.75 m to 0.5 m) and the joint angles at the ends
# are found by inverse kinematics (Newton's method from the guesses, elbow as in eq. 27).
name: paper_case_a_tip_x
system:
  coordinates: [q1, q2]
  parameters: {m: 1.0, l: 1.0}
  mass_matrix:
    - ["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"]
    - ["m*l**2*(1 + cos(q2))", "m*l**2"]
path:
  constraints: ["l*(cos(q1) + cos(q1 + q2) + sin(q1) + sin(q1 + q2)) - 2*l"]
  progress: "l*(cos(q1) + cos(q1 + q2))"
  start: {progress: 0.75, guess: ["15*pi/180", "85*pi/180"]}
  end: {progress: 0.5, guess: ["35*pi/180", "75*pi/180"]}
limits:
  torque: [3.0, 2.0]

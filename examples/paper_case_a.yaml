# Seed paper, Section 5, case (a): two-link arm in a horizontal plane, tip on the line
# x + y = 2l, from rest to rest; torque limits C1 = 3 N m, C2 = 2 N m.
# End points as printed in the paper (eq. 27, rounded to 1e-4 degree): they are projected onto
# the path (moved by < 1e-6 rad). Expected (paper): t1 = 1.042 s, Q1 saturated throughout with
# its break at t = 0.521 s.
name: paper_case_a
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
limits:
  force: [3.0, 2.0]

# The paper's example straps (Yuan, Choi and Isler, Fig. 4 and Fig. 5), in the
# velcro_sim.scenarios format. SI units (m); angles in degrees.
# Fig. 5 gives the arc radius (25 cm) and the corner radius (15 cm) but no tilt or corner
# ratio; tilt 0 and an after-corner ratio of 0.5 are our choice. As in the generators
# (velcro_sim.generators), the strap is 0.60 m with 0.10 m peeled at phi = 90 deg, each
# surface ends with a 5 cm straight margin past the strap's end, the arc lies under the
# whole strap (turning angle -0.60 / 0.25 rad = -137.51 deg) and the corner turns -90 deg
# with flat length 0.60 - 0.15 * pi / 2 = 0.364381 m split 50 / 50.
description: The paper's Fig. 5 examples (arc radius 25 cm, corner radius 15 cm) and a flat strap.
scenarios:
  - name: paper_arc_r25
    description: Fig. 5a, convex arc of radius 0.25 m under the whole strap.
    tilt_deg: 0.0
    strap_length: 0.60
    initial_peeled: 0.10
    initial_phi_deg: 90.0
    segments:
      - {type: arc, radius: 0.25, angle_deg: -137.50987083139756}
      - {type: line, length: 0.05}
  - name: paper_corner_r15
    description: Fig. 5e, rounded convex 90 deg corner of radius 0.15 m, ratio 0.5.
    tilt_deg: 0.0
    strap_length: 0.60
    initial_peeled: 0.10
    initial_phi_deg: 90.0
    segments:
      - {type: line, length: 0.18219027549038}
      - {type: arc, radius: 0.15, angle_deg: -90.0}
      - {type: line, length: 0.23219027549038}
  - name: paper_flat
    description: Fig. 4a style flat strap with a negative tilt (tilt not given in the paper).
    tilt_deg: -20.0
    strap_length: 0.60
    initial_peeled: 0.10
    initial_phi_deg: 90.0
    segments:
      - {type: line, length: 0.65}

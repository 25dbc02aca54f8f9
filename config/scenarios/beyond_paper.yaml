# Scenarios beyond the paper's flat / arc / corner protocol (velcro_sim.scenarios format).
# SI units (m); angles in degrees. The surface is traced from the strap's start (the origin)
# in +x with the free side (the robot) at +y; an arc's angle_deg is its signed turning angle,
# counter-clockwise positive: negative = convex (over a cylinder or box edge), positive =
# concave. tilt_deg rotates the whole surface about the strap's start. Every surface is at
# least as long as its strap (here with a few centimetres of margin at the end).
description: Beyond-paper scenarios for the velcro peeling evaluation.
scenarios:
  - name: s_curve
    description: Convex then concave bend of equal radius (an S), slightly tilted.
    tilt_deg: 10.0
    strap_length: 0.60
    initial_peeled: 0.10
    segments:                                       # total 0.699 m
      - {type: line, length: 0.15}
      - {type: arc, radius: 0.25, angle_deg: -40.0}
      - {type: arc, radius: 0.25, angle_deg: 40.0}
      - {type: line, length: 0.20}
  - name: double_corner
    description: Two rounded convex 90 deg corners, a strap around a 0.2 m thick box.
    tilt_deg: 0.0
    strap_length: 0.60
    initial_peeled: 0.10
    segments:                                       # total 0.657 m
      - {type: line, length: 0.15}
      - {type: arc, radius: 0.05, angle_deg: -90.0}
      - {type: line, length: 0.10}
      - {type: arc, radius: 0.05, angle_deg: -90.0}
      - {type: line, length: 0.25}
  - name: concave_arc
    description: A gentle concave arc (bends towards the robot) that remains peelable.
    tilt_deg: 0.0
    strap_length: 0.60
    initial_peeled: 0.10
    segments:                                       # total 0.649 m
      - {type: line, length: 0.15}
      - {type: arc, radius: 1.00, angle_deg: 20.0}
      - {type: line, length: 0.15}
  - name: cylinder_wrap
    description: A strap wrapped 150 deg around a thin cylinder (radius 6 cm).
    tilt_deg: 0.0
    strap_length: 0.60
    initial_peeled: 0.10
    segments:                                       # total 0.657 m
      - {type: line, length: 0.15}
      - {type: arc, radius: 0.06, angle_deg: -150.0}
      - {type: line, length: 0.35}
  - name: steep_tilt
    description: A flat strap tilted 70 deg; with phi = 90 deg world, phi - theta starts at 20 deg.
    tilt_deg: 70.0
    strap_length: 0.60
    initial_peeled: 0.10
    segments:                                       # total 0.65 m
      - {type: line, length: 0.65}
  - name: steep_tilt_down
    description: A flat strap tilted -70 deg; phi - theta starts at 160 deg.
    tilt_deg: -70.0
    strap_length: 0.60
    initial_peeled: 0.10
    segments:                                       # total 0.65 m
      - {type: line, length: 0.65}

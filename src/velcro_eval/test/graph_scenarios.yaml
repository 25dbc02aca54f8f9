# Short straps for the node-graph tests (velcro_sim.scenarios format): the
# same physics and method as the paper's straps, in a third of the time.
description: A flat and an arc strap of 30 cm, and a flat one of 20 cm, for test_graph.py.
scenarios:
  - name: short_flat
    description: flat strap tilted by -15 deg.
    tilt_deg: -15.0
    strap_length: 0.30
    initial_peeled: 0.10
    initial_phi_deg: 90.0
    segments:
      - {type: line, length: 0.35}
  - name: short_arc
    description: convex arc of radius 0.25 m under the whole strap.
    tilt_deg: 10.0
    strap_length: 0.30
    initial_peeled: 0.10
    initial_phi_deg: 90.0
    segments:
      - {type: arc, radius: 0.25, angle_deg: -68.75493541569878}
      - {type: line, length: 0.05}
  - name: shorter_flat
    description: flat strap of 20 cm tilted by -15 deg (10 cm to peel; the soft-strap test).
    tilt_deg: -15.0
    strap_length: 0.20
    initial_peeled: 0.10
    initial_phi_deg: 90.0
    segments:
      - {type: line, length: 0.25}

# One weighted particle of the peeling-state filter. Units as in PeelingEstimate.

float64 hinge_x          # [m]
float64 hinge_y          # [m]
float64 theta            # [rad]
float64 phi              # [rad]
float64 peeled_length    # [m]
float64 weight           # [-] normalized: the weights of a cloud sum to 1

# Ground truth of the simulated strap, for evaluation and plotting only: the
# estimator and the force loop never subscribe to it (the planner only in its
# Full-Obs benchmarking mode). Frame: the peeling plane's frame; SI units.

std_msgs/Header header
float64 hinge_x          # [m] true hinge
float64 hinge_y          # [m]
float64 theta            # [rad] true surface tangent at the hinge, towards the attached part
float64 phi              # [rad] true direction hinge -> tip
float64 peeled_length    # [m] true r (arc length peeled)
float64 strap_length     # [m] L
float64 tip_x            # [m] true tip (the gripped strap end)
float64 tip_y            # [m]
float64 tension          # [N] true tension of the peeled part
float64 peel_force       # [N] force at which the strap peels at the current hinge and angle
bool taut                # tension > 0
bool finished            # the whole strap is peeled
bool forbidden           # phi - theta has been in the forbidden zone after a peel (Sec. IV-C)
float64 cost             # [-] true energy cost E so far (eq. 9, paper units)

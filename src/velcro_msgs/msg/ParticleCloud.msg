# The filter's particle set, for the planner's look-ahead guard and offline
# analysis (RViz shows /velcro/particle_poses). header.frame_id: the peeling
# plane's frame. One array per state component, all of the same length N (the
# i-th entries are particle i), rather than nav2's array of Particle messages:
# 1000 nested messages took 15-20 ms per filter step to build and decode in
# Python, on the path the planner waits on.

std_msgs/Header header
uint32 primitive_seq     # [-] the FilterStep.seq this cloud reflects
float64[] hinge_x        # [m]
float64[] hinge_y        # [m]
float64[] theta          # [rad] (-pi, pi]
float64[] phi            # [rad] (-pi, pi]
float64[] peeled_length  # [m]
float64[] weight         # [-] normalized: the weights of a cloud sum to 1

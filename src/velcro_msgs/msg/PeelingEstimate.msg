# Estimate of the Velcro peeling state X = [h_x, h_y, theta, phi, r]
# (Yuan, Choi, Isler, "Optimal Robotic Velcro Peeling with Force Feedback",
# eq. 1), published by the particle filter after each update.
#
# Frame: header.frame_id names the peeling plane's frame (x, y span the plane in
# which the strap is peeled; REP 103 right-handed, angles counter-clockwise
# about +z). All lengths in metres, all angles in radians, wrapped to (-pi, pi].

std_msgs/Header header   # stamp: time of the wrench/joint sample this estimate follows
uint32 primitive_seq     # [-] the FilterStep.seq this estimate reflects (0: none yet)

float64 hinge_x          # [m] h_x: hinge (peeling front) position, x
float64 hinge_y          # [m] h_y: hinge position, y
float64 theta            # [rad] surface tangent at the hinge, pointing towards the attached part
float64 phi              # [rad] direction of the peeled part, from the hinge to the tip
float64 peeled_length    # [m] r: length of the peeled part (hinge to tip)

# Row-major 5x5 covariance of [h_x, h_y, theta, phi, r] in [m, m, rad, rad, m]
# units (m^2, m*rad, rad^2); angular entries use circular deviations.
float64[25] covariance

float64 health_index            # [-] z in [0, 1] (paper, Sec. III-C): risk of sample impoverishment
float64 effective_sample_size   # [-] ESS of the last weight update, 1 .. particle_count
uint32 particle_count           # [-] number of particles

# Status flags.
bool diverged        # the last update's weights all vanished (no particle explained the measurement)
bool reinitialized   # particles were re-drawn around the last good estimate in this update
bool slack           # the measured tension was below the tautness threshold (no beta update)
bool initialized     # false until the filter has seen its first valid observation

# The auxiliary theta estimator's last fit (Sec. III-C; by default the smoother of the
# triangulated hinge track). The planner explores until one exists, and sooner on a
# curved surface.
bool theta_fit_valid            # false until a fit exists (the fields below are then 0)
float64 theta_fit               # [rad] the fit's theta at the hinge
float64 theta_fit_std           # [rad] its standard deviation
float64 surface_curvature       # [1/m] signed d theta / d s at the hinge (0 for a line)

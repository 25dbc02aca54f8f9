# One action A = [alpha, d, s, delta_phi] of the paper (eq. 2), or the
# pretension that starts an episode.
# Frame: the peeling plane's frame; lengths in metres, angles in radians.

uint8 PEELING = 0        # s = 0: the tip moves `distance` along the world direction `alpha`
uint8 NON_PEELING = 1    # s = 1: the tip rotates by `delta_phi` about the hinge at constant r
uint8 PRETENSION = 2     # tare the sensor while slack, then pull along `alpha` until taut

uint8 type               # s: PEELING, NON_PEELING or PRETENSION
float64 alpha            # [rad] direction of the tip displacement (PEELING, PRETENSION)
float64 distance         # [m] d: length of the tip displacement, >= 0 (PEELING; PRETENSION: travel limit, 0 = configured)
float64 delta_phi        # [rad] rotation of the peeled part, counter-clockwise positive (NON_PEELING only)

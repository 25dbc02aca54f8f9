# What the planner asks the estimator to do once a primitive has ended
# (paper, Algorithm 1): predict with the executed action, then run the listed
# updates on an observation averaged over a short dwell. The estimator answers
# with a PeelingEstimate whose primitive_seq equals `seq`.

uint8 INITIALIZE = 0     # (re)initialize the particles from the dwell's tip and beta
uint8 UPDATE = 1         # predict with `primitive`, then run `updates`
uint8 REINITIALIZE = 2   # re-draw the particles about the last estimate, widened, from the dwell's tip and beta (after a lost tension was found again)

std_msgs/Header header  # stamp: when the primitive ended; the dwell averages the samples
                        # stamped from then on (zero: from the request's arrival)
uint32 seq               # [-] increasing per request; echoed by the estimate
uint8 mode               # INITIALIZE, UPDATE or REINITIALIZE
MotionPrimitive primitive
string[] updates         # subset of "F1" (beta), "F2" (tip), "F3" (theta), in order
bool run_theta_estimator # run the auxiliary theta estimator before F3

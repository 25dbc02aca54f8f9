# The filter's weighted particle set (like nav2_msgs/ParticleCloud), for RViz
# and offline analysis. header.frame_id: the peeling plane's frame.

std_msgs/Header header
uint32 primitive_seq     # [-] the FilterStep.seq this cloud reflects
Particle[] particles

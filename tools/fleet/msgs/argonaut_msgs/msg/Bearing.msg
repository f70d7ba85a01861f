# The bearing of a sound source in the robot's body frame (header.frame_id "base_link"),
# counter-clockwise from the robot's heading (REP 103).
std_msgs/Header header

# The robot that heard it (its name in robot.json).
string robot

# Azimuth in radians, counter-clockwise from the heading, in (-pi, pi].
float64 azimuth_rad

# The locator's confidence, 0..1.
float64 confidence

# The tracker's identity of the source.
int32 track

# A phoneme frame the robot heard.
std_msgs/Header header

# The robot that heard it (its name in robot.json).
string robot

# The frame's phoneme addresses (0: broadcast).
int32 from_address
int32 to_address

# The frame's text (UTF-8).
string text

# The frame's checks passed.
bool ok

# Addressed to this robot (or broadcast).
bool for_us

# Signal-to-noise ratio in dB.
float64 snr_db

# Start and end of the frame, in seconds on the audio's sample clock.
float64 start_s
float64 end_s

# The motion node's state.
std_msgs/Header header

# The robot's name in robot.json.
string robot

# The motion phase (e.g. "idle", "seek", "goal") and why it is in it.
string phase
string reason

# The wheels are stopped.
bool stopped

# The e-stop is engaged.
bool estop

# Engage (true) or reset (false) the robot's e-stop.
bool engage

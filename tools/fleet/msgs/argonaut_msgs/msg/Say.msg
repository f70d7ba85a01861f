# Say a text with the robot's speaker, as a phoneme frame to an address (0: everyone).
int32 to_address
string text

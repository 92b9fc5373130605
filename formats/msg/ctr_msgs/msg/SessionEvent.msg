# A phase boundary or operator action.

# Time of the event.
std_msgs/Header header

# Event name, e.g. calibration_start, navigation_start, manipulation_start, session_end.
string event

# Free-form detail (JSON or text).
string detail

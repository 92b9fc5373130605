# One step of the live control loop (ctr-record session with [control]): its timing, whether
# the command was sent or held, and how the robot's measured joints differ from the command.

# When the step ran (host clock).
std_msgs/Header header

# The loop's period (s).
float64 period

# How late the step started against its schedule (s).
float64 lateness

# The controller's computation time (s); 0 when it did not run.
float64 compute_time

# Why the previous command was held, empty when the new one was sent: no_stylus, stalled,
# clutch, overrun, failed: ..., refused: ...
string hold

# How many times the step was shortened to keep to the speed limits (1: not shortened).
float64 slowed_by

# The newest measured joints minus the command sent before them, l in m and a in rad (empty
# without measured joints).
float64[] measured_minus_command

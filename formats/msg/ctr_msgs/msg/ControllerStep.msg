# What one control step did.

# Time of the step.
std_msgs/Header header

# Controller key: qp-shape, qp-tip or dls.
string controller

# Waypoint index within the session.
uint32 waypoint

# Tip error after the step (m).
float64 tip_error

# Mean backbone-to-desired-shape distance after the step (m).
float64 shape_error

# Whether Algorithm 1 fell back to DLS.
bool fallback

# Wall time of the step (s).
float64 solve_time

# Solver status, e.g. solved, infeasible, dls.
string status

# DLS iterations taken (0 when the QP step was used).
uint32 dls_iterations

std_msgs/Header header
bool locked
bool close_gripper
geometry_msgs/Pose pose         # meters
geometry_msgs/Vector3 current   # Amperes
geometry_msgs/Vector3 velocity  # meters/s

# A 3x4 projection from the robot frame (m) to pixels.

# Time; frame_id is the frame the projection maps from ("robot").
std_msgs/Header header

# Camera name, e.g. cam_yz.
string camera

# Image size (px).
uint32 width
uint32 height

# Row-major 3x4 projection: [u v w]^T = P [x y z 1]^T with x, y, z in m;
# the pixel is (u/w, v/w) (px, pixel-centre convention).
float64[12] projection

# Where it came from: true (simulated bench), estimated or configured.
string source

# Reprojection RMS of an estimate (px); 0 for "true".
float64 reprojection_rms

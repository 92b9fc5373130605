//! The pinhole projection of a camera's `ctr_msgs/msg/CameraCalibration`: a row-major 3x4
//! matrix `P` from the robot frame (m) to pixels (x right, y down, pixel centres at integers),
//! `[u v w]^T = P [x y z 1]^T`, pixel `(u / w, v / w)`. The bench renders through it and the
//! analyzer projects desired shapes through it, so both use this one function and its one
//! cut-off for points behind the camera.

/// Points with `w` at or below this are behind (or in) the camera's plane and have no pixel.
/// For a projection scaled so that the left 3x3 block's last row is a unit vector (as recorded
/// and as estimated), `w` is the depth along the optical axis in metres.
pub const MIN_DEPTH: f64 = 1e-9;

/// The pixel `[u, v]` of `p_m` (robot frame, m) through the row-major 3x4 `projection`, or
/// `None` when the point is behind the camera (`w <= MIN_DEPTH`). The pixel may lie outside
/// the image.
///
/// ```
/// // f = 100 px, principal point (50, 40), camera at the origin looking along +z.
/// let p = [100.0, 0.0, 50.0, 0.0, 0.0, 100.0, 40.0, 0.0, 0.0, 0.0, 1.0, 0.0];
/// assert_eq!(ctr_formats::projection::project_m(&p, [0.1, -0.2, 1.0]), Some([60.0, 20.0]));
/// assert_eq!(ctr_formats::projection::project_m(&p, [0.0, 0.0, -1.0]), None);
/// ```
pub fn project_m(projection: &[f64; 12], p_m: [f64; 3]) -> Option<[f64; 2]> {
    let row = |r: usize| {
        projection[4 * r] * p_m[0]
            + projection[4 * r + 1] * p_m[1]
            + projection[4 * r + 2] * p_m[2]
            + projection[4 * r + 3]
    };
    let w = row(2);
    (w > MIN_DEPTH).then(|| [row(0) / w, row(1) / w])
}

//! `CameraGeometry`: a pinhole camera's geometry. The 3x4 projection maps the robot frame in
//! **metres** to pixels with the pixel-centre convention of conventions.md (the centre of the
//! pixel in column c, row r is at (x, y) = (c, r); x right, y down). Built from a scenario's
//! camera table, from intrinsics and a pose, or from a recorded projection (decomposed into
//! intrinsics and pose). Also its ROS messages (`CameraInfo`, `CameraCalibration`, the
//! robot-to-optical-frame transform) and the projection of a backbone.

use ctr_formats::msgs::{CameraCalibration, CameraInfo, Header, TransformStamped};
use ctr_formats::projection::project_m;
use nalgebra::{Matrix3, Matrix3x4, Rotation3, Vector3};

use ctr_robot::msgs::{M_PER_MM, quaternion, transform_m};

use crate::error::{BenchError, Result};
use crate::scenario::{CameraConfig, CameraView};
use crate::scene::Backbone;

/// Pinhole intrinsics (px).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Focal length along x (px).
    pub fx_px: f64,
    /// Focal length along y (px).
    pub fy_px: f64,
    /// Principal point x (px, pixel-centre convention).
    pub cx_px: f64,
    /// Principal point y (px).
    pub cy_px: f64,
    /// Skew (px); 0 for the bench's cameras.
    pub skew_px: f64,
}

impl Intrinsics {
    /// `K` as a matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.fx_px,
            self.skew_px,
            self.cx_px,
            0.0,
            self.fy_px,
            self.cy_px,
            0.0,
            0.0,
            1.0,
        )
    }
}

/// Where a camera is: its optical frame (z forward, x right, y down) in the robot frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    /// `robot_from_optical`: the columns are the optical frame's axes in the robot frame.
    pub robot_from_optical: Matrix3<f64>,
    /// The camera centre in the robot frame (m).
    pub centre_m: Vector3<f64>,
}

/// A pinhole camera's geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraGeometry {
    /// Name, e.g. `cam_yz` (topics `/<name>/...`, frame `<name>_optical`).
    pub name: String,
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Robot frame (m) to pixels: `[u v w]^T = P [x y z 1]^T`, pixel `(u/w, v/w)`; scaled so
    /// that `w` is the depth along the optical axis (m), positive in front of the camera.
    pub projection: Matrix3x4<f64>,
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Pose.
    pub pose: CameraPose,
}

impl CameraGeometry {
    /// The camera of a scenario's camera table: the ideal orientation of its view, turned by
    /// `tilt_deg` (about the camera's x), `pan_deg` (y) and `roll_deg` (z), looking at
    /// `look_at_mm` from `distance_mm`; principal point at the image centre.
    pub fn from_config(config: &CameraConfig) -> Self {
        // Columns: optical x (right), y (down), z (forward) in the robot frame.
        let ideal = match config.view {
            CameraView::Yz => Matrix3::from_columns(&[Vector3::z(), Vector3::y(), -Vector3::x()]),
            CameraView::Xz => Matrix3::from_columns(&[Vector3::z(), -Vector3::x(), -Vector3::y()]),
        };
        let turn = Rotation3::from_axis_angle(&Vector3::x_axis(), config.tilt_deg.to_radians())
            * Rotation3::from_axis_angle(&Vector3::y_axis(), config.pan_deg.to_radians())
            * Rotation3::from_axis_angle(&Vector3::z_axis(), config.roll_deg.to_radians());
        let rotation = ideal * turn.matrix();
        let look_at_m = Vector3::from(config.look_at_mm) * M_PER_MM;
        let centre_m = look_at_m - rotation.column(2) * config.distance_mm * M_PER_MM;
        let f = config.focal_length_px();
        let intrinsics = Intrinsics {
            fx_px: f,
            fy_px: f,
            cx_px: (f64::from(config.width) - 1.0) / 2.0,
            cy_px: (f64::from(config.height) - 1.0) / 2.0,
            skew_px: 0.0,
        };
        let pose = CameraPose {
            robot_from_optical: rotation,
            centre_m,
        };
        Self::from_intrinsics(config.name(), config.width, config.height, intrinsics, pose)
    }

    /// A camera from intrinsics and a pose: `P = K [R^T | -R^T C]`.
    pub fn from_intrinsics(
        name: String,
        width: u32,
        height: u32,
        intrinsics: Intrinsics,
        pose: CameraPose,
    ) -> Self {
        let rt = pose.robot_from_optical.transpose();
        let t = -rt * pose.centre_m;
        let mut extrinsic = Matrix3x4::zeros();
        extrinsic.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        extrinsic.set_column(3, &t);
        Self {
            name,
            width,
            height,
            projection: intrinsics.matrix() * extrinsic,
            intrinsics,
            pose,
        }
    }

    /// A camera from a recorded row-major 3x4 projection (robot frame m to pixels), decomposed
    /// into intrinsics and pose (RQ decomposition); the projection's scale and sign are
    /// normalised.
    ///
    /// # Errors
    ///
    /// [`BenchError::BadCamera`] if the projection is not finite or its left 3x3 block is
    /// singular.
    pub fn from_projection(
        name: &str,
        width: u32,
        height: u32,
        projection: &[f64; 12],
    ) -> Result<Self> {
        let fail = |reason: &str| BenchError::BadCamera {
            camera: name.to_owned(),
            reason: reason.to_owned(),
        };
        if projection.iter().any(|v| !v.is_finite()) {
            return Err(fail("the projection has a value that is not finite"));
        }
        let p = Matrix3x4::from_row_slice(projection);
        let m: Matrix3<f64> = p.fixed_view::<3, 3>(0, 0).into_owned();
        let det = m.determinant();
        if det.abs() <= 1e-12 * m.norm().powi(3) {
            return Err(fail("the left 3x3 block of the projection is singular"));
        }
        // Scale so that the third row of M is a unit vector and det M > 0 (points in front of
        // the camera then have w > 0, w being their depth).
        let scale = det.signum() / m.row(2).norm();
        let (p, m) = (p * scale, m * scale);
        let (k, r) = rq_decompose(&m);
        let k = k / k[(2, 2)];
        let m_inv = m.try_inverse().ok_or_else(|| fail("singular projection"))?;
        let centre_m = -m_inv * p.column(3);
        let intrinsics = Intrinsics {
            fx_px: k[(0, 0)],
            fy_px: k[(1, 1)],
            cx_px: k[(0, 2)],
            cy_px: k[(1, 2)],
            skew_px: k[(0, 1)],
        };
        let pose = CameraPose {
            robot_from_optical: r.transpose(),
            centre_m,
        };
        Ok(Self {
            name: name.to_owned(),
            width,
            height,
            projection: p,
            intrinsics,
            pose,
        })
    }

    /// The optical frame's name, `<name>_optical`.
    pub fn optical_frame(&self) -> String {
        format!("{}_optical", self.name)
    }

    /// The pixel of a point in the robot frame (m), or `None` behind (or at) the camera plane
    /// (the file format's projection, [`ctr_formats::projection::project_m`], and its
    /// cut-off). The pixel may lie outside the image.
    pub fn project_m(&self, p_m: &Vector3<f64>) -> Option<(f64, f64)> {
        project_m(&self.projection_row_major(), [p_m.x, p_m.y, p_m.z]).map(|[u, v]| (u, v))
    }

    /// The pixel of a point in the robot frame (mm), or `None` behind the camera.
    pub fn project_mm(&self, p_mm: &Vector3<f64>) -> Option<(f64, f64)> {
        self.project_m(&(p_mm * M_PER_MM))
    }

    /// Whether a pixel position lies inside the image (`[-0.5, width - 0.5)` by
    /// `[-0.5, height - 0.5)`).
    pub fn in_image(&self, x_px: f64, y_px: f64) -> bool {
        (-0.5..f64::from(self.width) - 0.5).contains(&x_px)
            && (-0.5..f64::from(self.height) - 0.5).contains(&y_px)
    }

    /// The image radius (px) of a tube of radius `radius_mm` at `p_mm` with axis `tangent`:
    /// the projected distance from `p` to `p ± r n`, `n` perpendicular to the tangent and to
    /// the viewing ray (works for any projection, e.g. a recorded one).
    pub fn pixel_radius(
        &self,
        p_mm: &Vector3<f64>,
        tangent: &Vector3<f64>,
        radius_mm: f64,
    ) -> Option<f64> {
        let ray = p_mm * M_PER_MM - self.pose.centre_m;
        let mut n = tangent.cross(&ray);
        if n.norm() < 1e-12 * ray.norm().max(1e-12) {
            // The tube points at the camera: any direction across the ray.
            n = ray.cross(&Vector3::x());
            if n.norm() < 1e-12 {
                n = ray.cross(&Vector3::y());
            }
        }
        let n = n.normalize() * radius_mm;
        let c = self.project_mm(p_mm)?;
        let a = self.project_mm(&(p_mm + n))?;
        let b = self.project_mm(&(p_mm - n))?;
        let d = |q: (f64, f64)| ((q.0 - c.0).powi(2) + (q.1 - c.1).powi(2)).sqrt();
        Some(0.5 * (d(a) + d(b)))
    }

    /// The true centerline in pixels, base (`s = 0`) first: the projection of every backbone
    /// point (points behind the camera are left out). The rendered tube also extends
    /// [`crate::scene::STRAIGHT_SECTION_MM`] behind the base; see
    /// [`Backbone::with_straight_section`].
    pub fn project_backbone(&self, backbone: &Backbone) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = Vec::with_capacity(backbone.points_mm.len());
        for p in &backbone.points_mm {
            if let Some(px) = self.project_mm(p) {
                // Coincident points (the two sides of a tube end) appear once.
                if out.last() != Some(&px) {
                    out.push(px);
                }
            }
        }
        out
    }

    /// The projection, row-major.
    pub fn projection_row_major(&self) -> [f64; 12] {
        let mut out = [0.0; 12];
        for r in 0..3 {
            for c in 0..4 {
                out[4 * r + c] = self.projection[(r, c)];
            }
        }
        out
    }

    /// `sensor_msgs/CameraInfo` in the optical frame: `k`, `p = [K | 0]`, no distortion.
    pub fn camera_info(&self, stamp_nanos: u64) -> CameraInfo {
        let k = self.intrinsics.matrix();
        let mut k_row = [0.0; 9];
        let mut p_row = [0.0; 12];
        for r in 0..3 {
            for c in 0..3 {
                k_row[3 * r + c] = k[(r, c)];
                p_row[4 * r + c] = k[(r, c)];
            }
        }
        CameraInfo {
            header: Header::new(stamp_nanos, &self.optical_frame()),
            height: self.height,
            width: self.width,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: k_row,
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: p_row,
            binning_x: 0,
            binning_y: 0,
            roi: Default::default(),
        }
    }

    /// `ctr_msgs/CameraCalibration`: the projection from the robot frame, source `true`.
    pub fn calibration(&self, stamp_nanos: u64) -> CameraCalibration {
        CameraCalibration {
            header: Header::new(stamp_nanos, "robot"),
            camera: self.name.clone(),
            width: self.width,
            height: self.height,
            projection: self.projection_row_major(),
            source: "true".into(),
            reprojection_rms: 0.0,
        }
    }

    /// The transform robot → `<name>_optical` (the optical frame's pose in the robot frame).
    pub fn transform(&self, stamp_nanos: u64) -> TransformStamped {
        TransformStamped {
            header: Header::new(stamp_nanos, "robot"),
            child_frame_id: self.optical_frame(),
            transform: transform_m(
                &self.pose.centre_m,
                quaternion(&self.pose.robot_from_optical),
            ),
        }
    }
}

/// `M = K R` with `K` upper triangular with a positive diagonal and `R` a rotation (for
/// `det M > 0`), by Gram-Schmidt on the rows of `M` from the last.
fn rq_decompose(m: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let (m1, m2, m3) = (
        m.row(0).transpose(),
        m.row(1).transpose(),
        m.row(2).transpose(),
    );
    let k33 = m3.norm();
    let r3 = m3 / k33;
    let k23 = m2.dot(&r3);
    let v2 = m2 - r3 * k23;
    let k22 = v2.norm();
    let r2 = v2 / k22;
    let k13 = m1.dot(&r3);
    let k12 = m1.dot(&r2);
    let v1 = m1 - r2 * k12 - r3 * k13;
    let k11 = v1.norm();
    let r1 = v1 / k11;
    let k = Matrix3::new(k11, k12, k13, 0.0, k22, k23, 0.0, 0.0, k33);
    let r = Matrix3::from_rows(&[r1.transpose(), r2.transpose(), r3.transpose()]);
    (k, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decomposition_round_trips() {
        let config = CameraConfig {
            pan_deg: 4.0,
            tilt_deg: -3.0,
            roll_deg: 10.0,
            width: 640,
            height: 360,
            ..CameraConfig::default()
        };
        let cam = CameraGeometry::from_config(&config);
        let back =
            CameraGeometry::from_projection("x", 640, 360, &cam.projection_row_major()).unwrap();
        assert!((back.projection - cam.projection).norm() < 1e-9 * cam.projection.norm());
        assert!((back.pose.centre_m - cam.pose.centre_m).norm() < 1e-12);
        assert!((back.pose.robot_from_optical - cam.pose.robot_from_optical).norm() < 1e-9);
        assert!((back.intrinsics.fx_px - cam.intrinsics.fx_px).abs() < 1e-6);
        assert!(back.intrinsics.skew_px.abs() < 1e-6);
        // A negated, scaled projection is the same camera.
        let neg: Vec<f64> = cam
            .projection_row_major()
            .iter()
            .map(|v| -3.0 * v)
            .collect();
        let neg = CameraGeometry::from_projection("x", 640, 360, &neg.try_into().unwrap()).unwrap();
        assert!((neg.projection - cam.projection).norm() < 1e-9 * cam.projection.norm());
        assert!(CameraGeometry::from_projection("x", 640, 360, &[0.0; 12]).is_err());
    }
}

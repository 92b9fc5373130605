//! Conversions from the bench's internal values (mm, nalgebra) to the message structs of
//! `ctr-formats` (metres, REP 103): points, quaternions, poses, transforms and paths.

use ctr_formats::msgs::{Header, Path, Point, Pose, PoseStamped, Quaternion, Transform, Vector3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3 as V3};

/// Metres per millimetre.
pub(crate) const M_PER_MM: f64 = 1e-3;

/// A point in metres from a position in mm.
pub fn point_m(p_mm: &V3<f64>) -> Point {
    Point {
        x: p_mm.x * M_PER_MM,
        y: p_mm.y * M_PER_MM,
        z: p_mm.z * M_PER_MM,
    }
}

/// The quaternion of a rotation matrix (projected onto the nearest rotation first, since the
/// model's frames are orthonormal only to integration accuracy).
pub fn quaternion(rotation: &Matrix3<f64>) -> Quaternion {
    let r = Rotation3::from_matrix_eps(rotation, 1e-12, 100, Rotation3::identity());
    let q = UnitQuaternion::from_rotation_matrix(&r);
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// A transform with translation `t_m` (m) and rotation `q`.
pub fn transform_m(t_m: &V3<f64>, rotation: Quaternion) -> Transform {
    Transform {
        translation: Vector3 {
            x: t_m.x,
            y: t_m.y,
            z: t_m.z,
        },
        rotation,
    }
}

/// A pose from a position (mm) and a rotation.
pub fn pose_mm(p_mm: &V3<f64>, rotation: &Matrix3<f64>) -> Pose {
    Pose {
        position: point_m(p_mm),
        orientation: quaternion(rotation),
    }
}

/// A rotation whose third column is `tangent` (the shortest turn from +z).
pub fn frame_along(tangent: &V3<f64>) -> Matrix3<f64> {
    let t = tangent.try_normalize(1e-12).unwrap_or_else(V3::z);
    UnitQuaternion::rotation_between(&V3::z(), &t)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&V3::x_axis(), std::f64::consts::PI))
        .to_rotation_matrix()
        .into_inner()
}

/// A `nav_msgs/Path` in `frame` with one pose per point, every pose stamped `stamp_nanos`.
pub fn path(stamp_nanos: u64, frame: &str, poses: impl Iterator<Item = Pose>) -> Path {
    let header = Header::new(stamp_nanos, frame);
    Path {
        poses: poses
            .map(|pose| PoseStamped {
                header: header.clone(),
                pose,
            })
            .collect(),
        header,
    }
}

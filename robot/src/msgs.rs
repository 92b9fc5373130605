//! Robot-to-message conversions: the robot's values (positions in mm and rotations as
//! nalgebra matrices, joint vectors `[l1..ln (mm), a1..an (rad)]`, controller step reports,
//! the desired shape) as the message structs of `ctr-formats` (SI units, REP 103): points,
//! quaternions, poses, transforms, paths, joint states and controller steps. The simulated
//! bench publishes them and the bag replay writes them, so both build them here.

use ctr_formats::msgs::{
    ControllerStep, Header, JointState, Path, Point, Pose, PoseStamped, Quaternion, Transform,
    Vector3,
};
use ctr_formats::topics::FRAME_ROBOT;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3 as V3};

use crate::control::{ControllerKind, DesiredShape, StepReport};

/// Spacing of a published desired shape (mm).
const DESIRED_SPACING_MM: f64 = 1.0;

/// Metres per millimetre.
pub const M_PER_MM: f64 = 1e-3;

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

/// `sensor_msgs/JointState` of `q` (`l` in m, `a` in rad), velocity by the difference from
/// the previous 1 ms command (zero without one).
pub fn joint_state(q: &[f64], previous: Option<&[f64]>, stamp: u64) -> JointState {
    let n = q.len() / 2;
    let si = |k: usize, v: f64| if k < n { v * M_PER_MM } else { v };
    let position: Vec<f64> = q.iter().enumerate().map(|(k, &v)| si(k, v)).collect();
    let velocity = match previous {
        Some(prev) => q
            .iter()
            .zip(prev)
            .enumerate()
            .map(|(k, (a, b))| si(k, a - b) * 1000.0)
            .collect(),
        None => vec![0.0; q.len()],
    };
    JointState {
        header: Header::new(stamp, ""),
        name: (0..2 * n)
            .map(|k| crate::limits::joint_name(k, n))
            .collect(),
        position,
        velocity,
        effort: Vec::new(),
    }
}

/// The message of a controller step: errors in m, solve time in s, status = the QP's status
/// or `dls`.
pub fn step_message(report: &StepReport, header: Header, waypoint: u32) -> ControllerStep {
    ControllerStep {
        header,
        controller: report.controller.key().into(),
        waypoint,
        tip_error: report.tip_error_mm * M_PER_MM,
        shape_error: report.shape_error_mm * M_PER_MM,
        fallback: report.fallback,
        solve_time: report.solve_time.as_secs_f64(),
        status: report.qp_status.map_or("dls", |s| s.as_str()).into(),
        dls_iterations: report.dls_iterations,
    }
}

/// The message of a step the controller refused: status `error: <reason>`, the robot did not
/// move, `tip_error` (m) from where it is, shape error NaN.
pub fn failed_step_message(
    controller: ControllerKind,
    reason: &str,
    tip_error: f64,
    header: Header,
    waypoint: u32,
) -> ControllerStep {
    ControllerStep {
        header,
        controller: controller.key().into(),
        waypoint,
        tip_error,
        shape_error: f64::NAN,
        fallback: false,
        solve_time: 0.0,
        status: format!("error: {reason}"),
        dls_iterations: 0,
    }
}

/// The desired shape so far, resampled every 1 mm of arclength (and its end point), each pose
/// along the curve's tangent.
pub fn desired_path(desired: &DesiredShape, stamp: u64) -> Path {
    let length = desired.length_mm();
    let count = (length / DESIRED_SPACING_MM).floor() as usize;
    let mut s: Vec<f64> = (0..=count).map(|k| k as f64 * DESIRED_SPACING_MM).collect();
    if length - count as f64 * DESIRED_SPACING_MM > 1e-9 {
        s.push(length);
    }
    let points: Vec<V3<f64>> = s.iter().map(|&si| desired.point_at(si)).collect();
    let poses = (0..points.len()).map(|k| {
        let tangent = if k + 1 < points.len() {
            points[k + 1] - points[k]
        } else if k > 0 {
            points[k] - points[k - 1]
        } else {
            V3::z()
        };
        pose_mm(&points[k], &frame_along(&tangent))
    });
    path(stamp, FRAME_ROBOT, poses)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use super::*;

    #[test]
    fn joint_states_are_in_si_units_with_1_ms_velocities() {
        let q = [45.0, 35.0, 25.0, 0.1, 0.2, 0.3];
        let previous = [44.0, 35.0, 25.0, 0.1, 0.2, 0.2];
        let js = joint_state(&q, Some(&previous), 7);
        assert_eq!(js.name, ["l1", "l2", "l3", "a1", "a2", "a3"]);
        assert_eq!(js.position[0], 45.0 * M_PER_MM);
        assert_eq!(js.position[5], 0.3);
        assert!((js.velocity[0] - 1.0).abs() < 1e-12, "{:?}", js.velocity);
        assert!((js.velocity[5] - 100.0).abs() < 1e-9, "{:?}", js.velocity);
        assert_eq!(joint_state(&q, None, 7).velocity, vec![0.0; 6]);
    }

    #[test]
    fn a_refused_step_says_why() {
        let m = failed_step_message(ControllerKind::Dls, "bad", 0.5, Header::new(1, ""), 3);
        assert_eq!(m.status, "error: bad");
        assert_eq!(m.controller, "dls");
        assert!(m.shape_error.is_nan());
    }

    #[test]
    fn a_desired_path_is_sampled_every_mm_with_its_end() {
        let desired = DesiredShape::from_points(&[V3::zeros(), V3::new(0.0, 0.0, 2.5)]);
        let path = desired_path(&desired, 9);
        let z: Vec<f64> = path.poses.iter().map(|p| p.pose.position.z).collect();
        assert_eq!(z.len(), 4, "{z:?}");
        assert!((z[3] - 2.5e-3).abs() < 1e-12, "{z:?}");
        assert_eq!(path.header.frame_id, FRAME_ROBOT);
        let q = &path.poses[0].pose.orientation;
        assert!((q.w - 1.0).abs() < 1e-12, "along +z: no rotation {q:?}");
    }
}

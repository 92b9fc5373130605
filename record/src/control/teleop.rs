//! Teleoperation without I/O: the stylus position (its own frame, mm) to a tip command (robot
//! frame, mm) through a rotation and the paper's scales (`tip = home + S R (stylus − origin)`),
//! a clutch, and a stalled stream held.
//!
//! - The mapping is anchored when motion starts: `origin` is the stylus position and `home` the
//!   tip command at that moment, so taking the stylus or pressing the clutch never makes the
//!   tip jump.
//! - With a clutch button, motion passes only while it is held; released, the tip command
//!   stays where it was, and the next press anchors again (the stylus can be repositioned in
//!   between, as with a computer mouse lifted off the table).
//! - A stylus stream with no sample for longer than `stall_after` holds the last command until
//!   samples come again (then the mapping is anchored afresh, so a gap never becomes a jump).

use std::time::Duration;

use nalgebra::{UnitQuaternion, Vector3};

/// Why the tip command is held rather than following the stylus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// No stylus sample yet.
    NoStylus,
    /// The newest sample is older than the stall limit.
    Stalled,
    /// The clutch button is released.
    Clutch,
}

impl Hold {
    /// `no_stylus`, `stalled`, `clutch`: as the controller step records it.
    pub fn name(self) -> &'static str {
        match self {
            Self::NoStylus => "no_stylus",
            Self::Stalled => "stalled",
            Self::Clutch => "clutch",
        }
    }
}

/// The mapping's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TeleopSettings {
    /// Rotation of stylus motion into robot axes.
    pub stylus_to_robot: UnitQuaternion<f64>,
    /// Scale in the robot's x and y.
    pub scale_xy: f64,
    /// Scale in the robot's z.
    pub scale_z: f64,
    /// Whether motion needs the clutch held.
    pub clutch: bool,
    /// A stylus stream silent this long is stalled.
    pub stall_after: Duration,
}

impl Default for TeleopSettings {
    /// Identity rotation, the paper's 1:5 in x-y and 1:1 in z, no clutch, stalled after 50 ms.
    fn default() -> Self {
        Self {
            stylus_to_robot: UnitQuaternion::identity(),
            scale_xy: 0.2,
            scale_z: 1.0,
            clutch: false,
            stall_after: Duration::from_millis(50),
        }
    }
}

/// One control step's tip command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipCommand {
    /// The commanded tip (robot frame, mm).
    pub tip_mm: Vector3<f64>,
    /// Why it did not follow the stylus, if it did not.
    pub hold: Option<Hold>,
}

/// The mapping's state.
#[derive(Debug, Clone)]
pub struct Teleop {
    settings: TeleopSettings,
    /// The last tip command (mm).
    tip_mm: Vector3<f64>,
    /// `(stylus origin, tip home)` while following; `None` when the next motion re-anchors.
    anchor: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl Teleop {
    /// Starts holding the tip at `tip_mm` (the tip at the initial joints).
    pub fn new(settings: TeleopSettings, tip_mm: Vector3<f64>) -> Self {
        Self {
            settings,
            tip_mm,
            anchor: None,
        }
    }

    /// The stylus origin and tip home the motion is mapped with, while following.
    pub fn anchor(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.anchor
    }

    /// The tip command at `now_nanos`, given the newest stylus sample (`(stamp ns, position
    /// mm)`) and whether the clutch is held.
    pub fn command(
        &mut self,
        now_nanos: u64,
        stylus: Option<(u64, Vector3<f64>)>,
        clutch_held: bool,
    ) -> TipCommand {
        let hold = match stylus {
            None => Some(Hold::NoStylus),
            Some((t, _))
                if now_nanos.saturating_sub(t) > self.settings.stall_after.as_nanos() as u64 =>
            {
                Some(Hold::Stalled)
            }
            Some(_) if self.settings.clutch && !clutch_held => Some(Hold::Clutch),
            Some(_) => None,
        };
        let (Some((_, stylus_mm)), None) = (stylus, hold) else {
            self.anchor = None;
            return TipCommand {
                tip_mm: self.tip_mm,
                hold,
            };
        };
        let (origin, home) = *self.anchor.get_or_insert((stylus_mm, self.tip_mm));
        let d = self.settings.stylus_to_robot * (stylus_mm - origin);
        self.tip_mm = home
            + Vector3::new(
                d.x * self.settings.scale_xy,
                d.y * self.settings.scale_xy,
                d.z * self.settings.scale_z,
            );
        TipCommand {
            tip_mm: self.tip_mm,
            hold: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn motion_is_scaled_from_where_it_starts_without_a_jump() {
        let mut t = Teleop::new(TeleopSettings::default(), v(0.0, 0.0, 60.0));
        // Taken up at (10, 20, 30): the tip stays where it is.
        let c = t.command(0, Some((0, v(10.0, 20.0, 30.0))), false);
        assert_eq!((c.tip_mm, c.hold), (v(0.0, 0.0, 60.0), None));
        let c = t.command(MS, Some((MS, v(15.0, 10.0, 32.0))), false);
        assert!(
            (c.tip_mm - v(1.0, -2.0, 62.0)).norm() < 1e-12,
            "{:?}",
            c.tip_mm
        );
    }

    #[test]
    fn a_rotation_turns_stylus_axes_into_robot_axes() {
        // Stylus +x is robot +y (90 degrees about z).
        let settings = TeleopSettings {
            stylus_to_robot: UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                std::f64::consts::FRAC_PI_2,
            ),
            scale_xy: 1.0,
            ..TeleopSettings::default()
        };
        let mut t = Teleop::new(settings, v(0.0, 0.0, 0.0));
        t.command(0, Some((0, v(0.0, 0.0, 0.0))), false);
        let c = t.command(MS, Some((MS, v(5.0, 0.0, 0.0))), false);
        assert!(
            (c.tip_mm - v(0.0, 5.0, 0.0)).norm() < 1e-12,
            "{:?}",
            c.tip_mm
        );
    }

    #[test]
    fn a_stalled_stream_holds_and_resumes_without_a_jump() {
        let mut t = Teleop::new(TeleopSettings::default(), v(0.0, 0.0, 50.0));
        assert_eq!(t.command(0, None, false).hold, Some(Hold::NoStylus));
        t.command(0, Some((0, v(0.0, 0.0, 0.0))), false);
        let moved = t.command(10 * MS, Some((10 * MS, v(5.0, 0.0, 0.0))), false);
        assert_eq!(moved.tip_mm, v(1.0, 0.0, 50.0));
        // 50 ms since the last sample is still live; 51 ms is stalled, and held.
        assert_eq!(
            t.command(60 * MS, Some((10 * MS, v(5.0, 0.0, 0.0))), false)
                .hold,
            None
        );
        let held = t.command(61 * MS, Some((10 * MS, v(5.0, 0.0, 0.0))), false);
        assert_eq!(
            (held.tip_mm, held.hold),
            (v(1.0, 0.0, 50.0), Some(Hold::Stalled))
        );
        // The stream returns with the stylus elsewhere: no jump, motion from there.
        let back = t.command(500 * MS, Some((500 * MS, v(40.0, 0.0, 0.0))), false);
        assert_eq!((back.tip_mm, back.hold), (v(1.0, 0.0, 50.0), None));
        let on = t.command(501 * MS, Some((501 * MS, v(45.0, 0.0, 0.0))), false);
        assert_eq!(on.tip_mm, v(2.0, 0.0, 50.0));
    }

    #[test]
    fn the_clutch_passes_motion_only_while_held() {
        let settings = TeleopSettings {
            clutch: true,
            scale_xy: 1.0,
            ..TeleopSettings::default()
        };
        let mut t = Teleop::new(settings, v(0.0, 0.0, 0.0));
        let s = |ms: u64, x: f64| Some((ms * MS, v(x, 0.0, 0.0)));
        assert_eq!(t.command(0, s(0, 0.0), false).hold, Some(Hold::Clutch));
        // Moving with the clutch released moves nothing.
        assert_eq!(t.command(MS, s(1, 3.0), false).tip_mm, v(0.0, 0.0, 0.0));
        // Pressed at 3: motion from there.
        assert_eq!(t.command(2 * MS, s(2, 3.0), true).tip_mm, v(0.0, 0.0, 0.0));
        assert_eq!(t.command(3 * MS, s(3, 5.0), true).tip_mm, v(2.0, 0.0, 0.0));
        // Released, repositioned, pressed again: the tip goes on from 2.
        assert_eq!(
            t.command(4 * MS, s(4, -10.0), false).tip_mm,
            v(2.0, 0.0, 0.0)
        );
        assert_eq!(
            t.command(5 * MS, s(5, -10.0), true).tip_mm,
            v(2.0, 0.0, 0.0)
        );
        assert_eq!(t.command(6 * MS, s(6, -9.0), true).tip_mm, v(3.0, 0.0, 0.0));
    }
}

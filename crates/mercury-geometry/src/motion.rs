//! Prescribed wall motion: a small closed set of serialisable forms.

use glam::DVec3;

use crate::error::{GeometryError, check_finite, check_finite3};

/// How a wall translates. Walls have infinite mass: their motion is prescribed, never
/// integrated from forces.
///
/// The wall's geometry as constructed is its geometry at the wall's clock time
/// ([`Wall::time`](crate::Wall::time), 0 unless set with
/// [`Wall::with_time`](crate::Wall::with_time)); moving the clock from `t0` to `t1` translates
/// it by `D(t1) - D(t0)`, where `D` is the displacement function below, and sets
/// [`Wall::velocity`](crate::Wall::velocity) to `D'(t1)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum WallMotion {
    /// No prescribed position: the wall moves with its current
    /// [`velocity`](crate::Wall::velocity), constant unless a hook changes it (at rest when it
    /// is zero). The default.
    #[default]
    Free,
    /// Constant `velocity` from time `start` until `end` (for ever when `None`), at rest
    /// before and after: `D(t) = velocity (clamp(t, start, end) - start)`.
    Linear {
        /// The velocity while moving.
        velocity: DVec3,
        /// When the motion starts.
        start: f64,
        /// When it stops, if ever.
        end: Option<f64>,
    },
    /// Sinusoidal oscillation `D(t) = amplitude sin(angular_frequency t + phase)`, along the
    /// direction of `amplitude`.
    Oscillation {
        /// Direction and amplitude of the displacement.
        amplitude: DVec3,
        /// Angular frequency (radians per unit time), `2 pi / period`.
        angular_frequency: f64,
        /// Phase at `t = 0` (radians).
        phase: f64,
    },
}

impl WallMotion {
    /// Checks the parameters. Errors name the field (`velocity`, `start`, `end`, `amplitude`,
    /// `angular_frequency`, `phase`).
    pub fn validate(&self) -> Result<(), GeometryError> {
        match *self {
            Self::Free => Ok(()),
            Self::Linear { velocity, start, end } => {
                check_finite3("velocity", velocity)?;
                check_finite("start", start)?;
                if let Some(e) = end {
                    check_finite("end", e)?;
                    if e < start {
                        return Err(GeometryError::invalid(
                            "end",
                            format!("must not precede start ({start}), got {e}"),
                        ));
                    }
                }
                Ok(())
            }
            Self::Oscillation { amplitude, angular_frequency, phase } => {
                check_finite3("amplitude", amplitude)?;
                check_finite("angular_frequency", angular_frequency)?;
                check_finite("phase", phase)?;
                Ok(())
            }
        }
    }

    /// The prescribed displacement `D(t)`, or `None` for [`WallMotion::Free`].
    pub fn displacement(&self, t: f64) -> Option<DVec3> {
        match *self {
            Self::Free => None,
            Self::Linear { velocity, start, end } => {
                let t = t.max(start);
                let t = end.map_or(t, |e| t.min(e));
                Some(velocity * (t - start))
            }
            Self::Oscillation { amplitude, angular_frequency, phase } => {
                Some(amplitude * (angular_frequency * t + phase).sin())
            }
        }
    }

    /// The prescribed velocity `D'(t)` (for [`WallMotion::Linear`] the velocity on
    /// `start <= t < end`, zero elsewhere), or `None` for [`WallMotion::Free`].
    pub fn velocity(&self, t: f64) -> Option<DVec3> {
        match *self {
            Self::Free => None,
            Self::Linear { velocity, start, end } => {
                let moving = t >= start && end.is_none_or(|e| t < e);
                Some(if moving { velocity } else { DVec3::ZERO })
            }
            Self::Oscillation { amplitude, angular_frequency, phase } => {
                Some(amplitude * (angular_frequency * (angular_frequency * t + phase).cos()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_and_velocity() {
        let m = WallMotion::Linear { velocity: DVec3::new(0.0, 0.0, -2.0), start: 1.0, end: Some(3.0) };
        assert_eq!(m.displacement(0.5), Some(DVec3::ZERO));
        assert_eq!(m.displacement(2.0), Some(DVec3::new(0.0, 0.0, -2.0)));
        assert_eq!(m.displacement(10.0), Some(DVec3::new(0.0, 0.0, -4.0)));
        assert_eq!(m.velocity(0.5), Some(DVec3::ZERO));
        assert_eq!(m.velocity(1.0), Some(DVec3::new(0.0, 0.0, -2.0)));
        assert_eq!(m.velocity(3.0), Some(DVec3::ZERO));
        let o = WallMotion::Oscillation { amplitude: DVec3::X * 0.1, angular_frequency: 2.0, phase: 0.5 };
        assert_eq!(o.displacement(0.25), Some(DVec3::X * (0.1 * 1f64.sin())));
        assert_eq!(o.velocity(0.25), Some(DVec3::X * (0.1 * (2.0 * 1f64.cos()))));
        assert_eq!(WallMotion::Free.displacement(1.0), None);
    }

    #[test]
    fn validation_names_the_field() {
        let bad = WallMotion::Linear { velocity: DVec3::X, start: 2.0, end: Some(1.0) };
        assert!(matches!(bad.validate(), Err(GeometryError::Invalid { field, .. }) if field == "end"));
        let bad = WallMotion::Oscillation { amplitude: DVec3::X, angular_frequency: f64::NAN, phase: 0.0 };
        assert!(matches!(bad.validate(), Err(GeometryError::NotFinite { field, .. }) if field == "angular_frequency"));
    }
}

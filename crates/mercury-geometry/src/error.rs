//! Validation errors of wall geometry and motion.

/// An invalid wall parameter. Every variant names the offending field (for example
/// `"normal"`, `"points[3]"`, `"profile"`), so a caller can report it as is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A number or vector component was NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NotFinite {
        /// The field.
        field: String,
        /// The value as given.
        value: String,
    },
    /// A direction (normal, axis) was the zero vector.
    #[error("{field} must be a non-zero vector, got {value}")]
    ZeroVector {
        /// The field.
        field: String,
        /// The value as given.
        value: String,
    },
    /// Any other violated requirement (too few points, points not in one plane, a polygon that
    /// is not convex, an empty solid, ...).
    #[error("{field}: {reason}")]
    Invalid {
        /// The field.
        field: String,
        /// What is required and what was found.
        reason: String,
    },
}

impl GeometryError {
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid { field: field.into(), reason: reason.into() }
    }
}

/// Checks that `x` is finite.
pub(crate) fn check_finite(field: &str, x: f64) -> Result<f64, GeometryError> {
    if x.is_finite() { Ok(x) } else { Err(GeometryError::NotFinite { field: field.into(), value: format!("{x}") }) }
}

/// Checks that every component of `v` is finite.
pub(crate) fn check_finite3(field: &str, v: glam::DVec3) -> Result<glam::DVec3, GeometryError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(GeometryError::NotFinite { field: field.into(), value: format!("({}, {}, {})", v.x, v.y, v.z) })
    }
}

/// Checks that every component of `v` is finite.
pub(crate) fn check_finite2(field: &str, v: glam::DVec2) -> Result<glam::DVec2, GeometryError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(GeometryError::NotFinite { field: field.into(), value: format!("({}, {})", v.x, v.y) })
    }
}

/// Directions whose length differs from 1 by no more than this are taken as unit vectors.
/// Normalising leaves an error of a few ulps (~1e-16); accepting those unchanged makes
/// normalisation idempotent, so unit vectors written to a restart file read back bit for bit.
const UNIT_TOL: f64 = 1e-14;

/// A normalised copy of a finite non-zero direction (and the length it was divided by). A
/// direction of unit length to within [`UNIT_TOL`] is returned unchanged.
pub(crate) fn unit3(field: &str, v: glam::DVec3) -> Result<(glam::DVec3, f64), GeometryError> {
    check_finite3(field, v)?;
    let len = v.length();
    if !(len > 0.0 && len.is_finite()) {
        return Err(GeometryError::ZeroVector { field: field.into(), value: format!("({}, {}, {})", v.x, v.y, v.z) });
    }
    if (len - 1.0).abs() <= UNIT_TOL { Ok((v, 1.0)) } else { Ok((v / len, len)) }
}

/// Two-dimensional [`unit3`].
pub(crate) fn unit2(field: &str, v: glam::DVec2) -> Result<(glam::DVec2, f64), GeometryError> {
    check_finite2(field, v)?;
    let len = v.length();
    if !(len > 0.0 && len.is_finite()) {
        return Err(GeometryError::ZeroVector { field: field.into(), value: format!("({}, {})", v.x, v.y) });
    }
    if (len - 1.0).abs() <= UNIT_TOL { Ok((v, 1.0)) } else { Ok((v / len, len)) }
}

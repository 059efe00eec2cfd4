//! The interface between the engine core and the contact laws: what a law sees of one
//! contact ([`ContactInput`]), what it remembers between steps ([`ContactHistory`]), and what
//! it returns ([`ContactOutput`]).
//!
//! A law is a pure function `(input, history) -> (output, new history)`, see
//! [`crate::PairLaw::compute`].

use glam::DVec3;

use crate::real::{Real, V3};

/// The kinematics of one contact, as the core measures it.
///
/// Frame: `normal` is the unit vector from partner `j` to particle `i` (for a wall, from the
/// wall to the particle). Relative velocities are those of `i` with respect to `j` at the
/// contact point, including rotation: with lever arms `a_i`, `a_j` (centre to contact
/// point distances), `v_rel = v_i + w_i x (-a_i n) - v_j - w_j x (a_j n)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactInput {
    /// Normal overlap `r_i + r_j - |x_i - x_j|` (may be slightly negative when the contact
    /// boundary is resolved within the step, or within the range of an adhesive law).
    pub overlap: f64,
    /// Unit normal from `j` to `i`.
    pub normal: DVec3,
    /// Normal relative velocity `v_rel . n` (negative while approaching).
    pub normal_velocity: f64,
    /// Tangential relative velocity at the contact point, `v_rel - (v_rel . n) n`.
    pub tangential_velocity: DVec3,
    /// Relative angular velocity `w_i - w_j` (drives rolling and torsion).
    pub angular_velocity: DVec3,
    /// Tangential relative velocity at the contact point that **advances the springs**: the
    /// contact points' relative displacement over the step divided by `dt` (velocity Verlet's
    /// half-step velocity `v(t + dt/2)`), in the frame of `tangential_velocity`. The dashpots
    /// see `tangential_velocity` (mercury's default integrator: the predicted end-of-step
    /// velocity); a spring advanced with that instead would not be the tangential displacement
    /// and would be damped numerically at the damping ratio `omega dt / 4`. Under MercuryDPM's
    /// scheme both are the half-step velocity; for a law evaluated on its own, set it equal to
    /// `tangential_velocity`.
    pub spring_velocity: DVec3,
    /// Relative angular velocity that advances the rolling and torsion springs (the half-step
    /// `w_i - w_j`, see `spring_velocity`).
    pub spring_angular_velocity: DVec3,
    /// Effective radius `r_i r_j / (r_i + r_j)` (`r_i` against a wall).
    pub radius: f64,
    /// Effective mass `m_i m_j / (m_i + m_j)` (`m_i` against a wall or fixed particle).
    pub mass: f64,
    /// Time step.
    pub dt: f64,
    /// Resolve the contact boundary within the step (mercury's default integrator; see
    /// [`crate::LinearViscoelastic::window_force`]). `false` reproduces MercuryDPM.
    pub window: bool,
}

/// What a contact remembers between steps. Zero (the default) for a new contact; dropped
/// when the contact ends (MercuryDPM deletes interactions not refreshed in a step).
///
/// Springs are stored as the displacement vectors of Luding (2008): the force of a spring
/// is `-k * spring` (sliding) on `i`. Laws keep the sliding and rolling springs in the
/// current tangent plane and the torsion spring along the current normal.
///
/// Swapping the roles of `i` and `j` (normal `-n`, relative velocities and `w_i - w_j`
/// negated) maps the history to [`ContactHistory::reversed`]: the sliding and torsion springs
/// change sign, the rolling spring does **not** (the rolling velocity
/// `-2R* n x (w_i - w_j)` is invariant under the swap, as in MercuryDPM's `reverseHistory`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactHistory {
    /// Tangential (sliding) spring, in the tangent plane.
    pub sliding: DVec3,
    /// Rolling spring, in the tangent plane.
    pub rolling: DVec3,
    /// Torsion spring, along the normal.
    pub torsion: DVec3,
    /// Largest overlap reached so far (plastic laws).
    pub max_overlap: f64,
    /// Whether the pair has been in contact (irreversible adhesion acts only after first
    /// contact).
    pub bonded: bool,
}

impl ContactHistory {
    /// The history of the same contact seen from the other particle (`i` and `j` swapped):
    /// sliding and torsion springs negated, rolling spring, maximum overlap and bond kept.
    #[must_use]
    pub fn reversed(&self) -> Self {
        Self { sliding: -self.sliding, torsion: -self.torsion, ..*self }
    }
}

/// What a law returns for one contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactOutput {
    /// Normal force on `i` along `n`, positive when repulsive (adhesion makes it negative).
    pub normal_force: f64,
    /// Tangential force on `i` (the core adds its lever-arm torques `-a_i n x F_t` on `i`
    /// and `-a_j n x F_t` on `j`).
    pub tangential_force: DVec3,
    /// Pure torque on `i` from rolling and torsion resistance; `j` receives its negative.
    pub torque: DVec3,
    /// Elastic energy stored in the contact after the step: normal spring, sliding, rolling
    /// and torsion springs, and the adhesive potential (negative while bonded).
    pub elastic_energy: f64,
}

/// Which parts of the general contact machinery a pair law uses; the core uses this to
/// skip what a scene does not need (history storage, rotation, torques).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LawFeatures {
    /// Produces tangential force (needs contact-point velocities with rotation).
    pub tangential: bool,
    /// Produces rolling or torsion torques.
    pub rolling_or_torsion: bool,
    /// Stores history between steps.
    pub history: bool,
}

impl LawFeatures {
    /// The union of two feature sets.
    pub fn union(self, o: Self) -> Self {
        Self {
            tangential: self.tangential || o.tangential,
            rolling_or_torsion: self.rolling_or_torsion || o.rolling_or_torsion,
            history: self.history || o.history,
        }
    }

    /// Whether particles' rotation must be integrated.
    pub fn needs_rotation(self) -> bool {
        self.tangential || self.rolling_or_torsion
    }
}

/// The kinematics of one contact per lane ([`ContactInput`] over [`Real`]): what the laws'
/// formulas read. `dt` and `window` are the same for every lane.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics<R: Real> {
    /// Normal overlap.
    pub overlap: R,
    /// Unit normal from `j` to `i`.
    pub normal: V3<R>,
    /// Normal relative velocity.
    pub normal_velocity: R,
    /// Tangential relative velocity at the contact point (seen by the dashpots).
    pub tangential_velocity: V3<R>,
    /// Relative angular velocity (seen by the dashpots).
    pub angular_velocity: V3<R>,
    /// Tangential relative velocity advancing the springs.
    pub spring_velocity: V3<R>,
    /// Relative angular velocity advancing the rolling and torsion springs.
    pub spring_angular_velocity: V3<R>,
    /// Effective radius.
    pub radius: R,
    /// Effective mass.
    pub mass: R,
    /// Time step.
    pub dt: R,
    /// Resolve the contact boundary within the step.
    pub window: bool,
}

impl From<&ContactInput> for Kinematics<f64> {
    #[inline(always)]
    fn from(i: &ContactInput) -> Self {
        Self {
            overlap: i.overlap,
            normal: i.normal.into(),
            normal_velocity: i.normal_velocity,
            tangential_velocity: i.tangential_velocity.into(),
            angular_velocity: i.angular_velocity.into(),
            spring_velocity: i.spring_velocity.into(),
            spring_angular_velocity: i.spring_angular_velocity.into(),
            radius: i.radius,
            mass: i.mass,
            dt: i.dt,
            window: i.window,
        }
    }
}

/// A contact's history per lane ([`ContactHistory`] over [`Real`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Springs<R: Real> {
    /// Sliding spring.
    pub sliding: V3<R>,
    /// Rolling spring.
    pub rolling: V3<R>,
    /// Torsion spring.
    pub torsion: V3<R>,
    /// Largest overlap so far (plastic laws).
    pub max_overlap: R,
    /// Whether the pair has been in contact (irreversible adhesion).
    pub bonded: R::Bool,
}

impl<R: Real> Default for Springs<R> {
    #[inline(always)]
    fn default() -> Self {
        Self {
            sliding: V3::zero(),
            rolling: V3::zero(),
            torsion: V3::zero(),
            max_overlap: R::zero(),
            bonded: <R::Bool as crate::Mask>::splat(false),
        }
    }
}

impl From<&ContactHistory> for Springs<f64> {
    #[inline(always)]
    fn from(h: &ContactHistory) -> Self {
        Self {
            sliding: h.sliding.into(),
            rolling: h.rolling.into(),
            torsion: h.torsion.into(),
            max_overlap: h.max_overlap,
            bonded: h.bonded,
        }
    }
}

impl From<Springs<f64>> for ContactHistory {
    #[inline(always)]
    fn from(s: Springs<f64>) -> Self {
        Self {
            sliding: s.sliding.into(),
            rolling: s.rolling.into(),
            torsion: s.torsion.into(),
            max_overlap: s.max_overlap,
            bonded: s.bonded,
        }
    }
}

/// What a law returns per lane ([`ContactOutput`] over [`Real`], without the energy).
#[derive(Debug, Clone, Copy)]
pub struct Forces<R: Real> {
    /// Normal force on `i` along `n` (positive repulsive).
    pub normal_force: R,
    /// Tangential force on `i`.
    pub tangential_force: V3<R>,
    /// Pure torque on `i` (rolling, torsion); `j` receives its negative.
    pub torque: V3<R>,
}

impl<R: Real> Kinematics<R> {
    /// Lane `l` as one contact.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Kinematics<f64> {
        Kinematics {
            overlap: self.overlap.lane(l),
            normal: self.normal.lane(l).into(),
            normal_velocity: self.normal_velocity.lane(l),
            tangential_velocity: self.tangential_velocity.lane(l).into(),
            angular_velocity: self.angular_velocity.lane(l).into(),
            spring_velocity: self.spring_velocity.lane(l).into(),
            spring_angular_velocity: self.spring_angular_velocity.lane(l).into(),
            radius: self.radius.lane(l),
            mass: self.mass.lane(l),
            dt: self.dt.lane(l),
            window: self.window,
        }
    }
}

impl<R: Real> Springs<R> {
    /// Lane `l` as one contact's history.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Springs<f64> {
        Springs {
            sliding: self.sliding.lane(l).into(),
            rolling: self.rolling.lane(l).into(),
            torsion: self.torsion.lane(l).into(),
            max_overlap: self.max_overlap.lane(l),
            bonded: crate::Mask::lane(self.bonded, l),
        }
    }

    /// One history per lane.
    #[inline(always)]
    pub fn from_lanes(get: impl Fn(usize) -> Springs<f64>) -> Self {
        Self {
            sliding: V3::from_fn(|l| get(l).sliding.into()),
            rolling: V3::from_fn(|l| get(l).rolling.into()),
            torsion: V3::from_fn(|l| get(l).torsion.into()),
            max_overlap: R::from_fn(|l| get(l).max_overlap),
            bonded: <R::Bool as crate::Mask>::from_fn(|l| get(l).bonded),
        }
    }
}

impl<R: Real> Forces<R> {
    /// One result per lane.
    #[inline(always)]
    pub fn from_lanes(get: impl Fn(usize) -> Forces<f64>) -> Self {
        Self {
            normal_force: R::from_fn(|l| get(l).normal_force),
            tangential_force: V3::from_fn(|l| get(l).tangential_force.into()),
            torque: V3::from_fn(|l| get(l).torque.into()),
        }
    }
}

/// Which parts of [`ContactHistory`] a law keeps between steps (the core stores only these).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HistoryLayout {
    /// The sliding spring.
    pub sliding: bool,
    /// The rolling spring.
    pub rolling: bool,
    /// The torsion spring.
    pub torsion: bool,
    /// The largest overlap (plastic laws).
    pub max_overlap: bool,
    /// The bond (irreversible adhesion).
    pub bonded: bool,
}

impl HistoryLayout {
    /// The union of two layouts.
    pub fn union(self, o: Self) -> Self {
        Self {
            sliding: self.sliding || o.sliding,
            rolling: self.rolling || o.rolling,
            torsion: self.torsion || o.torsion,
            max_overlap: self.max_overlap || o.max_overlap,
            bonded: self.bonded || o.bonded,
        }
    }

    /// Whether any part is kept.
    pub fn any(self) -> bool {
        self.sliding || self.rolling || self.torsion || self.max_overlap || self.bonded
    }
}

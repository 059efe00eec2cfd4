//! The scene file's schema: what a `SCENE.toml` may contain, as serde types.
//!
//! Every table refuses unknown keys (`deny_unknown_fields`). Laws and shapes are flat tables
//! with a `law` / `kind` key and optional parameters; which parameters a law or shape takes is
//! checked by the builder ([`super::build`]), whose errors list the accepted ones.

use glam::DVec3;
use serde::{Deserialize, Deserializer};

/// A vector written `[x, y]` (z = 0, for 2D scenes) or `[x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vector(pub DVec3);

impl<'de> Deserialize<'de> for Vector {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        match v.as_slice() {
            [x, y] => Ok(Self(DVec3::new(*x, *y, 0.0))),
            [x, y, z] => Ok(Self(DVec3::new(*x, *y, *z))),
            _ => Err(serde::de::Error::invalid_length(v.len(), &"2 or 3 numbers, [x, y] or [x, y, z]")),
        }
    }
}

/// The whole scene file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Run name: the output files are `NAME.data`, `NAME.ene`, ...
    pub name: String,
    /// 2 (disks) or 3 (spheres).
    pub dimension: u8,
    /// Dimension of the particles' mass and inertia when it differs from the scene's
    /// (MercuryDPM's FreeFallSelfTest: spheres in a 2D scene).
    pub particle_dimension: Option<u8>,
    /// The domain box and its boundaries.
    pub domain: DomainDef,
    /// Gravity (default zero): a vector, or `{ magnitude = g, tilt = theta }` for a chute
    /// inclined by `theta` degrees: `g (sin theta, 0, -cos theta)` (flow along +x).
    pub gravity: Option<GravityDef>,
    /// What happens to a non-fixed particle leaving the domain along a non-periodic axis:
    /// `"error"` (default: the run stops), `"delete"` (an outflow) or `"ignore"`.
    pub escape: Option<EscapeName>,
    /// Time step: a number > 0, or `"auto"` (the engine picks t_c/50 of the shortest
    /// contact and prints it).
    pub time_step: TimeStepDef,
    /// Final simulated time (>= 0).
    pub tmax: f64,
    /// Time integrator (default `velocity-verlet`).
    pub integrator: Option<IntegratorName>,
    /// Seed of the simulation's random generator.
    pub seed: Option<u64>,
    /// Materials and their contact laws; particles and walls name them.
    #[serde(default)]
    pub species: Vec<SpeciesDef>,
    /// Laws of species pairs set explicitly instead of mixed.
    #[serde(default)]
    pub pair: Vec<PairDef>,
    /// Walls, in order (wall `i` is `j = -(i + 1)` in `.fstat`).
    #[serde(default)]
    pub wall: Vec<WallDef>,
    /// Single particles, added first, in order.
    #[serde(default)]
    pub particle: Vec<ParticleDef>,
    /// Regular lattices of particles, added after the single particles.
    #[serde(default)]
    pub lattice: Vec<LatticeDef>,
    /// Random non-overlapping fills, added last.
    #[serde(default)]
    pub random_fill: Vec<RandomFillDef>,
    /// Regular rows of particles with radii from the simulation's generator (the seed's
    /// hourglass fill), added after the random fills.
    #[serde(default)]
    pub row_fill: Vec<RowFillDef>,
    /// Concentric rings of particles in layers (the seed's 3D hourglass fill), added after the
    /// row fills.
    #[serde(default)]
    pub ring_fill: Vec<RingFillDef>,
    /// Disordered layers of fixed particles (rough chute bases), added after the ring fills.
    #[serde(default)]
    pub rough_base: Vec<RoughBaseDef>,
    /// Insertion boundaries: particles inserted without overlaps into a region, at the start
    /// (after every other particle) and/or during the run.
    #[serde(default)]
    pub insertion: Vec<InsertionDef>,
    /// Deletion boundaries: particles removed beyond a plane or inside a box.
    #[serde(default)]
    pub deletion: Vec<DeletionDef>,
    /// Walls that become an infinite plane at a given time (the hourglass bottom that drops).
    #[serde(default)]
    pub wall_change: Vec<WallChangeDef>,
    /// Changes of a species' law at a given time.
    #[serde(default)]
    pub species_change: Vec<SpeciesChangeDef>,
    /// Output files and their intervals.
    #[serde(default)]
    pub output: OutputDef,
    /// A time-averaged depth profile written to `NAME.profile` (the `chute` driver's).
    pub profile: Option<ProfileDef>,
    /// Chosen particles' state every N steps, written to `NAME.track`.
    pub track: Option<TrackDef>,
}

/// `[track]`: the particles with these `ids` (position, velocity, angular velocity, force)
/// every `every` steps (default: the `.data` interval) and at the end, to `NAME.track`
/// (`mercury_io::track`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackDef {
    /// Particle ids (in the order the scene adds particles, from 0).
    pub ids: Vec<u64>,
    /// Steps between records (>= 1).
    pub every: Option<u64>,
}

/// `[profile]`: from `from` on, every `interval` (at the end of the first step at or after
/// the sample time, as the `chute` driver does) the depth profile along `axis` (solid
/// fraction, density, velocity, kinetic + contact stress in `bins` bins over `[min, max]`) is
/// added to a time average, written to `NAME.profile` at the end of a run that took at least
/// one sample. A run continued from a restart averages the samples after the restart only.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileDef {
    /// The depth axis.
    pub axis: Axis,
    /// Lower end along `axis`.
    pub min: f64,
    /// Upper end (> `min`).
    pub max: f64,
    /// Number of bins (>= 1).
    pub bins: u64,
    /// Cross-section normal to `axis` (default: the domain's).
    pub area: Option<f64>,
    /// Whether fixed particles count in solid fraction, density and velocity (default false).
    pub include_fixed: Option<bool>,
    /// Start of the average (default 0).
    pub from: Option<f64>,
    /// Time between samples (> 0).
    pub interval: f64,
}

/// `gravity = { magnitude = g, tilt = theta }`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TiltedGravity {
    /// |g| (>= 0).
    pub magnitude: f64,
    /// Inclination theta in degrees, in [0, 90].
    pub tilt: f64,
}

/// Gravity: a vector or a tilt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GravityDef {
    /// `[gx, gy, gz]`.
    Vector(Vector),
    /// `{ magnitude, tilt }`.
    Tilted(TiltedGravity),
}

impl<'de> Deserialize<'de> for GravityDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = GravityDef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a vector [x, y] / [x, y, z] or a table { magnitude, tilt }")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<GravityDef, A::Error> {
                Vector::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(GravityDef::Vector)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<GravityDef, A::Error> {
                TiltedGravity::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(GravityDef::Tilted)
            }
        }
        d.deserialize_any(V)
    }
}

/// Escape policies by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EscapeName {
    /// Stop the run with an error naming the particle.
    Error,
    /// Delete the particle.
    Delete,
    /// Do nothing.
    Ignore,
}

/// Time integrators by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorName {
    /// mercury's default velocity Verlet.
    VelocityVerlet,
    /// MercuryDPM's and LAMMPS' half-step velocity Verlet.
    VelocityVerletHalfStep,
    /// First-order symplectic Euler.
    SymplecticEuler,
    /// Forest & Ruth's fourth-order symplectic scheme.
    ForestRuth,
}

/// A time step: a number, or `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStepDef {
    /// This value.
    Value(f64),
    /// Chosen by the engine from the contact times.
    Auto,
}

impl<'de> Deserialize<'de> for TimeStepDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = TimeStepDef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number > 0 or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<TimeStepDef, E> {
                Ok(TimeStepDef::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<TimeStepDef, E> {
                Ok(TimeStepDef::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<TimeStepDef, E> {
                Ok(TimeStepDef::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<TimeStepDef, E> {
                if v == "auto" {
                    Ok(TimeStepDef::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// Coordinate axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// x
    X,
    /// y
    Y,
    /// z
    Z,
}

/// `[domain]`: the box, periodic axes, Lees-Edwards.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainDef {
    /// Lower corner.
    pub min: Vector,
    /// Upper corner.
    pub max: Vector,
    /// Periodic axes, e.g. `["x", "y"]` (default none).
    pub periodic: Option<Vec<Axis>>,
    /// Lees-Edwards shear: x and y periodic, the image above moves in x at this velocity.
    pub lees_edwards_velocity: Option<f64>,
}

/// `[[species]]`: a material.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesDef {
    /// Name, referenced by particles and walls.
    pub name: String,
    /// Mass per volume (spheres) or per area (disks), > 0.
    pub density: f64,
    /// The normal contact law.
    pub normal: NormalDef,
    /// Sliding friction (default none).
    pub friction: Option<FrictionDef>,
    /// Rolling resistance (default none); its coefficient uses the lever arm 2R* (see
    /// [`SpinDef::coefficient`]).
    pub rolling: Option<SpinDef>,
    /// Torsion resistance (default none); lever arm 2R* as rolling.
    pub torsion: Option<SpinDef>,
    /// Adhesion (default none).
    pub adhesion: Option<AdhesionDef>,
}

/// `[[pair]]`: the law between two species. It starts from the mixed law of the two (the
/// harmonic means of their parameters) and changes what it names: a part given without
/// `law` (or with the mixed part's own law) changes only the keys it lists, a part given
/// with another law replaces that part (and needs its keys), a part not given keeps the
/// mixed one. Parts whose laws are of different kinds do not mix and must be given.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairDef {
    /// The two species' names.
    pub species: [String; 2],
    /// The normal contact law (`radius` calibrates for two particles of that radius, one of
    /// each species); default the mixed one.
    pub normal: Option<NormalDef>,
    /// Sliding friction (default the mixed one; `law = "none"` for none).
    pub friction: Option<FrictionDef>,
    /// Rolling resistance (default the mixed one; `coefficient = 0` for none); its
    /// coefficient uses the lever arm 2R* (see [`SpinDef::coefficient`]).
    pub rolling: Option<SpinDef>,
    /// Torsion resistance (default the mixed one; `coefficient = 0` for none); lever arm 2R*
    /// as rolling.
    pub torsion: Option<SpinDef>,
    /// Adhesion (default the mixed one; `law = "none"` for none).
    pub adhesion: Option<AdhesionDef>,
}

/// Normal laws by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NormalLaw {
    /// Linear spring-dashpot.
    Linear,
    /// Hertz with a restitution-calibrated dashpot.
    Hertz,
    /// Luding's elasto-plastic law.
    LinearPlastic,
    /// Walton and Braun's law (constant unloading stiffness).
    WaltonBraun,
}

/// `normal = { law = ..., ... }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalDef {
    /// The law (required for a species; a `[[pair]]` table without it changes the mixed law).
    pub law: Option<NormalLaw>,
    /// Linear: spring constant k.
    pub stiffness: Option<f64>,
    /// Linear, plastic: dashpot constant gamma.
    pub dissipation: Option<f64>,
    /// Linear: collision time t_c (with `restitution`).
    pub collision_time: Option<f64>,
    /// Linear (with `collision_time`), Hertz: restitution coefficient.
    pub restitution: Option<f64>,
    /// Linear with `collision_time`: radius of two equal particles of this species whose
    /// collision has that time and restitution.
    pub radius: Option<f64>,
    /// Linear with `collision_time`: the reduced mass of the calibration pair instead.
    pub reduced_mass: Option<f64>,
    /// Hertz: Young's modulus E.
    pub youngs_modulus: Option<f64>,
    /// Hertz: Poisson ratio nu.
    pub poisson_ratio: Option<f64>,
    /// Plastic: loading stiffness k1.
    pub loading_stiffness: Option<f64>,
    /// Plastic: (maximum) unloading stiffness k2.
    pub unloading_stiffness: Option<f64>,
    /// Plastic: cohesion stiffness kc.
    pub cohesion_stiffness: Option<f64>,
    /// Plastic: penetration depth (relative to the radius) at which k2 is reached.
    pub max_penetration: Option<f64>,
}

/// Sliding friction laws by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionLaw {
    /// No sliding friction (a `[[pair]]` table switching the mixed friction off).
    None,
    /// Cundall-Strack: a tangential spring and dashpot capped by Coulomb.
    Sliding,
    /// A tangential dashpot capped by Coulomb (no spring).
    Viscous,
    /// Mindlin's no-slip stiffness (with a Hertz normal law).
    Mindlin,
}

/// `friction = { law = ..., ... }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionDef {
    /// The law (required for a species; a `[[pair]]` table without it changes the mixed law).
    pub law: Option<FrictionLaw>,
    /// Sliding: tangential spring constant k_t.
    pub stiffness: Option<f64>,
    /// Sliding, with a linear normal law: k_t as this multiple of its stiffness k (instead of
    /// `stiffness`; Silbert's chute: 2/7 = 0.2857142857142857).
    pub stiffness_ratio: Option<f64>,
    /// Sliding, viscous, Mindlin: tangential dashpot constant.
    pub dissipation: Option<f64>,
    /// Mindlin: effective shear modulus G* (omit it and `dissipation` to derive both from the
    /// Hertz material).
    pub shear_modulus: Option<f64>,
    /// Coulomb coefficient mu (required for a species).
    pub coefficient: Option<f64>,
    /// Static coefficient (>= `coefficient`; default `coefficient`).
    pub static_coefficient: Option<f64>,
}

/// `rolling = { ... }` / `torsion = { ... }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpinDef {
    /// Spring constant (default 0).
    pub stiffness: Option<f64>,
    /// Dashpot constant (default 0).
    pub dissipation: Option<f64>,
    /// Coulomb-like coefficient (required for a species). **Lever arm 2R\*** (`R* = R1 R2 /
    /// (R1 + R2)`, `R` on a wall), as MercuryDPM's `FrictionInteraction`: the torque is capped
    /// at `coefficient F_n 2R*`, half the coefficient of the common `torque / (R F_n)`
    /// definition with the rolling radius `R = R*` (twice this value for a sphere on a wall;
    /// the same for two equal spheres with `R` their radius).
    pub coefficient: Option<f64>,
}

/// Adhesion laws by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AdhesionLaw {
    /// No adhesion (a `[[pair]]` table switching the mixed adhesion off).
    None,
    /// Linear, reversible.
    Reversible,
    /// Linear, acting after first contact.
    Irreversible,
    /// Linear JKR-type with pull-off force 1.5 pi w R*.
    Jkr,
}

/// `adhesion = { law = ..., ... }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdhesionDef {
    /// The law (required for a species; a `[[pair]]` table without it changes the mixed law).
    pub law: Option<AdhesionLaw>,
    /// Linear: maximum adhesive force.
    pub max_force: Option<f64>,
    /// Linear: adhesive stiffness.
    pub stiffness: Option<f64>,
    /// JKR: surface energy w.
    pub surface_energy: Option<f64>,
    /// JKR: reach delta_c.
    pub reach: Option<f64>,
}

/// Wall shapes by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallKind {
    /// The plane `normal . r = position` (or through `point`), `normal` into the wall.
    Infinite,
    /// A convex polyhedron: the intersection of `planes` (normals into the wall).
    Polyhedron,
    /// The solid box `[min, max]`.
    Cuboid,
    /// The closed prism through the convex polygon `points` (optional `axis`).
    Prism,
    /// The open prism along the convex chain `points` (optional `axis`).
    OpenPrism,
    /// A cylindrical container (particles inside): `origin`, `axis`, `radius`.
    Cylinder,
    /// A solid rod (particles outside): `origin`, `axis`, `radius`.
    Rod,
    /// A solid cone: `origin`, `axis`, `radius`, `height`.
    Cone,
    /// A funnel (particles inside): `origin`, `axis`, `outlet = [r, z]`, `rim = [r, z]`.
    Funnel,
    /// A profile of (r, z) `points` revolved about `axis` (open chain, or `closed = true`).
    Axisymmetric,
    /// A triangle mesh from a `file` (`.stl`, binary or ASCII, or `.obj`; relative to the scene
    /// file), optionally `scale`d, `rotate`d about the origin and `translate`d (in that order),
    /// one-sided (particles on the side of the facet normals) unless `two_sided = true`.
    Mesh,
}

/// `rotate = { axis = [x, y, z], degrees = a }` of a mesh wall: a rotation about the origin.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationDef {
    /// The axis (any non-zero length).
    pub axis: Vector,
    /// The angle in degrees (right-handed about the axis).
    pub degrees: f64,
}

/// `planes = [{ normal = ..., point = ... }, ...]` of a polyhedron.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneDef {
    /// Normal pointing into the wall.
    pub normal: Vector,
    /// A point of the plane.
    pub point: Vector,
}

/// `half_planes = [{ normal = [r, z], point = [r, z] }, ...]` of an axisymmetric wall.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfPlaneDef {
    /// Normal in the (r, z) plane, pointing into the wall.
    pub normal: [f64; 2],
    /// A point of the line, `[r, z]`.
    pub point: [f64; 2],
}

/// Prescribed wall motions by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionKind {
    /// Constant `velocity` from `start` (default 0) until `end` (default never).
    Linear,
    /// `amplitude sin(angular_frequency t + phase)`.
    Oscillation,
}

/// `motion = { kind = ..., ... }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionDef {
    /// The kind.
    pub kind: MotionKind,
    /// Linear: velocity.
    pub velocity: Option<Vector>,
    /// Linear: start time.
    pub start: Option<f64>,
    /// Linear: end time.
    pub end: Option<f64>,
    /// Oscillation: amplitude vector.
    pub amplitude: Option<Vector>,
    /// Oscillation: angular frequency (rad per unit time).
    pub angular_frequency: Option<f64>,
    /// Oscillation: phase at t = 0 (rad).
    pub phase: Option<f64>,
}

/// `[[wall]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallDef {
    /// The shape.
    pub kind: WallKind,
    /// Species name (default: the first species).
    pub species: Option<String>,
    /// Infinite: normal into the wall.
    pub normal: Option<Vector>,
    /// Infinite: `normal . r = position`.
    pub position: Option<f64>,
    /// Infinite: a point of the plane (instead of `position`).
    pub point: Option<Vector>,
    /// Cuboid: lower corner.
    pub min: Option<Vector>,
    /// Cuboid: upper corner.
    pub max: Option<Vector>,
    /// Polyhedron: the planes.
    pub planes: Option<Vec<PlaneDef>>,
    /// Prism, open prism: the points.
    pub points: Option<Vec<Vector>>,
    /// Prisms (optional) and axisymmetric walls: axis.
    pub axis: Option<Vector>,
    /// Axisymmetric walls: a point on the axis (z = 0 of the profile).
    pub origin: Option<Vector>,
    /// Cylinder, rod, cone: radius.
    pub radius: Option<f64>,
    /// Cone: height of the apex.
    pub height: Option<f64>,
    /// Funnel: outlet circle `[r, z]`.
    pub outlet: Option<[f64; 2]>,
    /// Funnel: rim circle `[r, z]`.
    pub rim: Option<[f64; 2]>,
    /// Axisymmetric: the profile's `[r, z]` points.
    pub profile: Option<Vec<[f64; 2]>>,
    /// Axisymmetric: close the profile polygon (default false: an open chain).
    pub closed: Option<bool>,
    /// Axisymmetric: the profile as half-planes `[{ normal = [r, z], point = [r, z] }, ...]`
    /// (normals into the wall) instead of `profile`: the solid is their intersection, which
    /// may be unbounded (a plate with a hole: r >= D/2 between two heights).
    pub half_planes: Option<Vec<HalfPlaneDef>>,
    /// Mesh: the file (`.stl` or `.obj`), relative to the scene file's folder.
    pub file: Option<String>,
    /// Mesh: uniform scale of the file's coordinates (default 1; 0.001 for millimetres).
    pub scale: Option<f64>,
    /// Mesh: rotation about the origin, after scaling.
    pub rotate: Option<RotationDef>,
    /// Mesh: translation, after rotating.
    pub translate: Option<Vector>,
    /// Mesh: act on both sides of the triangles (default false: the facet-normal side only).
    pub two_sided: Option<bool>,
    /// Constant velocity of a free wall.
    pub velocity: Option<Vector>,
    /// Prescribed translation.
    pub motion: Option<MotionDef>,
    /// Constant angular velocity (about `pivot`).
    pub angular_velocity: Option<Vector>,
    /// Pivot of the rotation (default the origin).
    pub pivot: Option<Vector>,
    /// The wall exists from this time on.
    pub active_from: Option<f64>,
    /// The wall exists until this time.
    pub active_until: Option<f64>,
}

/// `[[particle]]`: one particle.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleDef {
    /// Centre.
    pub position: Vector,
    /// Radius > 0.
    pub radius: f64,
    /// Species name (default: the first species).
    pub species: Option<String>,
    /// Velocity (default zero).
    pub velocity: Option<Vector>,
    /// Angular velocity (default zero).
    pub angular_velocity: Option<Vector>,
    /// Fixed in space (default false).
    pub fixed: Option<bool>,
    /// User value written in the `.data` file's info column (default: the species index).
    pub xi: Option<f64>,
}

/// `[[lattice]]`: particles on a regular grid inside a box.
///
/// `counts[a]` points along axis `a`, evenly spaced strictly inside `[min, max]`: spacing
/// `(max - min) / (counts + 1)`, point `i` at `min + spacing (i + 1)`; x varies slowest, z
/// fastest; at most `limit` particles.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeDef {
    /// Lower corner of the box.
    pub min: Vector,
    /// Upper corner of the box.
    pub max: Vector,
    /// Points per axis, `[nx, ny]` (2D) or `[nx, ny, nz]`.
    pub counts: Vec<u64>,
    /// Radius of every particle.
    pub radius: f64,
    /// Species name (default: the first species).
    pub species: Option<String>,
    /// At most this many particles.
    pub limit: Option<u64>,
    /// Velocity of every particle (default zero).
    pub velocity: Option<Vector>,
    /// Random velocities: each component uniform in `[-a, a]`.
    pub random_velocity: Option<f64>,
    /// Seed of the random velocities (default 0).
    pub seed: Option<u64>,
    /// Subtract the mean velocity of the lattice's particles (default false).
    pub subtract_mean_velocity: Option<bool>,
}

/// `[[random_fill]]`: particles at random, non-overlapping positions inside a box.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomFillDef {
    /// Lower corner of the region (particles lie entirely inside).
    pub min: Vector,
    /// Upper corner.
    pub max: Vector,
    /// Number of particles.
    pub count: u64,
    /// Radius of every particle (or `radius_min` and `radius_max`).
    pub radius: Option<f64>,
    /// Radii uniform in `[radius_min, radius_max]`.
    pub radius_min: Option<f64>,
    /// See `radius_min`.
    pub radius_max: Option<f64>,
    /// Species name (default: the first species).
    pub species: Option<String>,
    /// Seed of the positions (default 0).
    pub seed: Option<u64>,
    /// Velocity of every particle (default zero).
    pub velocity: Option<Vector>,
    /// Tries per particle before giving up (default 1000).
    pub max_attempts: Option<u64>,
}

/// `[[row_fill]]`: rows of particles as the seed's `HourGlass2DDemo` places them. Row `k`
/// starts at `start + k row_step` (added up step by step); along a row the position advances
/// by `step` while its coordinate on the axis of `step` (which must be along x, y or z) is
/// `< row_end`. Whole rows are added until more than `count` particles are placed. Each
/// radius is uniform in `[radius_min, radius_max]`, drawn from the simulation's generator
/// (`seed`), one per particle in placement order. With `escape = "error"` (the default)
/// every particle must lie inside the domain; otherwise rows may stack above it and fall in.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RowFillDef {
    /// Centre of the first particle.
    pub start: Vector,
    /// Step along a row (along one axis).
    pub step: Vector,
    /// Step from one row's start to the next.
    pub row_step: Vector,
    /// A row ends before its coordinate along `step` reaches this value.
    pub row_end: f64,
    /// Rows are added until more than this many particles are placed.
    pub count: u64,
    /// Smallest radius.
    pub radius_min: f64,
    /// Largest radius.
    pub radius_max: f64,
    /// Species name (default: the first species).
    pub species: Option<String>,
}

/// `[[ring_fill]]`: layers of concentric rings about a vertical axis, as the seed's
/// `HourGlass3DDemo` places them. Layer `k` is at `z = z_start + k z_step` (added up); in a
/// layer the ring radius starts at `ring_radius` and drops by `ring_step` while it is > 0;
/// a ring of radius rho holds `max(1, floor(2 pi rho / spacing))` particles at angles
/// `2 pi j / n`. Whole layers are added until more than `count` particles are placed. Per
/// particle, from the simulation's generator: the radius (uniform in `[radius_min,
/// radius_max]`), then each velocity component whose `velocity_min` and `velocity_max`
/// differ, `min + (max - min) u`, in x, y, z order.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingFillDef {
    /// The axis' `[x, y]`.
    pub centre: [f64; 2],
    /// Height of the first layer.
    pub z_start: f64,
    /// Height between layers (> 0).
    pub z_step: f64,
    /// Radius of the outer ring.
    pub ring_radius: f64,
    /// Radius between rings (> 0).
    pub ring_step: f64,
    /// Arc length between the particles of a ring (> 0).
    pub spacing: f64,
    /// Layers are added until more than this many particles are placed.
    pub count: u64,
    /// Smallest radius.
    pub radius_min: f64,
    /// Largest radius.
    pub radius_max: f64,
    /// Lower ends of the random velocity components (default zero).
    pub velocity_min: Option<Vector>,
    /// Upper ends (default zero).
    pub velocity_max: Option<Vector>,
    /// Species name (default: the first species).
    pub species: Option<String>,
}

/// `[[rough_base]]`: a disordered layer of fixed particles at height `z` (MercuryDPM's
/// `MONOLAYER_DISORDERED` chute bottom, as the `chute` driver builds it): positions uniform
/// in `[min, max]` (x, y) from the simulation's generator (`seed`), each kept when it does
/// not overlap one already placed (periodic images along the domain's periodic axes, with the
/// region's lengths as periods), until `max_failed` draws in a row fail.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughBaseDef {
    /// Lower corner `[x, y]` of the region.
    pub min: [f64; 2],
    /// Upper corner `[x, y]`.
    pub max: [f64; 2],
    /// Height of the particle centres.
    pub z: f64,
    /// Radius of every base particle.
    pub radius: f64,
    /// Failed draws in a row that end the layer (default 500).
    pub max_failed: Option<u32>,
    /// Species name (default: the first species).
    pub species: Option<String>,
}

/// Insertion regions by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InsertionKind {
    /// The box `[min, max]`.
    Box,
    /// A frustum about the z axis through `centre`: `bottom_radius` at `z = centre.z`,
    /// `top_radius` at `centre.z + height` (a cylinder when equal).
    Hopper,
}

/// `[[insertion]]`: an insertion boundary (MercuryDPM's `InsertionBoundary`). Particles lie
/// entirely inside the region and overlap neither particles nor active walls; each is drawn
/// (radius, then position) from the simulation's generator up to `max_failed` times.
/// Insertion happens once when the scene is built (`at_start`, after every other particle)
/// and before each time step (`during_run`) while fewer than `count` are inserted and the time
/// is before `until`; with a `rate`, `rate` particles per unit time from `start`. After a
/// restart an insertion with a `count` counts as complete (as the `hopper` driver does).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InsertionDef {
    /// `"box"` or `"hopper"`.
    pub kind: InsertionKind,
    /// Box: lower corner.
    pub min: Option<Vector>,
    /// Box: upper corner.
    pub max: Option<Vector>,
    /// Hopper: centre of the bottom face.
    pub centre: Option<Vector>,
    /// Hopper: radius at the bottom.
    pub bottom_radius: Option<f64>,
    /// Hopper: radius at the top.
    pub top_radius: Option<f64>,
    /// Hopper: height.
    pub height: Option<f64>,
    /// Radius of every particle (or `radius_min` and `radius_max`).
    pub radius: Option<f64>,
    /// Radii uniform in `[radius_min, radius_max]`.
    pub radius_min: Option<f64>,
    /// See `radius_min`.
    pub radius_max: Option<f64>,
    /// Total number of particles (a `count`, a `rate`, or both).
    pub count: Option<u64>,
    /// Particles per unit time.
    pub rate: Option<f64>,
    /// Start time of a `rate` (default 0).
    pub start: Option<f64>,
    /// Species name (default: the first species).
    pub species: Option<String>,
    /// Initial velocity (default zero).
    pub velocity: Option<Vector>,
    /// Draws per particle before giving up until the next step (default 100).
    pub max_failed: Option<u32>,
    /// Insert when the scene is built (default true).
    pub at_start: Option<bool>,
    /// Insert before each time step (default true).
    pub during_run: Option<bool>,
    /// No insertion during the run from this time on (default never).
    pub until: Option<f64>,
    /// The insertion at the start must place all `count` particles, else the scene is
    /// refused (default false).
    pub complete_at_start: Option<bool>,
}

/// Deletion regions by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeletionKind {
    /// Particles with `normal . x > position` (normal pointing out).
    Plane,
    /// Particles inside the box `[min, max]`.
    Box,
}

/// `[[deletion]]`: a deletion boundary, applied before each time step from `active_from` on
/// (fixed particles are never removed). With `discharge`, the cumulative mass and count removed
/// against time are written to `NAME.discharge` at the end of a run that finishes.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeletionDef {
    /// `"plane"` or `"box"`.
    pub kind: DeletionKind,
    /// Plane: outward normal.
    pub normal: Option<Vector>,
    /// Plane: `normal . x = position`.
    pub position: Option<f64>,
    /// Box: lower corner.
    pub min: Option<Vector>,
    /// Box: upper corner.
    pub max: Option<Vector>,
    /// Active from this time on (default 0).
    pub active_from: Option<f64>,
    /// Write `NAME.discharge` (at most one deletion boundary).
    pub discharge: Option<DischargeDef>,
    /// Stop the run once this many particles are removed.
    pub stop_count: Option<u64>,
    /// Stop the run once nothing was removed for this long (counted from `active_from`, and
    /// only later than `active_from + stop_idle`): a jam.
    pub stop_idle: Option<f64>,
}

/// `discharge = { ... }`: the `# KEY VALUE` lines of `NAME.discharge`: `outlet` and `radius`
/// (if given), `bulk_density` (if `bulk_density` is given: measured when the boundary becomes
/// active), then, measured at that moment, `mass` (of all non-fixed particles), `count` (of
/// particles), `kinetic_energy` (translational + rotational, per particle) and `top` (the
/// highest particle centre), in that order (the `hopper` driver's lines).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DischargeDef {
    /// The outlet size, written as `# outlet`.
    pub outlet: Option<f64>,
    /// The silo radius, written as `# radius`.
    pub radius: Option<f64>,
    /// Where the bulk density is measured.
    pub bulk_density: Option<BulkDensityDef>,
}

/// `bulk_density = { radius, z_min, top_margin }`: mass of the particles whose centres lie
/// within `radius` of the z axis and between `z_min` and the highest centre minus
/// `top_margin`, over that cylinder's volume (the `hopper` driver's core of the packing).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BulkDensityDef {
    /// Radius about the z axis.
    pub radius: f64,
    /// Lower height.
    pub z_min: f64,
    /// Distance below the highest particle centre.
    pub top_margin: f64,
}

/// `[[wall_change]]`: after the step that reaches `time` (at the end of the step whose end
/// plus one step exceeds `time`, as the `hourglass` driver does), wall `wall` (0-based, in
/// file order) becomes the infinite plane `normal . r = position`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallChangeDef {
    /// When.
    pub time: f64,
    /// Which wall (index in the `[[wall]]` list).
    pub wall: usize,
    /// New normal (into the wall).
    pub normal: Vector,
    /// New position.
    pub position: f64,
}

/// `[[species_change]]`: from `time` on, the species' linear law has these parameters (the
/// free-cooling demo switches its dashpot on at t = 20).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesChangeDef {
    /// When.
    pub time: f64,
    /// Which species.
    pub species: String,
    /// New spring constant.
    pub stiffness: Option<f64>,
    /// New dashpot constant.
    pub dissipation: Option<f64>,
}

/// Output files by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FileName {
    /// `NAME.data`
    Data,
    /// `NAME.fstat`
    Fstat,
    /// `NAME.ene`
    Ene,
    /// `NAME.restart`
    Restart,
}

/// ParaView array encodings by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VtkFormatName {
    /// Text.
    Ascii,
    /// Base64 binary.
    Binary,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputDef {
    /// Steps between records of every file (default 500).
    pub save_count: Option<u64>,
    /// Which files are written (default all four).
    pub files: Option<Vec<FileName>>,
    /// `.data` interval, overriding `save_count`.
    pub data_save_count: Option<u64>,
    /// `.fstat` interval: with `.data` written, it must equal `.data`'s (MercuryCG's
    /// `fstatistics` pairs the two files' records by their order).
    pub fstat_save_count: Option<u64>,
    /// `.ene` interval.
    pub ene_save_count: Option<u64>,
    /// `.restart` interval.
    pub restart_save_count: Option<u64>,
    /// Also write ParaView files at the `.data` interval (default false).
    pub vtk: Option<bool>,
    /// Their encoding (default ascii).
    pub vtk_format: Option<VtkFormatName>,
}

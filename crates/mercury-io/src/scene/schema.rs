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
    /// Gravity vector (default zero).
    pub gravity: Option<Vector>,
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
    /// Changes of a species' law at a given time.
    #[serde(default)]
    pub species_change: Vec<SpeciesChangeDef>,
    /// Output files and their intervals.
    #[serde(default)]
    pub output: OutputDef,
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
    /// Rolling resistance (default none).
    pub rolling: Option<SpinDef>,
    /// Torsion resistance (default none).
    pub torsion: Option<SpinDef>,
    /// Adhesion (default none).
    pub adhesion: Option<AdhesionDef>,
}

/// `[[pair]]`: the law between two species, instead of the harmonic means of theirs (needed
/// when their laws are of different kinds).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairDef {
    /// The two species' names.
    pub species: [String; 2],
    /// The normal contact law (`radius` calibrates for two particles of that radius, one of
    /// each species).
    pub normal: NormalDef,
    /// Sliding friction (default none).
    pub friction: Option<FrictionDef>,
    /// Rolling resistance (default none).
    pub rolling: Option<SpinDef>,
    /// Torsion resistance (default none).
    pub torsion: Option<SpinDef>,
    /// Adhesion (default none).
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
    /// The law.
    pub law: NormalLaw,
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
    /// The law.
    pub law: FrictionLaw,
    /// Sliding: tangential spring constant k_t.
    pub stiffness: Option<f64>,
    /// Sliding, viscous, Mindlin: tangential dashpot constant.
    pub dissipation: Option<f64>,
    /// Mindlin: effective shear modulus G* (omit it and `dissipation` to derive both from the
    /// Hertz material).
    pub shear_modulus: Option<f64>,
    /// Coulomb coefficient mu.
    pub coefficient: f64,
    /// Static coefficient (>= `coefficient`).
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
    /// Coulomb-like coefficient.
    pub coefficient: f64,
}

/// Adhesion laws by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AdhesionLaw {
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
    /// The law.
    pub law: AdhesionLaw,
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
    /// User value written in the `.data` file's info column (default 0).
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
    /// `.fstat` interval.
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

//! Scene files: a whole simulation described in TOML, turned into a `Simulation` by
//! [`Scene::build`] (`mercury run SCENE.toml`, `mercury check SCENE.toml`).
//!
//! ```toml
//! name = "bounce"                 # output files bounce.data, bounce.ene, ...
//! dimension = 3                   # 2: disks, 3: spheres
//! gravity = [0, 0, -9.81]
//! time_step = 1e-5
//! tmax = 0.5
//! # integrator = "velocity-verlet-half-step"   # default "velocity-verlet"
//!
//! [domain]
//! min = [-0.05, -0.05, 0]
//! max = [0.05, 0.05, 0.2]
//! # periodic = ["x", "y"]
//!
//! [[species]]
//! name = "glass"
//! density = 2500
//! normal = { law = "linear", collision_time = 1e-3, restitution = 0.8, radius = 0.005 }
//! friction = { law = "sliding", stiffness = 2e3, coefficient = 0.5 }
//!
//! [[wall]]
//! kind = "infinite"
//! normal = [0, 0, -1]             # into the wall
//! position = 0                    # normal . r = position
//!
//! [[particle]]
//! position = [0, 0, 0.1]
//! radius = 0.005
//!
//! [output]
//! save_count = 100
//! vtk = true
//! ```
//!
//! Tables and keys (every table refuses keys it does not know):
//!
//! - top level: `name`, `dimension`, `particle_dimension`, `gravity`, `time_step`, `tmax`,
//!   `integrator`, `seed` (the simulation's random generator), `escape`;
//! - `[domain]`: `min`, `max`, `periodic` (axes), `lees_edwards_velocity`;
//! - `[[species]]`: `name`, `density`, `normal = { law = "linear" | "hertz" | "linear-plastic"
//!   | "walton-braun", ... }` (linear: `stiffness` + `dissipation`, or `collision_time` +
//!   `restitution` + `radius` or `reduced_mass`), `friction = { law = "sliding" | "viscous" |
//!   "mindlin", ... }`, `rolling`, `torsion`, `adhesion = { law = "reversible" |
//!   "irreversible" | "jkr", ... }`; pairs of species mix by MercuryDPM's harmonic means;
//! - `[[wall]]`: `kind = "infinite" | "polyhedron" | "cuboid" | "prism" | "open-prism" |
//!   "cylinder" | "rod" | "cone" | "funnel" | "axisymmetric"` with the shape's keys, and
//!   `species`, `velocity`, `motion = { kind = "linear" | "oscillation", ... }`,
//!   `angular_velocity`, `pivot`, `active_from`, `active_until`;
//! - particles: `[[particle]]` (one each), `[[lattice]]` (a grid in a box, optional random
//!   velocities), `[[random_fill]]` (random non-overlapping positions, seeded), added in
//!   that order;
//! - `[[species_change]]`: from `time` on, a linear species has a new `stiffness` and/or
//!   `dissipation`;
//! - `[output]`: `save_count`, `files`, `data_save_count` .. `restart_save_count`, `vtk`,
//!   `vtk_format`.
//!
//! - flows: `gravity = { magnitude, tilt }` (a chute), `escape` (`"error"`, `"delete"`,
//!   `"ignore"`), `[[row_fill]]` and `[[ring_fill]]` (the seed's 2D and 3D hourglass fills), `[[rough_base]]` (a disordered
//!   layer of fixed particles), `[[insertion]]` (box or hopper region, at the start and/or
//!   during the run), `[[deletion]]` (plane or box; `discharge` writes `NAME.discharge`),
//!   `[[wall_change]]` (a wall becomes an infinite plane at a time), `[profile]` (a
//!   time-averaged depth profile, `NAME.profile`);
//!   `half_planes` for axisymmetric walls, `stiffness_ratio` for sliding friction.
//!
//! Errors name the file, the line, the field and what is accepted, e.g.
//! `scene.toml:12: species[0].normal.restitution: expected a number in (0, 1], got 1.5`.
//!
//! [`read_scene_with`] applies `--set KEY=VALUE` overrides first (see [`Override`]); an error
//! in an overridden value names the override:
//! `scene.toml: --set species.grain.normal.restitution=1.5: species[0].normal.restitution:
//! expected a number in (0, 1], got 1.5`.

mod build;
mod locate;
mod overrides;
pub mod schema;

pub use build::{
    BuiltScene, SCENE_SECTION, Scene, SceneHooks, parse_scene, parse_scene_with, read_scene, read_scene_with,
};
pub use locate::{FieldPath, Seg};
pub use overrides::Override;

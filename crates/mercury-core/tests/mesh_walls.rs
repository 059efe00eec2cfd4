//! Triangle-mesh walls through the engine, against references that are not the mesh code:
//!
//! - a flat plane meshed with ~1000 triangles of random shapes against an infinite wall in the
//!   same plane (the closed form of a plane): spheres sliding and rolling across seams and
//!   vertices, and spheres sitting exactly on a vertex and on an edge, get the force and torque
//!   of the infinite wall at every step, and their friction springs are the infinite wall's
//!   (the history follows the particle across triangles);
//! - a sphere rolling over a convex ridge against the closed form of the roof (distance to the
//!   face planes, and to the ridge line in the edge's region);
//! - a sphere in a concave V groove of a mesh against two infinite walls (two contacts).
//!
//! Tolerance: forces agree to 1e-12 of the contact force. The overlap is `r - d` with `d`
//! close to `r`, so rounding of positions (~1e-16 |x|, |x| <= 5 here) reaches the overlap
//! (~5e-3 r = 2.5e-3) with relative weight ~2e-13 at most; the twin spheres' states drift apart
//! only by rounding (normal motion is a damped oscillator). Every defect of a mesh contact (a
//! double contact at a seam: 100 %, a missed one: 100 %, an edge normal instead of the face
//! normal: 1e-3 and up, a reset spring: the whole tangential force) is orders of magnitude
//! above it.

use glam::DVec3;
use mercury_check::worst;
use mercury_contact::{Friction, Species};
use mercury_core::geometry::{InfiniteWall, TriangleMesh, Wall};
use mercury_core::{Hooks, NoOutput, Particle, Simulation};

const R: f64 = 0.5;
const K: f64 = 2e6;
const G: f64 = 9.81;
const TOL: f64 = 1e-12;

/// A small deterministic generator (xorshift64*), so the test needs no dependency.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A plane with an in-plane frame: point `o`, unit `e1`, `e2`, normal `n = e1 x e2`.
struct Frame {
    o: DVec3,
    e1: DVec3,
    e2: DVec3,
    n: DVec3,
}

impl Frame {
    fn tilted() -> Self {
        let n = DVec3::new(0.3, -0.2, 1.0).normalize();
        let e1 = DVec3::Y.cross(n).normalize();
        let e2 = n.cross(e1);
        Self { o: DVec3::new(0.1, 0.2, 0.05), e1, e2, n }
    }

    fn at(&self, u: f64, v: f64) -> DVec3 {
        self.o + self.e1 * u + self.e2 * v
    }
}

/// The square `[-l, l]^2` of the frame meshed on a jittered `m x m` grid with a random
/// diagonal per cell: triangles of random shapes, vertices of valence 3 to 8. Returns the
/// mesh and its in-plane vertices.
fn random_flat_mesh(f: &Frame, l: f64, m: usize, seed: u64) -> (TriangleMesh, Vec<(f64, f64)>) {
    let mut rng = Rng(seed);
    let h = 2.0 * l / m as f64;
    let mut uv = Vec::new();
    for i in 0..=m {
        for j in 0..=m {
            let edge = |k: usize| k == 0 || k == m;
            let ju = if edge(i) { 0.0 } else { (rng.uniform() - 0.5) * 0.7 * h };
            let jv = if edge(j) { 0.0 } else { (rng.uniform() - 0.5) * 0.7 * h };
            uv.push((-l + i as f64 * h + ju, -l + j as f64 * h + jv));
        }
    }
    let id = |i: usize, j: usize| (i * (m + 1) + j) as u32;
    let mut tris = Vec::new();
    for i in 0..m {
        for j in 0..m {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            // Counter-clockwise in (u, v): facet normal e1 x e2 = n.
            if rng.uniform() < 0.5 {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            } else {
                tris.push([a, b, d]);
                tris.push([b, c, d]);
            }
        }
    }
    let vertices = uv.iter().map(|&(u, v)| f.at(u, v)).collect();
    (TriangleMesh::new(vertices, tris, false).unwrap(), uv)
}

fn species() -> Species {
    // m = 524 (density 1000, r = 0.5): t_c ~ pi sqrt(m / k) = 0.05, m g / k = 2.6e-3 = 5e-3 r.
    Species::linear(1000.0, K, 1e4)
        .unwrap()
        .with_sliding_friction(Friction { stiffness: 2.0 / 7.0 * K, dissipation: 1e3, coefficient: 0.3 })
        .unwrap()
        .with_rolling_friction(Friction { stiffness: 2.0 / 7.0 * K, dissipation: 5e2, coefficient: 0.02 })
        .unwrap()
}

/// Per step and particle: force, torque, sliding spring and number of wall contacts.
type Record = (DVec3, DVec3, DVec3, usize);

/// Records every step's forces, and how many triangle seams each particle's contact crossed.
struct Recorder {
    steps: Vec<Vec<Record>>,
    mesh: TriangleMesh,
    over: Vec<Option<usize>>,
    crossings: Vec<usize>,
}

impl Recorder {
    fn triangle_under(&self, x: DVec3) -> Option<usize> {
        (0..self.mesh.triangles().len()).find(|&t| {
            let c = self.mesh.world_triangle(t);
            let n = self.mesh.world_normal(t);
            (0..3).all(|k| n.cross(c[(k + 1) % 3] - c[k]).dot(x - c[k]) >= 0.0)
        })
    }
}

impl Hooks for Recorder {
    fn actions_after_time_step(&mut self, sim: &mut Simulation) {
        let p = sim.particles();
        let contacts = sim.wall_contacts();
        let mut row = Vec::new();
        for i in 0..p.len() {
            let of: Vec<_> = contacts.iter().filter(|c| c.particle as usize == i).collect();
            let spring = of.first().map_or(DVec3::ZERO, |c| c.history.sliding);
            row.push((p.force()[i], p.torque()[i], spring, of.len()));
            let t = self.triangle_under(p.position()[i]);
            if t != self.over[i] {
                self.crossings[i] += 1;
                self.over[i] = t;
            }
        }
        self.steps.push(row);
    }
}

#[test]
fn a_flat_mesh_of_random_triangles_pushes_as_the_infinite_wall_at_every_step() {
    let f = Frame::tilted();
    let (mesh, uv) = random_flat_mesh(&f, 4.0, 24, 0x9e37_79b9_7f4a_7c15);
    assert_eq!(mesh.triangles().len(), 2 * 24 * 24);
    // Sliding (no spin: friction turns it to rolling), rolling without slipping, sitting on a
    // vertex, sitting on the midpoint of an edge (interior vertices and edges of the mesh).
    let vertex = uv[12 * 25 + 12];
    let (e0, e1) = (uv[18 * 25 + 6], uv[18 * 25 + 7]);
    let mid = (0.5 * (e0.0 + e1.0), 0.5 * (e0.1 + e1.1));
    let v_roll = f.e2 * 1.6;
    let starts = [
        (f.at(-3.2, -3.0), (f.e1 + f.e2 * 0.6).normalize() * 4.0, DVec3::ZERO),
        (f.at(-3.0, 1.5), v_roll, f.n.cross(v_roll) / R),
        (f.at(vertex.0, vertex.1), DVec3::ZERO, DVec3::ZERO),
        (f.at(mid.0, mid.1), DVec3::ZERO, DVec3::ZERO),
    ];
    // At rest in the normal direction: overlap m g / k.
    let m = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let h = R - m * G / K;
    // The same scene against the mesh and against the infinite wall in its plane.
    let run = |wall: Wall| {
        let mut sim = Simulation::new("mesh-flat");
        sim.set_domain(DVec3::splat(-10.0), DVec3::splat(10.0)).unwrap();
        sim.add_species(species());
        sim.add_wall(wall).unwrap();
        sim.set_gravity(-f.n * G).unwrap();
        for (x, v, w) in starts {
            sim.add_particle(Particle::new(x + f.n * h, R).with_velocity(v).with_angular_velocity(w)).unwrap();
        }
        assert_eq!(m, sim.particles().mass(0));
        sim.set_time_step(2e-4).unwrap();
        sim.set_time_max(1.0).unwrap();
        let mut rec = Recorder { steps: Vec::new(), mesh: mesh.clone(), over: vec![None; 4], crossings: vec![0; 4] };
        sim.solve(&mut rec, &mut NoOutput).unwrap();
        (rec, sim)
    };
    let (on_mesh, sim) = run(Wall::new(mesh.clone()).unwrap());
    let (on_plane, _) = run(Wall::new(InfiniteWall::through_point(-f.n, f.o).unwrap()).unwrap());
    assert_eq!(on_mesh.steps.len(), on_plane.steps.len());
    let weight = -f.n * G * m;
    let limit = 0.3 * m * G / (2.0 / 7.0 * K);
    let (mut force_err, mut spring_err) = (Vec::new(), Vec::new());
    let (mut contact_steps, mut loaded) = (0, 0);
    for (a, b) in on_mesh.steps.iter().zip(&on_plane.steps) {
        for (&(fa, ta, sa, na), &(fb, tb, sb, nb)) in a.iter().zip(b) {
            assert_eq!(na, nb, "contact counts differ");
            assert_eq!(nb, 1, "a sphere left the plane");
            contact_steps += 1;
            let scale = (fb - weight).length();
            force_err.push((fa - fb).length() / scale);
            force_err.push((ta - tb).length() / (scale * R));
            // Against the spring at the Coulomb limit (mu m g / k_t): the friction force's scale.
            spring_err.push((sa - sb).length() / limit);
            if sb.length() > 1e-3 * limit {
                loaded += 1;
            }
        }
    }
    let e = worst(force_err.iter().copied());
    assert!(e <= TOL, "worst relative force or torque difference {e:e}");
    let s = worst(spring_err.iter().copied());
    assert!(s <= TOL, "worst relative sliding-spring difference {s:e}");
    // The runs covered what they claim: springs loaded, and the moving spheres crossed many
    // triangles (seams and vertices).
    assert!(contact_steps >= 4 * 4999, "{contact_steps} contact steps");
    assert!(loaded >= 8000, "{loaded} steps with a loaded spring");
    let crossed = &on_mesh.crossings;
    eprintln!(
        "flat mesh: worst force/torque difference {e:e}, spring {s:e}; {contact_steps} contact steps, {loaded} loaded, \
         triangles crossed {crossed:?}"
    );
    assert!(crossed[0] >= 8 && crossed[1] >= 8, "triangles crossed: {crossed:?}");
    // The sitting spheres stayed on the vertex and on the edge.
    let p = sim.particles();
    for (k, at) in [(2, vertex), (3, mid)] {
        let x = p.position()[k] - f.o;
        let d = ((x.dot(f.e1) - at.0).powi(2) + (x.dot(f.e2) - at.1).powi(2)).sqrt();
        assert!(d < 1e-12, "sphere {k} moved {d:e} off its feature");
    }
}

/// Closed form of a roof: face A is z = 0 for x <= 0, face B falls from the ridge (the y axis)
/// with slope `-tan(theta)` for x >= 0. Returns the distance and the unit normal from the
/// centre into the roof.
fn roof_contact(p: DVec3, theta: f64) -> (f64, DVec3) {
    let nb = DVec3::new(theta.sin(), 0.0, theta.cos());
    let along_b = DVec3::new(theta.cos(), 0.0, -theta.sin());
    if p.x <= 0.0 {
        return (p.z, DVec3::NEG_Z);
    }
    if p.x * along_b.x + p.z * along_b.z >= 0.0 {
        return (p.dot(nb), -nb);
    }
    // The ridge line's region: distance to the y axis.
    let r = DVec3::new(p.x, 0.0, p.z);
    (r.length(), -r / r.length())
}

struct Ridge {
    theta: f64,
    weight: DVec3,
    err: Vec<f64>,
    edge_steps: usize,
}

impl Hooks for Ridge {
    fn actions_after_time_step(&mut self, sim: &mut Simulation) {
        let p = sim.particles();
        let x = p.position()[0];
        let (d, n) = roof_contact(x, self.theta);
        let expected = if d < R { -n * K * (R - d) } else { DVec3::ZERO };
        // The force on the particle less its weight.
        let f = p.force()[0] - self.weight;
        let scale = expected.length().max(1e-300);
        if d < R {
            self.err.push((f - expected).length() / scale);
            if x.x > 0.0 && n != -DVec3::new(self.theta.sin(), 0.0, self.theta.cos()) {
                self.edge_steps += 1;
            }
        } else {
            self.err.push(if f.length() <= TOL * self.weight.length() { 0.0 } else { 1.0 });
        }
    }
}

#[test]
fn a_sphere_rolling_over_a_convex_ridge_feels_the_closed_form_edge_contact() {
    let theta = 0.4f64;
    // The roof as a mesh: strips along y cut at random heights, so the ridge has seams too.
    let mut rng = Rng(7);
    let ys: Vec<f64> = {
        let mut y = vec![-3.0];
        while *y.last().unwrap() < 3.0 {
            let next = y.last().unwrap() + 0.2 + 0.5 * rng.uniform();
            y.push(next.min(3.0));
        }
        y
    };
    let (ca, sa) = (theta.cos(), theta.sin());
    let mut vertices = Vec::new();
    let mut tris = Vec::new();
    for w in ys.windows(2) {
        let base = vertices.len() as u32;
        let (y0, y1) = (w[0], w[1]);
        // Far end of A, ridge, far end of B at each of y0, y1.
        for y in [y0, y1] {
            vertices.push(DVec3::new(-3.0, y, 0.0));
            vertices.push(DVec3::new(0.0, y, 0.0));
            vertices.push(DVec3::new(3.0 * ca, y, -3.0 * sa));
        }
        let (a0, r0, b0, a1, r1, b1) = (base, base + 1, base + 2, base + 3, base + 4, base + 5);
        // Normals up (+z side) for A, up the slope normal for B.
        tris.push([a0, r0, r1]);
        tris.push([a0, r1, a1]);
        tris.push([r0, b0, b1]);
        tris.push([r0, b1, r1]);
    }
    let mesh = TriangleMesh::new(vertices, tris, false).unwrap();
    let mut sim = Simulation::new("mesh-ridge");
    sim.set_domain(DVec3::splat(-5.0), DVec3::splat(5.0)).unwrap();
    // No dissipation and no friction: the force is k times the overlap along the normal.
    sim.add_species(Species::linear(1000.0, K, 0.0).unwrap());
    sim.add_wall(Wall::new(mesh).unwrap()).unwrap();
    // Pressed onto the roof by a body force, sliding over the ridge and down face B.
    sim.set_gravity(DVec3::new(0.0, 0.0, -G)).unwrap();
    // At rest in the normal direction (overlap m g / k), slow enough to stay on the ridge.
    let m = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    sim.add_particle(Particle::new(DVec3::new(-0.3, -0.7, R - m * G / K), R).with_velocity(DVec3::new(0.5, 0.3, 0.0)))
        .unwrap();
    sim.set_time_step(2e-4).unwrap();
    sim.set_time_max(1.5).unwrap();
    let weight = sim.particles().mass(0) * sim.gravity();
    let mut hooks = Ridge { theta, weight, err: Vec::new(), edge_steps: 0 };
    sim.solve(&mut hooks, &mut NoOutput).unwrap();
    let e = worst(hooks.err.iter().copied());
    eprintln!("ridge: worst difference from the closed form {e:e}, {} steps in the edge region", hooks.edge_steps);
    assert!(e <= TOL, "worst relative difference from the closed form {e:e}");
    assert!(hooks.edge_steps >= 50, "only {} steps in the ridge's edge region", hooks.edge_steps);
    assert!(sim.particles().position()[0].x > 0.5, "did not cross the ridge");
}

#[test]
fn a_concave_groove_gives_two_contacts_as_two_infinite_walls() {
    // A V groove along y: faces with normals (+-sin a, 0, cos a), meeting at the y axis.
    let a = 0.6f64;
    let (c, s) = (a.cos(), a.sin());
    let left = DVec3::new(-2.0 * c, 0.0, 2.0 * s);
    let right = DVec3::new(2.0 * c, 0.0, 2.0 * s);
    let y = DVec3::Y * 2.0;
    let v = vec![left - y, DVec3::ZERO - y, right - y, left + y, y, right + y];
    let tris = vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]];
    let mesh = TriangleMesh::new(v, tris, false).unwrap();
    let nl = DVec3::new(s, 0.0, c);
    let nr = DVec3::new(-s, 0.0, c);
    let x = DVec3::new(1e-3, 0.3, R / c - 2e-3);
    let force = |walls: Vec<Wall>| {
        let mut sim = Simulation::new("groove");
        sim.set_domain(DVec3::splat(-5.0), DVec3::splat(5.0)).unwrap();
        sim.add_species(Species::linear(1000.0, K, 0.0).unwrap());
        for w in walls {
            sim.add_wall(w).unwrap();
        }
        sim.add_particle(Particle::new(x, R)).unwrap();
        sim.set_time_step(1e-4).unwrap();
        sim.set_time_max(0.0).unwrap();
        sim.solve(&mut mercury_core::NoHooks, &mut NoOutput).unwrap();
        (sim.particles().force()[0], sim.wall_contacts().len())
    };
    let (fm, nm) = force(vec![Wall::new(mesh).unwrap()]);
    let planes = vec![
        Wall::new(InfiniteWall::through_point(-nl, DVec3::ZERO).unwrap()).unwrap(),
        Wall::new(InfiniteWall::through_point(-nr, DVec3::ZERO).unwrap()).unwrap(),
    ];
    let (fp, np) = force(planes);
    assert_eq!((nm, np), (2, 2));
    eprintln!("groove: relative difference {:e}", (fm - fp).length() / fp.length());
    assert!((fm - fp).length() <= TOL * fp.length(), "{fm} against {fp}");
}

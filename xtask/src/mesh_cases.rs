//! Mesh-wall cases: the rotating drum with lifters of `examples/drum.toml` (its STL made by
//! [`drum_triangles`], `cargo xtask mesh-examples` writes it), whose time-averaged torque
//! must balance the bed's weight moment; the silo of `examples/funnel_mesh.toml` (its STL
//! made by [`funnel_triangles`]), whose discharge rate must match `examples/funnel.toml`'s
//! analytic walls within three standard errors; and `cargo xtask bench mesh`, the cost of a
//! mesh wall per step for 1e2 to 1e5 triangles.

use std::path::Path;

use anyhow::Context;
use mercury::DVec3;
use mercury::check::worst;
use mercury::io::flows::read_discharge;
use mercury::io::mesh_file::{read_mesh_triangles, write_ascii_stl};
use mercury::io::{read_data, read_restart, read_wall_loads};

use crate::cases::Case;
use crate::report::Check;
use crate::util::{run_binary, workspace_root};

/// The mesh cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case { name: "mesh_drum", gold: false, long: false, run: mesh_drum },
        Case { name: "mesh_funnel", gold: false, long: false, run: mesh_funnel },
    ]
}

/// Drum radius, length (along y, centred on the origin), number of facets around, lifter
/// height and width.
const DRUM: (f64, f64, usize, f64, f64) = (0.1, 0.04, 48, 0.015, 0.01);

/// The drum of `examples/drum.stl`: a closed cylinder about the y axis (side and end caps,
/// facet normals inwards: the particles live inside) and four lifter bars at 45, 135, 225 and
/// 315 degrees (closed boxes, normals outwards), each reaching through the drum's side and caps
/// so that only their faces inside the drum act.
pub fn drum_triangles() -> Vec<[DVec3; 3]> {
    let (r, l, n, h, w) = DRUM;
    let at = |phi: f64, y: f64, rad: f64| DVec3::new(rad * phi.cos(), y, rad * phi.sin());
    let phi = |k: usize| 2.0 * std::f64::consts::PI * (k % n) as f64 / n as f64;
    let (y0, y1) = (-0.5 * l, 0.5 * l);
    let mut t = Vec::new();
    for k in 0..n {
        let (a, b) = (phi(k), phi(k + 1));
        // Side, normal towards the axis.
        t.push([at(a, y0, r), at(b, y0, r), at(b, y1, r)]);
        t.push([at(a, y0, r), at(b, y1, r), at(a, y1, r)]);
        // Caps: +y at y0, -y at y1.
        t.push([DVec3::new(0.0, y0, 0.0), at(b, y0, r), at(a, y0, r)]);
        t.push([DVec3::new(0.0, y1, 0.0), at(a, y1, r), at(b, y1, r)]);
    }
    for j in 0..4 {
        let p = std::f64::consts::FRAC_PI_4 * (2 * j + 1) as f64;
        // A right-handed frame: tangential u, radial v, axial y.
        let (eu, ev) = (DVec3::new(-p.sin(), 0.0, p.cos()), DVec3::new(p.cos(), 0.0, p.sin()));
        let corner = |i: u32| {
            let u = if i & 1 == 0 { -0.5 * w } else { 0.5 * w };
            let v = if i & 2 == 0 { r - h } else { r + 0.2 * h };
            let y = if i & 4 == 0 { y0 - 0.2 * h } else { y1 + 0.2 * h };
            eu * u + ev * v + DVec3::Y * y
        };
        // Faces counter-clockwise seen from outside the bar.
        for q in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
            t.push([corner(q[0]), corner(q[1]), corner(q[2])]);
            t.push([corner(q[0]), corner(q[2]), corner(q[3])]);
        }
    }
    t
}

/// The funnel of `examples/funnel.toml` as a mesh: silo radius, outlet radius, plate
/// thickness, height of the silo's side, facets around.
const FUNNEL: (f64, f64, f64, f64, usize) = (6.0, 2.5, 0.2, 25.0, 96);

/// The triangle `t`, its vertex order reversed if its facet normal (right-hand order, as
/// `TriangleMesh` takes it) points away from `towards`.
fn facing(t: [DVec3; 3], towards: DVec3) -> [DVec3; 3] {
    if (t[1] - t[0]).cross(t[2] - t[0]).dot(towards) < 0.0 { [t[0], t[2], t[1]] } else { t }
}

/// The silo and outlet plate of `examples/funnel.toml` (the cylinder r = 6 and the
/// axisymmetric plate r >= 2.5, -0.2 <= z <= 0) for `examples/funnel.stl`: the silo's side
/// (0 <= z <= 25, rows 1 high, normals towards the axis), the plate's top (z = 0, normal +z),
/// the orifice's rim (r = 2.5, normals towards the axis) and the plate's underside (z = -0.2,
/// normal -z), the annuli cut into rings 0.5 wide. 96 facets around: the polygon lies within
/// R (1 - cos(pi / 96)) = 3.2e-3 of the silo's circle and 1.3e-3 of the orifice's (0.6 % and
/// 0.3 % of a particle radius); vertices on the circles, so the orifice's area is 0.07 % short.
pub fn funnel_triangles() -> Vec<[DVec3; 3]> {
    let (big, small, thick, height, n) = FUNNEL;
    let at = |k: usize, r: f64, z: f64| {
        let phi = 2.0 * std::f64::consts::PI * (k % n) as f64 / n as f64;
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    let inwards = |k: usize| -(at(k, 1.0, 0.0) + at(k + 1, 1.0, 0.0));
    let mut t = Vec::new();
    // A band between (r0, z0) and (r1, z1) all around, facing `dir(k)`.
    let mut band = |r0: f64, z0: f64, r1: f64, z1: f64, dir: &dyn Fn(usize) -> DVec3| {
        for k in 0..n {
            let (a, b, c, d) = (at(k, r0, z0), at(k + 1, r0, z0), at(k + 1, r1, z1), at(k, r1, z1));
            t.push(facing([a, b, c], dir(k)));
            t.push(facing([a, c, d], dir(k)));
        }
    };
    let rows = height.round() as usize;
    for j in 0..rows {
        let (z0, z1) = (height * j as f64 / rows as f64, height * (j + 1) as f64 / rows as f64);
        band(big, z0, big, z1, &inwards);
    }
    let rings = ((big - small) / 0.5).round() as usize;
    for j in 0..rings {
        let (r0, r1) =
            (small + (big - small) * j as f64 / rings as f64, small + (big - small) * (j + 1) as f64 / rings as f64);
        band(r0, 0.0, r1, 0.0, &|_| DVec3::Z);
        band(r0, -thick, r1, -thick, &|_| DVec3::NEG_Z);
    }
    band(small, -thick, small, 0.0, &inwards);
    t
}

/// Writes `examples/drum.stl` from [`drum_triangles`] and `examples/funnel.stl` from
/// [`funnel_triangles`].
pub fn write_examples() -> anyhow::Result<()> {
    for (name, tris) in [("drum", drum_triangles()), ("funnel", funnel_triangles())] {
        let path = workspace_root().join(format!("examples/{name}.stl"));
        write_ascii_stl(&path, name, &tris)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Worst distance between the triangles of a committed STL and its generator's (infinite if
/// their counts differ).
fn stl_offset(path: &Path, made: &[[DVec3; 3]]) -> anyhow::Result<f64> {
    let committed = read_mesh_triangles(path)?;
    Ok(if committed.len() == made.len() {
        worst(committed.iter().zip(made).flat_map(|(a, b)| a.iter().zip(b).map(|(p, q)| (*p - *q).length())))
    } else {
        f64::INFINITY
    })
}

/// `examples/drum.toml` for 4 s (one and a bit turns at 3 rad/s), then: the torque on the drum
/// about its axis, averaged over the records after 1.5 s (the bed has reached its steady
/// rolling angle), against the weight moment of the bed about the axis at the same records,
/// `sum m_i ((x_i - axis) x g) . axis`. In a steady state the bed's angular momentum does not
/// change on average, so the drum's torque on the bed cancels the weight's moment; what is
/// left is the change of angular momentum over the window divided by its length (a rolling
/// bed's momentum fluctuates) and the sampling error of averaging impulsive contact torques
/// at records 0.01 s apart. Checks: the mean difference plus that change within three
/// standard errors of the mean, and the two averages within 5 % (three standard errors of
/// 1.6 % of the moment; measured 0.02 % to 1 % in runs differing by rounding: the bed is
/// chaotic).
fn mesh_drum(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "mesh_drum";
    let mut checks = Vec::new();
    // The committed STL is the generator's (to the f32 precision of STL coordinates).
    let off = stl_offset(&workspace_root().join("examples/drum.stl"), &drum_triangles())?;
    checks.push(Check::at_most(g, "examples/drum.stl is drum_triangles() (cargo xtask mesh-examples)", off, 1e-8, "m"));
    let scene = workspace_root().join("examples/drum.toml");
    let scene = scene.to_str().context("scene path is not UTF-8")?;
    run_binary("mercury", &["run", scene, "--quiet", "--out", "."], dir)?;
    let loads = read_wall_loads(&dir.join("drum.walls"))?;
    let data = read_data(&dir.join("drum.data"))?;
    let density = 2500.0;
    let gravity = DVec3::new(0.0, 0.0, -9.81);
    let axis = DVec3::Y;
    let (mut torque, mut moment, mut n) = (0.0, 0.0, 0usize);
    // Per record, the drum's torque less the weight moment (their mean should vanish up to the
    // bed's change of angular momentum over the window).
    let mut diffs = Vec::new();
    // The bed's angular momentum about the axis at the first and last record of the window.
    let mut momentum = Vec::new();
    for rec in &data {
        // .data writes times to 10 significant digits, .walls exactly.
        let Some(l) = loads.iter().find(|l| (l.time - rec.time).abs() <= 1e-9 * rec.time.abs().max(1.0)) else {
            continue;
        };
        if rec.time < 1.5 {
            continue;
        }
        let (mut m, mut big_l) = (0.0, 0.0);
        for row in &rec.rows {
            let (x, v, r) = (DVec3::new(row[0], row[1], row[2]), DVec3::new(row[3], row[4], row[5]), row[6]);
            let w = DVec3::new(row[10], row[11], row[12]);
            let mass = density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            m += ((x - l.pivot).cross(gravity * mass)).dot(axis);
            big_l += ((x - l.pivot).cross(v * mass) + w * (0.4 * mass * r * r)).dot(axis);
        }
        momentum.push((rec.time, big_l));
        diffs.push(l.torque.dot(axis) - m);
        torque += l.torque.dot(axis);
        moment += m;
        n += 1;
    }
    anyhow::ensure!(n >= 100, "only {n} records after t = 1.5 with both .data and .walls");
    let (torque, moment) = (torque / n as f64, moment / n as f64);
    let rel = (torque - moment).abs() / moment.abs();
    let ((t0, l0), (t1, l1)) = (momentum[0], momentum[momentum.len() - 1]);
    let residual = (l1 - l0) / (t1 - t0);
    // The records are 0.01 s apart, four contact durations: taken as independent samples,
    // the mean difference has the standard error sd / sqrt(n).
    let mean = diffs.iter().sum::<f64>() / n as f64;
    let sd = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let se = sd / (n as f64).sqrt();
    let detail = format!(
        "torque {} N m, weight moment {} N m over {n} records; mean difference {} N m, its standard error {} N m; \
         the bed's change of angular momentum over the window / its length: {} N m",
        mercury::fmt::num(torque),
        mercury::fmt::num(moment),
        mercury::fmt::num(mean),
        mercury::fmt::num(se),
        mercury::fmt::num(residual)
    );
    println!("mesh_drum: {detail}");
    // Angular momentum balance of the bed: <drum torque> = <weight moment> - dL/dt, within
    // three standard errors of the sampled mean.
    checks.push(
        Check::at_most(
            g,
            "mean(drum torque - weight moment) + dL/dt of the bed, in standard errors",
            (mean + residual).abs() / se,
            3.0,
            "",
        )
        .with_detail(detail.clone()),
    );
    checks.push(
        Check::at_most(g, "time-averaged drum torque against the bed's weight moment (relative)", rel, 0.05, "")
            .with_detail(detail),
    );
    // The restart MercuryDPM would read: its grammar, and what it reads against mercury's
    // state (the mesh is an IntersectionOfWalls without planes there; its contacts are
    // interaction lines with that wall).
    let restart = dir.join("drum.restart");
    let text = std::fs::read_to_string(&restart).with_context(|| format!("reading {}", restart.display()))?;
    let (view, c) = crate::restart_cases::grammar_check("drum.restart (a mesh wall)", &text);
    checks.push(c);
    let sim = read_restart(&restart)?.sim;
    let bad = crate::restart_cases::compare(&view, &sim);
    let c = Check::new(
        g,
        "drum.restart: what MercuryDPM reads is mercury's state",
        format!("{} mismatches", bad.len()),
        "0 mismatches",
        bad.is_empty(),
    );
    checks.push(if bad.is_empty() { c } else { c.with_detail(bad.join("\n")) });
    // The bed is lifted off centre: at rest its weight moment would be ~0; rolling at its
    // dynamic angle of repose it is a good fraction of (bed weight 2.7 N) x (radius 0.1 m).
    checks.push(Check::at_least(g, "weight moment (the drum lifts the bed)", moment.abs(), 0.03, "N m"));
    Ok(checks)
}

/// Particles discharged before the funnel case's window opens (the flow above the outlet
/// forming: the rate over the first 100 was 12.0 against 14-15 after it) and at its end
/// (the scenes stop at 1000; with 1500 particles the head above the plate is still about
/// 4 outlet radii there).
const FUNNEL_WINDOW: (u64, u64) = (150, 1000);
/// Batches of the window for the rate's standard error.
const FUNNEL_BATCHES: usize = 8;

/// Mass flow rate of a discharge file over [`FUNNEL_WINDOW`] (slope of a line fitted to the
/// discharged mass against time) and its standard error by batch means: the window cut into
/// [`FUNNEL_BATCHES`] runs of equal particle counts, each batch's slope, the standard
/// deviation of those over sqrt(batches). Departures are correlated over many particles (the
/// arches above the outlet), so the least-squares error of the single fit, which takes the
/// residuals as independent, would understate it; batches of ~100 particles, each several
/// arch lifetimes long, are close to independent.
fn funnel_rate(path: &Path) -> anyhow::Result<(f64, f64, f64)> {
    let d = read_discharge(path)?;
    let (lo, hi) = FUNNEL_WINDOW;
    let window: Vec<(f64, f64)> =
        d.records.iter().filter(|r| r.count >= lo && r.count <= hi).map(|r| (r.time, r.mass)).collect();
    let last = d.records.last().map_or(0, |r| r.count);
    anyhow::ensure!(last >= hi, "{}: only {last} particles left the silo, the window ends at {hi}", path.display());
    let rate = crate::physics::fit_line(&window).1;
    let b = FUNNEL_BATCHES;
    let per = (window.len() - 1) / b;
    let slopes: Vec<f64> = (0..b).map(|i| crate::physics::fit_line(&window[i * per..=(i + 1) * per]).1).collect();
    let mean = slopes.iter().sum::<f64>() / b as f64;
    let sd = (slopes.iter().map(|w| (w - mean).powi(2)).sum::<f64>() / (b - 1) as f64).sqrt();
    let rho_b = d.meta("bulk_density").with_context(|| format!("no bulk_density in {}", path.display()))?;
    Ok((rate, sd / (b as f64).sqrt(), rho_b))
}

/// `examples/funnel.toml` (the silo and outlet plate as a cylinder and an axisymmetric wall)
/// and `examples/funnel_mesh.toml` (the same scene with both as the mesh `funnel.stl`): the
/// two discharge rates over the steady window must agree within three combined standard
/// errors. The two runs are different realisations (the insertion and every contact see a
/// polygon instead of a circle), so their rates differ by sampling noise; with 8 batches per
/// rate the difference over its combined error is about Student-t with ~14 degrees of
/// freedom, |t| > 3 with probability ~1 %, while a mesh defect that matters (a leaking seam,
/// a missing or doubled contact on the plate or the rim, a wrong normal) changes the flow by
/// far more (a particle falling through counts as discharge; a doubled stiffness or friction
/// on the walls changes the packing and the arches).
fn mesh_funnel(dir: &Path) -> anyhow::Result<Vec<Check>> {
    let g = "mesh_funnel";
    let mut checks = Vec::new();
    // STL stores f32: half an ulp at |x| <= 25 is 9.5e-7 per coordinate, 1.7e-6 per point.
    let off = stl_offset(&workspace_root().join("examples/funnel.stl"), &funnel_triangles())?;
    checks.push(Check::at_most(
        g,
        "examples/funnel.stl is funnel_triangles() (cargo xtask mesh-examples)",
        off,
        2e-6,
        "d",
    ));
    // Facet orientation: every facet faces the particles (the side and the rim towards the
    // axis, the plate's top up, its underside down).
    let wrong = funnel_triangles()
        .iter()
        .filter(|t| {
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            let c = (t[0] + t[1] + t[2]) / 3.0;
            let facing = if c.z.abs() < 1e-9 {
                n.z > 0.0
            } else if (c.z + FUNNEL.2).abs() < 1e-9 {
                n.z < 0.0
            } else {
                n.truncate().dot(c.truncate()) < 0.0 && n.z.abs() < 1e-12 * n.length()
            };
            !facing
        })
        .count();
    checks.push(Check::new(
        g,
        "funnel.stl facets facing the particles",
        format!("{wrong} wrong"),
        "0 wrong",
        wrong == 0,
    ));
    let mut rates = Vec::new();
    for name in ["funnel", "funnel_mesh"] {
        let scene = workspace_root().join(format!("examples/{name}.toml"));
        let scene = scene.to_str().context("scene path is not UTF-8")?;
        let out = dir.join(name);
        let out_s = out.to_str().context("output path is not UTF-8")?;
        run_binary("mercury", &["run", scene, "--quiet", "--out", out_s], dir)?;
        rates.push(funnel_rate(&out.join(format!("{name}.discharge")))?);
    }
    let ((wa, sa, ra), (wm, sm, rm)) = (rates[0], rates[1]);
    let se = (sa * sa + sm * sm).sqrt();
    let detail = format!(
        "particles {}-{} of 1500, D = 5 d: analytic walls W = {} +- {}, mesh W = {} +- {} (mass per sqrt(d/g), \
         {FUNNEL_BATCHES} batch means); difference {} ({} %), {} combined standard errors; bulk density \
         at the opening {} and {}",
        FUNNEL_WINDOW.0,
        FUNNEL_WINDOW.1,
        mercury::fmt::num(wa),
        mercury::fmt::num(sa),
        mercury::fmt::num(wm),
        mercury::fmt::num(sm),
        mercury::fmt::num(wm - wa),
        mercury::fmt::num(100.0 * (wm - wa) / wa),
        mercury::fmt::num((wm - wa).abs() / se),
        mercury::fmt::num(ra),
        mercury::fmt::num(rm),
    );
    println!("mesh_funnel: {detail}");
    checks.push(
        Check::at_most(g, "|W(mesh) - W(analytic walls)| in combined standard errors", (wm - wa).abs() / se, 3.0, "")
            .with_detail(detail),
    );
    Ok(checks)
}

/// `cargo xtask bench mesh`: a bed of spheres (a 20 x 20 square lattice of radius 0.5, side
/// 20, resting under gravity) on a floor meshed with about `n` triangles (an `m x m` grid of
/// jittered points, two triangles per cell), against the same bed on an infinite wall; prints
/// the time per step and the mesh's extra time per particle-step. Wall-clock figures: quote
/// them with the machine's load.
pub fn bench(triangles: &[usize], steps: u64) -> anyhow::Result<()> {
    use mercury::contact::Species;
    use mercury::geometry::{TriangleMesh, Wall};
    use mercury::{NoHooks, NoOutput, Particle, Simulation};
    let side = 20.0;
    let run = |wall: Wall| -> anyhow::Result<f64> {
        let mut sim = Simulation::new("mesh-bench");
        sim.set_domain(DVec3::new(-1.0, -1.0, -1.0), DVec3::new(side + 1.0, side + 1.0, 5.0))?;
        sim.set_gravity(DVec3::new(0.0, 0.0, -1.0))?;
        sim.add_species(Species::linear(6.0 / std::f64::consts::PI, 2e3, 5.0)?);
        sim.add_wall(wall)?;
        for i in 0..20 {
            for j in 0..20 {
                let x = DVec3::new(0.5 + i as f64, 0.5 + j as f64, 0.4995);
                sim.add_particle(Particle::new(x, 0.5))?;
            }
        }
        sim.set_time_step(1e-3)?;
        // Settle, then time.
        sim.set_time_max(50.0 * 1e-3)?;
        sim.solve(&mut NoHooks, &mut NoOutput)?;
        sim.set_time_max(sim.time() + steps as f64 * 1e-3)?;
        let t0 = std::time::Instant::now();
        sim.solve(&mut NoHooks, &mut NoOutput)?;
        Ok(t0.elapsed().as_secs_f64() / steps as f64)
    };
    let plane = run(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
    println!("load: {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    println!("400 spheres on a floor, {steps} steps: infinite wall {:.3} us per step", plane * 1e6);
    println!("triangles  us/step  extra us/step  extra ns per particle-step");
    for &n in triangles {
        let m = ((n as f64 / 2.0).sqrt().round() as usize).max(1);
        let h = side / m as f64;
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut v = Vec::new();
        for i in 0..=m {
            for j in 0..=m {
                let inner = |k: usize| k > 0 && k < m;
                let (ju, jv) =
                    (if inner(i) { 0.6 * h * rnd() } else { 0.0 }, if inner(j) { 0.6 * h * rnd() } else { 0.0 });
                v.push(DVec3::new(i as f64 * h + ju, j as f64 * h + jv, 0.0));
            }
        }
        let id = |i: usize, j: usize| (i * (m + 1) + j) as u32;
        let mut t = Vec::new();
        for i in 0..m {
            for j in 0..m {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let count = t.len();
        let mesh = TriangleMesh::new(v, t, false)?;
        let s = run(Wall::new(mesh)?)?;
        println!("{count:>9}  {:>7.1}  {:>13.1}  {:>26.0}", s * 1e6, (s - plane) * 1e6, (s - plane) * 1e9 / 400.0);
    }
    Ok(())
}

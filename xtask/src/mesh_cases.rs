//! Mesh-wall cases: the rotating drum with lifters of `examples/drum.toml` (its STL made by
//! [`drum_triangles`], `cargo xtask mesh-examples` writes it), whose time-averaged torque
//! must balance the bed's weight moment, and `cargo xtask bench mesh`, the cost of a mesh
//! wall per step for 1e2 to 1e5 triangles.

use std::path::Path;

use anyhow::Context;
use mercury::DVec3;
use mercury::check::worst;
use mercury::io::mesh_file::{read_mesh_triangles, write_ascii_stl};
use mercury::io::{read_data, read_restart, read_wall_loads};

use crate::cases::Case;
use crate::report::Check;
use crate::util::{run_binary, workspace_root};

/// The mesh cases.
pub fn cases() -> Vec<Case> {
    vec![Case { name: "mesh_drum", gold: false, long: false, run: mesh_drum }]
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

/// Writes `examples/drum.stl` from [`drum_triangles`].
pub fn write_examples() -> anyhow::Result<()> {
    let path = workspace_root().join("examples/drum.stl");
    write_ascii_stl(&path, "drum", &drum_triangles())?;
    println!("wrote {}", path.display());
    Ok(())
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
    let stl = workspace_root().join("examples/drum.stl");
    let committed = read_mesh_triangles(&stl)?;
    let made = drum_triangles();
    let off = if committed.len() == made.len() {
        worst(committed.iter().zip(&made).flat_map(|(a, b)| a.iter().zip(b).map(|(p, q)| (*p - *q).length())))
    } else {
        f64::INFINITY
    };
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

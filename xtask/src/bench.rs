//! `cargo xtask bench`: throughput benchmarks (particle-steps per second), not timed tests.

use std::time::Instant;

use mercury::core::{NoHooks, NoOutput};
use mercury::prelude::*;
use rand::{RngExt, SeedableRng};

/// Options of the fcc benchmark (the scene of `shared/peers/README.md`).
#[derive(Debug, Clone, Copy)]
pub struct FccOptions {
    /// Lattice cells per side: N = 4 cells^3 spheres.
    pub cells: usize,
    /// Reduced density: fcc cell side a = (4/rho)^(1/3).
    pub rho: f64,
    /// Steps timed.
    pub steps: u64,
    /// Threads (rayon pool size).
    pub threads: usize,
    /// Run without tangential friction (normal spring-dashpot only).
    pub frictionless: bool,
    /// Use the scalar reference kernels (for profiling comparisons).
    pub reference_kernels: bool,
    /// The contact law.
    pub law: FccLaw,
}

/// The contact law of the fcc benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum FccLaw {
    /// Linear spring-dashpot with Cundall-Strack sliding friction (`lammps_bench.in`).
    #[default]
    Linear,
    /// Hertz with Tsuji damping (e = 0.5) and Mindlin friction, LAMMPS' `pair granular
    /// hertz/material 2.5e6 0.5 0.3 tangential mindlin NULL 1.0 0.5 damping tsuji`
    /// (`lammps_hertz_mindlin.in`).
    HertzMindlin,
}

/// Builds the peer benchmark scene: N = 4 n^3 spheres of diameter 1 and mass 1 (density
/// 6/pi) on an fcc lattice in a periodic cube, no gravity, linear spring k_n = 2e5 with an
/// absolute dashpot 15 (LAMMPS' mass-scaled 30 with m_eff = 1/2), tangential history
/// spring k_t = 2/7 k_n with dashpot 7.5 and Coulomb mu = 0.5, Gaussian velocities of
/// temperature 0.33 (per-component standard deviation 0.574) with zero total momentum,
/// dt = 1e-4.
pub fn fcc_scene(o: &FccOptions) -> anyhow::Result<Simulation> {
    let a = (4.0 / o.rho).cbrt();
    let side = a * o.cells as f64;
    let mut sim = Simulation::new("fcc");
    sim.set_domain(DVec3::ZERO, DVec3::splat(side))?;
    sim.set_periodic([true, true, true])?;
    sim.set_time_step(1e-4)?;
    let density = 6.0 / std::f64::consts::PI;
    let species = match o.law {
        FccLaw::Linear => {
            let species = Species::linear(density, 2e5, 15.0)?;
            if o.frictionless { species } else { with_benchmark_friction(species)? }
        }
        FccLaw::HertzMindlin => {
            let s = Species::hertz_mindlin_tsuji(density, 2.5e6, 0.3, 0.5, 1.0, 0.5)?;
            if o.frictionless { s.with_friction(mercury::contact::FrictionModel::NONE) } else { s }
        }
    };
    sim.add_species(species);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(4928459);
    let basis = [DVec3::ZERO, DVec3::new(0.5, 0.5, 0.0), DVec3::new(0.5, 0.0, 0.5), DVec3::new(0.0, 0.5, 0.5)];
    let mut gauss = || {
        // Box-Muller.
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    };
    let mut velocities = Vec::new();
    let mut positions = Vec::new();
    for ix in 0..o.cells {
        for iy in 0..o.cells {
            for iz in 0..o.cells {
                for b in basis {
                    positions.push((DVec3::new(ix as f64, iy as f64, iz as f64) + b) * a);
                    velocities.push(DVec3::new(gauss(), gauss(), gauss()));
                }
            }
        }
    }
    let n = velocities.len() as f64;
    let mean = velocities.iter().fold(DVec3::ZERO, |s, v| s + *v) / n;
    let ke: f64 = velocities.iter().map(|v| (*v - mean).length_squared()).sum::<f64>() * 0.5;
    // LAMMPS' temperature: KE = (3N - 3)/2 T.
    let scale = (0.33 * (3.0 * n - 3.0) / 2.0 / ke).sqrt();
    for (x, v) in positions.into_iter().zip(velocities) {
        sim.add_particle(Particle::new(x, 0.5).with_velocity((v - mean) * scale))?;
    }
    Ok(sim)
}

fn with_benchmark_friction(s: Species) -> anyhow::Result<Species> {
    // Tangential history spring 2/7 k_n, dashpot 7.5, Coulomb mu = 0.5.
    Ok(s.with_sliding_friction(Friction { stiffness: 57142.857, dissipation: 7.5, coefficient: 0.5 })?)
}

/// Runs the fcc benchmark; returns particle-steps per second.
pub fn fcc(o: &FccOptions) -> anyhow::Result<f64> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(o.threads).build()?;
    pool.install(|| -> anyhow::Result<f64> {
        let mut sim = fcc_scene(o)?;
        sim.set_reference_kernels(o.reference_kernels);
        // Nothing reads orientations here (LAMMPS' `fix nve/sphere` keeps none either).
        sim.set_orientation_tracking(false);
        let n = sim.particles().len();
        // Warm up (first neighbour-list build, first forces) before timing.
        sim.set_time_max(10.0 * sim.time_step())?;
        sim.solve(&mut NoHooks, &mut NoOutput)?;
        let t0 = sim.time();
        sim.set_time_max(t0 + (o.steps as f64 - 0.5) * sim.time_step())?;
        let start = Instant::now();
        let summary = sim.solve(&mut NoHooks, &mut NoOutput)?;
        let secs = start.elapsed().as_secs_f64();
        let contacts = sim.pair_contacts().len() as f64 * 2.0 / n as f64;
        let e = sim.energies();
        println!(
            "fcc: {:?}, kernel {}, N = {n}, rho = {}, {} steps, {} thread(s), {:.2} contacts/sphere, KE = {:.6}, {:.3} s, {} list builds",
            o.law,
            sim.kernel_name(),
            o.rho,
            summary.steps,
            o.threads,
            contacts,
            e.kinetic,
            secs,
            sim.neighbor_list_builds()
        );
        Ok(n as f64 * summary.steps as f64 / secs)
    })
}

/// One scene of `bench versus`: the LAMMPS input and mercury's options.
struct VersusScene {
    label: &'static str,
    input: &'static str,
    rho: f64,
    law: FccLaw,
}

/// `cargo xtask bench versus`: each fcc scene of `shared/peers` through LAMMPS and mercury,
/// runs alternated (LAMMPS, mercury, LAMMPS, ...) so that both see the same machine, N =
/// 16384, `steps` steps; prints each run's particle-steps per second with the load average
/// before it, then the medians and their ratio. LAMMPS' rate is N steps / its "Loop time"
/// (the time loop only, as mercury's is).
pub fn versus(rounds: usize, steps: u64, threads: usize, peers: Option<std::path::PathBuf>) -> anyhow::Result<()> {
    use anyhow::Context;
    let lmp = crate::lammps::binary().ok_or_else(|| anyhow::anyhow!(crate::lammps::MISSING))?;
    let dir = peers.unwrap_or_else(|| crate::util::workspace_root().join("..").join("shared").join("peers"));
    let scenes = [
        VersusScene {
            label: "linear + sliding, dense (rho 1.5027)",
            input: "lammps_bench.in",
            rho: 1.5027,
            law: FccLaw::Linear,
        },
        VersusScene {
            label: "linear + sliding, gas (rho 1.2217)",
            input: "lammps_bench.in",
            rho: 1.2217,
            law: FccLaw::Linear,
        },
        VersusScene {
            label: "Hertz-Mindlin, dense (rho 1.5027)",
            input: "lammps_hertz_mindlin.in",
            rho: 1.5027,
            law: FccLaw::HertzMindlin,
        },
    ];
    let load =
        || std::fs::read_to_string("/proc/loadavg").ok().and_then(|s| s.split_whitespace().next().map(String::from));
    let n = 16384.0;
    println!(
        "bench versus: {} rounds, {steps} steps, {threads} thread(s)/rank(s), LAMMPS {}",
        rounds,
        crate::lammps::version(&lmp)
    );
    let mut table = Vec::new();
    for sc in &scenes {
        let input = dir.join(sc.input);
        anyhow::ensure!(input.is_file(), "{}: no such LAMMPS input (pass --peers DIR)", input.display());
        let (mut peer, mut ours) = (Vec::new(), Vec::new());
        for round in 0..rounds {
            let l = load().unwrap_or_default();
            let mut cmd = if threads > 1 {
                let mut c = std::process::Command::new("mpirun");
                c.args(["--allow-run-as-root", "-np", &threads.to_string()]).arg(&lmp);
                c
            } else {
                std::process::Command::new(&lmp)
            };
            let out = cmd
                .arg("-in")
                .arg(&input)
                .args(["-var", "n", "16", "-var", "rho", &sc.rho.to_string(), "-var", "steps", &steps.to_string()])
                .args(["-log", "none"])
                .current_dir(std::env::temp_dir())
                .output()
                .with_context(|| format!("running {}", lmp.display()))?;
            let secs = loop_time(&String::from_utf8_lossy(&out.stdout))
                .ok_or_else(|| anyhow::anyhow!("{}: no `Loop time` line in LAMMPS' output", input.display()))?;
            let p = n * steps as f64 / secs;
            println!("  {} round {}: LAMMPS {p:.4e} (load {l})", sc.label, round + 1);
            peer.push(p);
            let l = load().unwrap_or_default();
            let o = FccOptions {
                cells: 16,
                rho: sc.rho,
                steps,
                threads,
                frictionless: false,
                reference_kernels: false,
                law: sc.law,
            };
            let m = fcc(&o)?;
            println!("  {} round {}: mercury {m:.4e} (load {l})", sc.label, round + 1);
            ours.push(m);
        }
        table.push((sc.label, median(&mut peer), median(&mut ours)));
    }
    println!("| scene | LAMMPS particle-steps/s | mercury particle-steps/s | mercury / LAMMPS |");
    println!("|---|---|---|---|");
    for (label, p, m) in &table {
        println!("| {label} | {p:.3e} | {m:.3e} | {:.2} |", m / p);
    }
    Ok(())
}

/// Seconds of LAMMPS' `Loop time of T on ...` line.
fn loop_time(text: &str) -> Option<f64> {
    text.lines().find_map(|l| l.strip_prefix("Loop time of ")?.split_whitespace().next()?.parse().ok())
}

/// The median (the mean of the middle two for an even count); NaN for none.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        k if k % 2 == 1 => v[k / 2],
        k => 0.5 * (v[k / 2 - 1] + v[k / 2]),
    }
}

/// Options of the scaling benchmark.
#[derive(Debug, Clone)]
pub struct ScalingOptions {
    /// Particle counts.
    pub sizes: Vec<usize>,
    /// Size ratios r_max / r_min (radii uniform in [r_max / ratio, r_max]).
    pub ratios: Vec<f64>,
    /// Timed steps per run.
    pub steps: u64,
    /// Threads.
    pub threads: usize,
}

/// One row of the scaling benchmark.
#[derive(Debug, Clone)]
pub struct ScalingRow {
    /// Particles.
    pub n: usize,
    /// Size ratio.
    pub ratio: f64,
    /// Broad phase used.
    pub broad_phase: &'static str,
    /// Wall-clock nanoseconds per particle-step with the default skin (the list rebuilt
    /// only when a particle has moved half the skin).
    pub ns_per_particle_step: f64,
    /// Wall-clock nanoseconds per particle-step with skin 0: the broad phase runs at every
    /// step, so this is dominated by its cost.
    pub ns_per_particle_step_rebuild: f64,
    /// Contacts per particle at the end.
    pub contacts_per_particle: f64,
    /// Neighbour-list builds during the timed steps (default skin).
    pub builds: u64,
}

/// Solid fraction of the scaling scene, the same for every size ratio.
pub const SCALING_SOLID_FRACTION: f64 = 0.3;

/// A periodic granular gas for the scaling benchmark: `n` spheres with radii uniform in
/// `[1/ratio, 1]` at solid fraction [`SCALING_SOLID_FRACTION`] whatever the ratio, placed
/// by random sequential addition (largest first, no overlap), then numbered in cell order
/// (as an engine that sorts its particles would hold them); random velocities of order 1,
/// linear spring-dashpot with sliding friction, dt = t_c / 50 of the smallest pair.
pub fn scaling_scene(n: usize, ratio: f64, seed: u64) -> anyhow::Result<Simulation> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let rmin = 1.0 / ratio;
    let mut radii: Vec<f64> = (0..n).map(|_| rmin + (1.0 - rmin) * rng.random::<f64>()).collect();
    radii.sort_by(|a, b| b.total_cmp(a));
    let volume: f64 = radii.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r).sum();
    let side = (volume / SCALING_SOLID_FRACTION).cbrt();
    // Random sequential addition on a hash grid of cell 2 r_max (periodic).
    let cells = ((side / 2.0).floor() as usize).max(1);
    let h = side / cells as f64;
    let cell_of = |x: DVec3| -> [usize; 3] {
        let c = |v: f64| ((v / h) as usize).min(cells - 1);
        [c(x.x), c(x.y), c(x.z)]
    };
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); cells * cells * cells];
    let mut pos: Vec<DVec3> = Vec::with_capacity(n);
    for (k, &r) in radii.iter().enumerate() {
        let mut tries = 0;
        let x = loop {
            tries += 1;
            if tries > 100_000 {
                anyhow::bail!(
                    "scaling scene: no room for particle {k} of radius {r} at solid fraction {SCALING_SOLID_FRACTION}"
                );
            }
            let x = DVec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * side;
            let c = cell_of(x);
            let mut free = true;
            'search: for dx in [cells - 1, 0, 1] {
                for dy in [cells - 1, 0, 1] {
                    for dz in [cells - 1, 0, 1] {
                        let (i, j, l) = ((c[0] + dx) % cells, (c[1] + dy) % cells, (c[2] + dz) % cells);
                        for &o in &grid[(i * cells + j) * cells + l] {
                            let mut d = x - pos[o];
                            d -= (d / side).round() * side;
                            if d.length_squared() < (r + radii[o]).powi(2) {
                                free = false;
                                break 'search;
                            }
                        }
                    }
                }
            }
            if free {
                break x;
            }
        };
        let c = cell_of(x);
        grid[(c[0] * cells + c[1]) * cells + c[2]].push(k);
        pos.push(x);
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&k| {
        let c = cell_of(pos[k]);
        (c[2], c[1], c[0])
    });
    let mut sim = Simulation::new("scaling");
    sim.set_domain(DVec3::ZERO, DVec3::splat(side))?;
    sim.set_periodic([true, true, true])?;
    sim.add_species(Species::linear(1.0, 1e4, 5.0)?.with_sliding_friction(Friction {
        stiffness: 3e3,
        dissipation: 2.0,
        coefficient: 0.5,
    })?);
    let m_small = 4.0 / 3.0 * std::f64::consts::PI * rmin.powi(3);
    let tc = Species::linear(1.0, 1e4, 5.0)?.normal.collision_time(0.5 * m_small)?;
    sim.set_time_step(tc / 50.0)?;
    for k in order {
        let v = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
        sim.add_particle(Particle::new(pos[k], radii[k]).with_velocity(v))?;
    }
    Ok(sim)
}

/// Runs the scaling benchmark with linked cells and with the hierarchical grid.
pub fn scaling(o: &ScalingOptions) -> anyhow::Result<Vec<ScalingRow>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(o.threads).build()?;
    pool.install(|| {
        let mut rows = Vec::new();
        for &n in &o.sizes {
            for &ratio in &o.ratios {
                for bp in ["linked cells", "hgrid"] {
                    let run = |skin: Option<f64>| -> anyhow::Result<(f64, u64, f64)> {
                        let mut sim = scaling_scene(n, ratio, 1)?;
                        let strategy: Box<dyn mercury::broad_phase::BroadPhase> = match bp {
                            "hgrid" => Box::new(mercury::broad_phase::HGrid::new()),
                            _ => Box::new(mercury::broad_phase::LinkedCells::new()),
                        };
                        sim.set_broad_phase(strategy);
                        if let Some(s) = skin {
                            sim.set_skin(s)?;
                        }
                        // A few steps first: lists, history and caches warm.
                        sim.set_time_max(20.0 * sim.time_step())?;
                        sim.solve(&mut NoHooks, &mut NoOutput)?;
                        let builds0 = sim.neighbor_list_builds();
                        sim.set_time_max(sim.time() + (o.steps as f64 - 0.5) * sim.time_step())?;
                        let start = Instant::now();
                        let s = sim.solve(&mut NoHooks, &mut NoOutput)?;
                        let secs = start.elapsed().as_secs_f64();
                        let contacts = 2.0 * sim.pair_contacts().len() as f64 / n as f64;
                        Ok((secs * 1e9 / (n as f64 * s.steps as f64), sim.neighbor_list_builds() - builds0, contacts))
                    };
                    let (ns, builds, contacts) = run(None)?;
                    let (ns_rebuild, _, _) = run(Some(0.0))?;
                    let row = ScalingRow {
                        n,
                        ratio,
                        broad_phase: if bp == "hgrid" { "hgrid" } else { "linked cells" },
                        ns_per_particle_step: ns,
                        ns_per_particle_step_rebuild: ns_rebuild,
                        contacts_per_particle: contacts,
                        builds,
                    };
                    println!(
                        "N = {:>8}  ratio 1:{:<3}  {:<12}  {:>7.1} ns/particle-step  {:>7.1} ns with a build every step  {:.2} contacts/particle  {} builds",
                        row.n, row.ratio, row.broad_phase, row.ns_per_particle_step, row.ns_per_particle_step_rebuild, row.contacts_per_particle, row.builds
                    );
                    rows.push(row);
                }
            }
        }
        Ok(rows)
    })
}

/// Times `steps` steps of `sim` after a short warm-up; returns particle-steps per second.
fn time_steps(sim: &mut Simulation, steps: u64) -> anyhow::Result<f64> {
    sim.set_time_max(sim.time() + 10.0 * sim.time_step())?;
    sim.solve(&mut NoHooks, &mut NoOutput)?;
    sim.set_time_max(sim.time() + (steps as f64 - 0.5) * sim.time_step())?;
    let start = Instant::now();
    let s = sim.solve(&mut NoHooks, &mut NoOutput)?;
    Ok(sim.particles().len() as f64 * s.steps as f64 / start.elapsed().as_secs_f64())
}

/// A periodic layer of `n x n` particles (3D: one free layer of spheres; 2D: disks) on a square lattice of spacing 0.98 d (every particle touches four
/// neighbours), random velocities of 0.1, linear spring-dashpot k = 2e5, dt = 1e-4.
fn layer(n: usize, dim: Dimension) -> anyhow::Result<Simulation> {
    let a = 0.98;
    let side = a * n as f64;
    let mut sim = Simulation::new("reduced");
    sim.set_dimension(dim);
    match dim {
        Dimension::Two => {
            sim.set_domain(DVec3::ZERO, DVec3::new(side, side, 0.0))?;
            sim.set_periodic([true, true, false])?;
        }
        Dimension::Three => {
            sim.set_domain(DVec3::ZERO, DVec3::new(side, side, a))?;
            sim.set_periodic([true, true, false])?;
        }
    }
    sim.set_time_step(1e-4)?;
    sim.add_species(Species::linear(6.0 / std::f64::consts::PI, 2e5, 15.0)?);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    for i in 0..n {
        for j in 0..n {
            let x = DVec3::new(
                (i as f64 + 0.5) * a,
                (j as f64 + 0.5) * a,
                if dim == Dimension::Two { 0.0 } else { 0.5 * a },
            );
            let mut v = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0) * 0.2;
            if dim == Dimension::Three {
                v.z = (rng.random::<f64>() - 0.5) * 0.2;
            }
            sim.add_particle(Particle::new(x, 0.5).with_velocity(v))?;
        }
    }
    Ok(sim)
}

/// `cargo xtask bench reduced`: the fcc scene (N = 4 8^3 = 2048, 12 contacts per sphere)
/// with the reduced model (no friction: no rotation, no history, blocked linear kernel)
/// against the same scene with the full model switched on but inert (sliding friction with
/// mu = 0 on the general kernel, rotation integrated), and a 2D layer of disks against the
/// same layer of spheres in 3D. Prints particle-steps per second (one thread).
pub fn reduced(steps: u64) -> anyhow::Result<()> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    pool.install(|| -> anyhow::Result<()> {
        let o = FccOptions {
            cells: 8,
            rho: 1.5027,
            steps,
            threads: 1,
            frictionless: true,
            reference_kernels: false,
            law: FccLaw::Linear,
        };
        let mut rows = Vec::new();
        let mut reduced = fcc_scene(&o)?;
        rows.push(("fcc, reduced model", reduced.model_summary(), time_steps(&mut reduced, steps)?));
        let mut full = fcc_scene(&o)?;
        let s = full.species().get(0).cloned().ok_or_else(|| anyhow::anyhow!("no species"))?;
        let inert = s.with_sliding_friction(Friction { stiffness: 57142.857, dissipation: 7.5, coefficient: 0.0 })?;
        full.species_mut().update(0, |x| *x = inert)?;
        full.set_full_model(true);
        rows.push(("fcc, full model (mu = 0)", full.model_summary(), time_steps(&mut full, steps)?));
        let ke_r = reduced.energies().kinetic;
        let ke_f = full.energies().kinetic;
        for (dim, name) in [(Dimension::Two, "layer 64x64, 2D disks"), (Dimension::Three, "layer 64x64, 3D spheres")] {
            let mut sim = layer(64, dim)?;
            rows.push((name, sim.model_summary(), time_steps(&mut sim, steps)?));
        }
        println!("| scene | model | particle-steps/s |\n|---|---|---|");
        for (name, model, ps) in &rows {
            println!("| {name} | {model} | {ps:.3e} |");
        }
        println!(
            "reduced/full: {:.2}x; 2D/3D: {:.2}x; kinetic energy reduced {ke_r:.12e}, full {ke_f:.12e}",
            rows[0].2 / rows[1].2,
            rows[2].2 / rows[3].2
        );
        Ok(())
    })
}

/// CPU seconds used by the calling thread so far (user + system, from
/// `/proc/thread-self/stat`, in Linux's USER_HZ = 100 ticks per second): on a shared machine
/// a better measure of one core's work than wall time. NaN where unavailable.
fn thread_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/thread-self/stat") else { return f64::NAN };
    // Fields after the command name (in parentheses): state is field 3, utime 14, stime 15.
    let Some(rest) = stat.rfind(')').map(|i| &stat[i + 1..]) else { return f64::NAN };
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (f.get(11).and_then(|x| x.parse::<f64>().ok()), f.get(12).and_then(|x| x.parse::<f64>().ok())) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// `cargo xtask bench cg`: the cost of one coarse-graining pass (`mercury_cg::Coarse::add`)
/// over one state of the fcc scene (N = 4 cells^3 compressed spheres, 12 contacts each)
/// on 3D grids, against particles, points and width; and the cost of coarse-graining a run
/// in-run (`mercury::io::cg::CgOutput`) against writing the `.data` + `.fstat` records it
/// replaces, on the same run (`in_run_only`: that part only). Everything on one thread
/// (a one-thread pool: the CPU seconds printed are the whole work).
pub fn cg(cells: usize, steps: u64, in_run_only: bool) -> anyhow::Result<()> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    pool.install(|| cg_on_one_thread(cells, steps, in_run_only))
}

fn cg_on_one_thread(cells: usize, steps: u64, in_run_only: bool) -> anyhow::Result<()> {
    use mercury::cg::{CgSettings, Coarse, Grid, KernelKind, Snapshot};
    let o = FccOptions {
        cells,
        rho: 1.5027,
        steps,
        threads: 1,
        frictionless: false,
        reference_kernels: false,
        law: FccLaw::Linear,
    };
    let mut sim = fcc_scene(&o)?;
    sim.set_time_max(1.5 * sim.time_step())?;
    sim.solve(&mut NoHooks, &mut NoOutput)?;
    let t0 = Instant::now();
    let snap = Snapshot::from_simulation(&sim);
    println!(
        "cg: N = {}, {} contacts, snapshot taken in {:.3} s",
        snap.particles.len(),
        snap.contacts.len(),
        t0.elapsed().as_secs_f64()
    );
    // Writing one record: .data + .fstat text against the binary record (particles and
    // contacts), into memory and then to a file.
    let dir = std::env::temp_dir().join(format!("mercury-cg-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let (t, c) = (Instant::now(), thread_cpu_seconds());
    let mut text = String::new();
    mercury::io::formats::write_data_record(&mut text, &sim);
    let data_len = text.len();
    mercury::io::formats::write_fstat_record(&mut text, &sim);
    std::fs::write(dir.join("one.data+fstat"), &text)?;
    let text_secs = t.elapsed().as_secs_f64();
    let text_cpu = thread_cpu_seconds() - c;
    let (t, c) = (Instant::now(), thread_cpu_seconds());
    let mut bytes = Vec::new();
    mercury::io::binary::write_record(&mut bytes, &Snapshot::from_simulation(&sim));
    std::fs::write(dir.join("one.mbin"), &bytes)?;
    let bin_secs = t.elapsed().as_secs_f64();
    let bin_cpu = thread_cpu_seconds() - c;
    println!(
        "cg: one record: .data {data_len} B + .fstat {} B written in {text_secs:.3} s ({text_cpu:.2} s CPU); .mbin {} B (snapshot included) in {bin_secs:.3} s ({bin_cpu:.2} s CPU)",
        text.len() - data_len,
        bytes.len()
    );
    let side = sim.domain_max().x;
    let runs: [(usize, KernelKind, f64); 8] = [
        (46, KernelKind::Gauss, 0.5),
        (46, KernelKind::Lucy, 1.5),
        (46, KernelKind::Heaviside, 1.5),
        (46, KernelKind::Lucy, 0.75),
        (46, KernelKind::Lucy, 3.0),
        (23, KernelKind::Lucy, 1.5),
        (32, KernelKind::Lucy, 1.5),
        (64, KernelKind::Lucy, 1.5),
    ];
    for (n, kind, w) in runs.into_iter().filter(|_| !in_run_only) {
        let grid = Grid::new(DVec3::ZERO, DVec3::splat(side), [n, n, n])?;
        let mut acc = Coarse::new(CgSettings::new(grid, kind, w))?;
        let (t, c) = (Instant::now(), thread_cpu_seconds());
        acc.add(&snap)?;
        let secs = t.elapsed().as_secs_f64();
        let cpu = thread_cpu_seconds() - c;
        println!(
            "cg: {n}^3 = {} points, {} width {w} (cut-off {}): {secs:.3} s ({cpu:.2} s CPU)",
            n * n * n,
            kind.name(),
            acc.kernel().cutoff()
        );
    }
    // In-run: the same scene, `steps` steps, a record every steps/2 steps (and the last).
    let every = (steps / 2).max(1);
    let time = |label: &str, out: &mut dyn mercury::core::Output| -> anyhow::Result<f64> {
        let mut sim = fcc_scene(&o)?;
        sim.set_time_max((steps as f64 - 0.5) * sim.time_step())?;
        let (t, c) = (Instant::now(), thread_cpu_seconds());
        sim.solve(&mut NoHooks, out)?;
        let secs = t.elapsed().as_secs_f64();
        let cpu = thread_cpu_seconds() - c;
        println!("cg: in-run, {steps} steps, a record every {every}: {label}: {secs:.3} s ({cpu:.2} s CPU)");
        Ok(cpu)
    };
    let none = time("no output", &mut NoOutput)?;
    let mut files = {
        let mut s = OutputSettings::none();
        s.data = FileSpec::every(every);
        s.fstat = FileSpec::every(every);
        FileOutput::new(&dir, "bench", s)?
    };
    let written = time(".data + .fstat", &mut files)?;
    let grid = Grid::new(DVec3::ZERO, DVec3::splat(sim.domain_max().x), [20, 20, 20])?;
    let mut cgo = mercury::io::cg::CgOutput::new(
        &dir,
        "bench",
        CgSettings::new(grid, KernelKind::Lucy, 1.5),
        FileSpec::every(every),
        0.0,
        false,
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let cg = time("in-run CG (20^3 points, Lucy 1.5)", &mut cgo)?;
    println!("cg: output cost over the bare run (CPU): files {:.2} s, in-run CG {:.2} s", written - none, cg - none);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

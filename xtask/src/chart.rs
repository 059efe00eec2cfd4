//! `cargo xtask chart --out DIR`: speed against accuracy. Writes SVG and PNG charts and the
//! CSV tables behind them:
//!
//! * `collision_{linear,hertz}[_e05]_{error,cost}`: restitution and contact-time error of a
//!   head-on collision (elastic, and e = 0.5) against dt/t_c and against wall time, per
//!   integrator, with LAMMPS' `pair granular` beside them when `lmp` is installed;
//! * `collision_adhesive_error`: the exit-speed error of an adhesive head-on collision
//!   (reversible, irreversible, JKR) against dt/t_c, worst over the contact onset's phase;
//! * `stiffness_{cooling,bed}`: Haff's tau of a 2D free-cooling gas and the height of a
//!   settled bed against stiffness and against wall time (k-independence);
//! * `broad_phase`: wall time of one `find_pairs` per particle against N and polydispersity
//!   on the equal-solid-fraction gas of `cargo xtask bench scaling`, linked cells and
//!   the hierarchical grid;
//! * `stability_limits`: the measured critical dt/t_c per integrator and contact law.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use mercury::core::{Integrator, NoHooks, NoOutput};
use mercury::prelude::*;
use plotters::coord::Shift;
use plotters::prelude::*;
use rand::{RngExt, SeedableRng};

use crate::stability::{CollisionLaw, CollisionRow, collision, k_independence, lammps_collision, stability_table};

/// Registers the facade's embedded font (`mercury::plot::FONT`) once.
fn register_fonts() -> anyhow::Result<()> {
    mercury::plot::register_fonts().map_err(anyhow::Error::msg)
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// One curve: label and points.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Dashed: a second metric of the series before it, drawn in its colour.
    pub dashed: bool,
}

/// A chart: title, axis descriptions (with units), log axes.
pub struct Chart<'a> {
    /// Title.
    pub title: &'a str,
    /// x axis description.
    pub x: &'a str,
    /// y axis description.
    pub y: &'a str,
    /// log10 x axis.
    pub log_x: bool,
    /// log10 y axis.
    pub log_y: bool,
    /// Tick labels for x (category axes), or empty.
    pub x_names: &'a [&'a str],
}

fn tf(v: f64, log: bool) -> f64 {
    if log { v.log10() } else { v }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Chart,
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error + Send + Sync>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| (!c.log_x || *x > 0.0) && (!c.log_y || *y > 0.0) && x.is_finite() && y.is_finite())
        .map(|(x, y)| (tf(x, c.log_x), tf(y, c.log_y)))
        .collect();
    let range = |v: Vec<f64>| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        if lo > hi {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 0.5, hi + 0.5)
        } else {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
    };
    let (x0, x1) = if c.x_names.is_empty() {
        range(pts.iter().map(|p| p.0).collect())
    } else {
        (-0.3, c.x_names.len() as f64 - 0.7)
    };
    let (y0, y1) = range(pts.iter().map(|p| p.1).collect());
    let mut chart = ChartBuilder::on(root)
        .caption(c.title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let fmt = |v: f64, log: bool| {
        if !log {
            return format!("{v:.3}");
        }
        let x = 10f64.powf(v);
        if (1e-2..1e4).contains(&x) {
            // Two significant digits.
            let digits = (1 - x.log10().floor() as i32).max(0) as usize;
            format!("{x:.digits$}")
        } else {
            format!("{x:.1e}")
        }
    };
    let x_fmt = |v: &f64| {
        if c.x_names.is_empty() {
            fmt(*v, c.log_x)
        } else {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 {
                c.x_names.get(i as usize).unwrap_or(&"").to_string()
            } else {
                String::new()
            }
        }
    };
    let y_fmt = |v: &f64| fmt(*v, c.log_y);
    let x_desc = if c.log_x { format!("{} (log scale)", c.x) } else { c.x.to_string() };
    let y_desc = if c.log_y { format!("{} (log scale)", c.y) } else { c.y.to_string() };
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(if c.x_names.is_empty() { 10 } else { 2 * c.x_names.len() })
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    // Each solid series takes the next colour; a dashed one (a second metric of the same
    // code) keeps the colour of the solid series before it.
    let mut solid = 0usize;
    for s in series.iter() {
        if !s.dashed {
            solid += 1;
        }
        let color = COLORS[solid.saturating_sub(1) % COLORS.len()];
        let points: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| (!c.log_x || *x > 0.0) && (!c.log_y || *y > 0.0) && x.is_finite() && y.is_finite())
            .map(|(x, y)| (tf(x, c.log_x), tf(y, c.log_y)))
            .collect();
        let style = color.stroke_width(2);
        if s.dashed {
            chart.draw_series(DashedLineSeries::new(points.clone(), 8, 5, style))?;
            chart
                .draw_series(points.iter().map(|&p| TriangleMarker::new(p, 5, color.filled())))?
                .label(s.label.clone())
                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 5, color.filled()));
        } else {
            // Separate segments: a wide polyline's miter joins spike on the bitmap backend
            // (plotters-rs/plotters#549).
            chart.draw_series(points.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], style)))?;
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))?
                .label(s.label.clone())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .draw()?;
    root.present()?;
    Ok(())
}

/// Writes `DIR/NAME.svg` and `DIR/NAME.png`.
pub fn write_chart(dir: &Path, name: &str, c: &Chart, series: &[Series]) -> anyhow::Result<()> {
    register_fonts()?;
    let size = (1000, 620);
    let svg = dir.join(format!("{name}.svg"));
    let png = dir.join(format!("{name}.png"));
    draw(&SVGBackend::new(&svg, size).into_drawing_area(), c, series)
        .map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", svg.display()))?;
    draw(&BitMapBackend::new(&png, size).into_drawing_area(), c, series)
        .map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", png.display()))?;
    Ok(())
}

fn write_csv(dir: &Path, name: &str, text: &str) -> anyhow::Result<()> {
    let p = dir.join(format!("{name}.csv"));
    std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))
}

/// Integrators charted for elastic collisions (the half-step variant differs only with
/// dissipation) and for dissipative ones.
const CHARTED: [Integrator; 3] = [Integrator::VelocityVerlet, Integrator::SymplecticEuler, Integrator::ForestRuth];
const CHARTED_DAMPED: [Integrator; 4] = [
    Integrator::VelocityVerlet,
    Integrator::VelocityVerletHalfStep,
    Integrator::SymplecticEuler,
    Integrator::ForestRuth,
];

/// One code's rows of a collision panel: its name and a row per dt/t_c.
type Rows = (String, Vec<CollisionRow>);

/// The error-against-dt and error-against-cost panels of one collision: mercury's
/// integrators and, when `lmp` is installed, LAMMPS (`pair granular`, `fix nve/sphere`) on
/// the same panels; wall times are the fastest of three runs of one collision (a two-particle
/// run: per-step overhead, not throughput; the machine that drew the committed charts was
/// shared, so they are noisy).
fn collisions(dir: &Path) -> anyhow::Result<()> {
    let ratios = [0.005, 0.01, 0.02, 0.04, 0.08, 0.16];
    let lmp = crate::lammps::binary();
    match &lmp {
        Some(l) => println!("chart: LAMMPS beside mercury: {}", crate::lammps::version(l)),
        None => println!("chart: {}: the collision charts show mercury only", crate::lammps::MISSING),
    }
    for (law, e, tag, title) in [
        (CollisionLaw::Linear, 1.0, "linear", "elastic linear collision"),
        (CollisionLaw::Hertz, 1.0, "hertz", "elastic Hertz collision"),
        (CollisionLaw::Linear, 0.5, "linear_e05", "linear collision, e = 0.5"),
        (CollisionLaw::Hertz, 0.5, "hertz_e05", "Hertz collision, e = 0.5"),
    ] {
        let mut csv = String::from("code,dt_over_tc,restitution_error,contact_time_error,wall_seconds\n");
        let mut codes: Vec<Rows> = Vec::new();
        for &integrator in if e == 1.0 { &CHARTED[..] } else { &CHARTED_DAMPED[..] } {
            let mut rows = Vec::new();
            for &r in &ratios {
                rows.push(collision(law, e, integrator, r)?);
            }
            codes.push((integrator.name().to_string(), rows));
        }
        if let Some(l) = &lmp {
            let rows = ratios.iter().map(|&r| lammps_collision(l, law, e, r)).collect::<anyhow::Result<_>>()?;
            codes.push(("LAMMPS (nve/sphere)".into(), rows));
        }
        let mut by_dt = Vec::new();
        let mut by_cost = Vec::new();
        let e_label = if e == 1.0 { "|e - 1|".to_string() } else { format!("|e/{e} - 1|") };
        for (n, rows) in &codes {
            for row in rows {
                writeln!(
                    csv,
                    "{n},{},{:e},{:e},{:e}",
                    row.ratio, row.restitution_error, row.contact_time_error, row.wall_seconds
                )?;
            }
            by_dt.push(Series {
                label: format!("{n}: {e_label}"),
                points: rows.iter().map(|r| (r.ratio, r.restitution_error)).collect(),
                dashed: false,
            });
            by_dt.push(Series {
                label: format!("{n}: |t/t_c - 1|"),
                points: rows.iter().map(|r| (r.ratio, r.contact_time_error)).collect(),
                dashed: true,
            });
            by_cost.push(Series {
                label: format!("{n}: {e_label}"),
                points: rows.iter().map(|r| (r.wall_seconds, r.restitution_error)).collect(),
                dashed: false,
            });
            by_cost.push(Series {
                label: format!("{n}: |t/t_c - 1|"),
                points: rows.iter().map(|r| (r.wall_seconds, r.contact_time_error)).collect(),
                dashed: true,
            });
        }
        write_csv(dir, &format!("collision_{tag}"), &csv)?;
        let t1 = format!("Error against time step: {title}");
        let c =
            Chart { title: &t1, x: "dt / t_c (-)", y: "relative error (-)", log_x: true, log_y: true, x_names: &[] };
        write_chart(dir, &format!("collision_{tag}_error"), &c, &by_dt)?;
        let t2 = format!("Error against cost: {title}");
        let c = Chart {
            title: &t2,
            x: "wall time per collision (s)",
            y: "relative error (-)",
            log_x: true,
            log_y: true,
            x_names: &[],
        };
        write_chart(dir, &format!("collision_{tag}_cost"), &c, &by_cost)?;
        println!("chart: collision_{tag} done");
    }
    adhesive_collisions(dir)
}

/// The adhesive head-on collision (`stability::adhesive_collision`: reversible and
/// irreversible linear adhesion on a linear spring, linear JKR on elastic Hertz): the
/// exit-speed error against dt/t_c, the largest over 16 contact onsets within a step, for
/// mercury's default scheme and MercuryDPM's (half-step velocities, no onset treatment).
fn adhesive_collisions(dir: &Path) -> anyhow::Result<()> {
    use crate::stability::{AdhesiveLaw, adhesive_worst_over_phases};
    let ratios = [0.0025, 0.005, 0.01, 0.02, 0.04, 0.08];
    let mut csv = String::from("law,integrator,dt_over_tc,exit_speed_error_worst_of_16_onsets,wall_seconds\n");
    let mut series = Vec::new();
    for integrator in [Integrator::VelocityVerlet, Integrator::VelocityVerletHalfStep] {
        for law in AdhesiveLaw::ALL {
            let mut points = Vec::new();
            for &r in &ratios {
                let (err, wall) = adhesive_worst_over_phases(law, integrator, r, 16)?;
                writeln!(csv, "{},{},{r},{err:e},{wall:e}", law.name(), integrator.name())?;
                points.push((r, err));
            }
            series.push(Series { label: format!("{}: {}", integrator.name(), law.name()), points, dashed: false });
        }
    }
    write_csv(dir, "collision_adhesive", &csv)?;
    let c = Chart {
        title: "Error against time step: adhesive collision (worst of 16 onsets)",
        x: "dt / t_c (-)",
        y: "exit speed error |v/v_exact - 1| (-)",
        log_x: true,
        log_y: true,
        x_names: &[],
    };
    write_chart(dir, "collision_adhesive_error", &c, &series)?;
    println!("chart: collision_adhesive done");
    Ok(())
}

/// Haff's tau of a periodic 2D gas of 400 disks (radius 0.5, density 1/(pi r^2): unit mass,
/// solid fraction 0.2, e = 0.9) with stiffness `k` (dt = t_c/50), from the granular
/// temperature after t = 1: `T(t) = T0 / (1 + t/tau)^2`.
pub fn cooling_tau(k: f64) -> anyhow::Result<f64> {
    let (n, r) = (400usize, 0.5);
    let side = (n as f64 * std::f64::consts::PI * r * r / 0.2).sqrt();
    let mut sim = Simulation::new("cooling");
    sim.set_dimension(Dimension::Two);
    sim.set_domain(DVec3::ZERO, DVec3::new(side, side, 0.0))?;
    sim.set_periodic([true, true, false])?;
    let rho = 1.0 / (std::f64::consts::PI * r * r);
    let m_red = 0.5;
    let law = LinearViscoelastic::new(k, 0.0)?;
    let tc0 = law.collision_time(m_red)?;
    let law = LinearViscoelastic::for_reduced_mass(tc0, 0.9, m_red)?;
    sim.add_species(Species::linear(rho, law.stiffness, law.dissipation)?);
    let tc = law.collision_time(m_red)?;
    sim.set_time_step(tc / 50.0)?;
    let per = (n as f64).sqrt().ceil() as usize;
    let a = side / per as f64;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut vs = Vec::new();
    for i in 0..n {
        let v = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0);
        vs.push((DVec3::new(((i % per) as f64 + 0.5) * a, ((i / per) as f64 + 0.5) * a, 0.0), v));
    }
    let mean = vs.iter().fold(DVec3::ZERO, |s, (_, v)| s + *v) / n as f64;
    for (x, v) in vs {
        sim.add_particle(Particle::new(x, r).with_velocity(v - mean))?;
    }
    let temp = |s: &Simulation| s.particles().velocity().iter().map(|v| v.length_squared()).sum::<f64>() / n as f64;
    let t0 = temp(&sim);
    let t_end = 10.0;
    sim.set_time_max(t_end)?;
    sim.solve(&mut NoHooks, &mut NoOutput)?;
    let t1 = temp(&sim);
    Ok(sim.time() / ((t0 / t1).sqrt() - 1.0))
}

/// Height of a settled bed: 125 spheres (radius 0.5, unit density) dropped from a loose
/// 5x5x5 lattice into a 5x5 box under gravity 1, linear spring-dashpot with restitution 0.5
/// at stiffness `k` (dt = t_c/50); after t = 30, the mean height of the particle centres.
pub fn bed_height(k: f64) -> anyhow::Result<f64> {
    let r = 0.5;
    let mut sim = Simulation::new("bed");
    let w = 5.0;
    sim.set_domain(DVec3::ZERO, DVec3::new(w, w, 12.0))?;
    let m = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let law = LinearViscoelastic::new(k, 0.0)?;
    let tc0 = law.collision_time(0.5 * m)?;
    let law = LinearViscoelastic::for_reduced_mass(tc0, 0.5, 0.5 * m)?;
    sim.add_species(Species::linear(1.0, law.stiffness, law.dissipation)?);
    sim.set_time_step(law.collision_time(0.5 * m)? / 50.0)?;
    sim.set_gravity(DVec3::new(0.0, 0.0, -1.0))?;
    sim.add_wall(Wall::infinite(DVec3::NEG_Z, 0.0)?)?;
    sim.add_wall(Wall::infinite(DVec3::NEG_X, 0.0)?)?;
    sim.add_wall(Wall::infinite(DVec3::X, w)?)?;
    sim.add_wall(Wall::infinite(DVec3::NEG_Y, 0.0)?)?;
    sim.add_wall(Wall::infinite(DVec3::Y, w)?)?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    for ix in 0..5 {
        for iy in 0..5 {
            for iz in 0..5 {
                let j = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0) * 0.02;
                let x = DVec3::new(ix as f64 + 0.5, iy as f64 + 0.5, 1.0 + 2.1 * iz as f64) + j;
                sim.add_particle(Particle::new(x, r * 0.98))?;
            }
        }
    }
    sim.set_time_max(30.0)?;
    sim.solve(&mut NoHooks, &mut NoOutput)?;
    let p = sim.particles().position();
    Ok(p.iter().map(|x| x.z).sum::<f64>() / p.len() as f64)
}

/// An observable of a scene at a stiffness.
type Observable = fn(f64) -> anyhow::Result<f64>;

/// A group of charts.
type Group = fn(&Path) -> anyhow::Result<()>;

fn stiffness(dir: &Path) -> anyhow::Result<()> {
    let mut csv = String::from("scene,stiffness,observable,wall_seconds,change_from_half_k\n");
    let mut by_k = Vec::new();
    let mut by_cost = Vec::new();
    let scenes: [(&str, &str, f64, Observable); 2] =
        [("free cooling", "Haff tau", 1e3, cooling_tau), ("settled bed", "bed height", 1e3, bed_height)];
    for (scene, what, k0, f) in scenes {
        let ki = k_independence(k0, 4, f)?;
        print!("{scene}:\n{}", ki.report(what));
        let changes = ki.changes();
        let first = ki.runs.last().map_or(1.0, |r| r.1);
        for (i, (k, o, w)) in ki.runs.iter().enumerate() {
            let ch = if i == 0 { String::new() } else { format!("{:e}", changes[i - 1]) };
            writeln!(csv, "{scene},{k},{o:e},{w:e},{ch}")?;
        }
        // Normalised by the stiffest run so that both scenes share the axes.
        by_k.push(Series {
            label: format!("{scene}: {what} / value at 16 k0"),
            points: ki.runs.iter().map(|r| (r.0, r.1 / first)).collect(),
            dashed: false,
        });
        by_cost.push(Series {
            label: format!("{scene}: {what} / value at 16 k0"),
            points: ki.runs.iter().map(|r| (r.2, r.1 / first)).collect(),
            dashed: false,
        });
    }
    write_csv(dir, "stiffness", &csv)?;
    let c = Chart {
        title: "k-independence: observable against stiffness (k0 = 1e3 m g / d)",
        x: "normal stiffness k (reduced units: m = 1 or 4.19, d = 1)",
        y: "observable / value at 16 k0 (-)",
        log_x: true,
        log_y: false,
        x_names: &[],
    };
    write_chart(dir, "stiffness_k", &c, &by_k)?;
    let c = Chart {
        title: "Stiffness trade-off: observable against the wall time it cost",
        x: "wall time of the run (s)",
        y: "observable / value at 16 k0 (-)",
        log_x: true,
        log_y: false,
        x_names: &[],
    };
    write_chart(dir, "stiffness_cost", &c, &by_cost)?;
    println!("chart: stiffness done");
    Ok(())
}

/// Broad-phase cost: `find_pairs` on the scaling benchmark's particles (a lattice of spacing
/// 2.1 with radii uniform in [1/ratio, 1]), margin 0.2 r_min (the default skin), best of 5
/// calls after a warm-up, one thread.
fn broad_phase(dir: &Path) -> anyhow::Result<()> {
    use mercury::broad_phase::{BroadPhase, HGrid, LinkedCells};
    let (sizes, ratios) = ([1000usize, 4000, 16000, 64000], [1.0, 3.0, 10.0]);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut csv = String::from("n,size_ratio,broad_phase,ns_per_particle,pairs_per_particle,repeats\n");
    let mut series: Vec<Series> = Vec::new();
    // Per ratio, linked cells (solid) then HGrid (dashed, drawn in the same colour).
    for &ratio in &ratios {
        for bp in ["linked cells", "hgrid"] {
            let mut points = Vec::new();
            for &n in &sizes {
                let sim = crate::bench::scaling_scene(n, ratio, 1)?;
                let (x, r) = (sim.particles().position().to_vec(), sim.particles().radius().to_vec());
                let mut strategy: Box<dyn BroadPhase> =
                    if bp == "hgrid" { Box::new(HGrid::new()) } else { Box::new(LinkedCells::new()) };
                let mut pairs = Vec::new();
                // The engine's default neighbour-list skin (0.2 r_min).
                let margin = sim.skin();
                // The fastest of repeated calls (at least 5, until 1 s is spent, at most
                // 500): the machine is shared, a single call is noisy.
                let (best, repeats) = pool.install(|| {
                    strategy.find_pairs(&x, &r, margin, &mut pairs);
                    let (mut best, mut spent, mut k) = (f64::INFINITY, 0.0, 0);
                    while k < 5 || (spent < 1.0 && k < 500) {
                        let t = Instant::now();
                        strategy.find_pairs(&x, &r, margin, &mut pairs);
                        let s = t.elapsed().as_secs_f64();
                        best = best.min(s);
                        spent += s;
                        k += 1;
                    }
                    (best, k)
                });
                let ns = best * 1e9 / n as f64;
                writeln!(csv, "{n},{ratio},{bp},{ns:.2},{:.3},{repeats}", pairs.len() as f64 / n as f64)?;
                points.push((n as f64, ns));
            }
            series.push(Series { label: format!("{bp}, r_max/r_min = {ratio}"), points, dashed: bp == "hgrid" });
        }
    }
    write_csv(dir, "broad_phase", &csv)?;
    let c = Chart {
        title: "Broad-phase cost: one find_pairs, gas at solid fraction 0.3, 1 thread",
        x: "particles N",
        y: "wall time per particle (ns)",
        log_x: true,
        log_y: true,
        x_names: &[],
    };
    write_chart(dir, "broad_phase", &c, &series)?;
    println!("chart: broad_phase done");
    Ok(())
}

fn stability(dir: &Path) -> anyhow::Result<()> {
    let rows = stability_table()?;
    let mut csv = String::from("integrator,law,critical_dt_over_tc,enforced_limit_dt_over_tc\n");
    for r in &rows {
        writeln!(
            csv,
            "{},{},{:.4},{:.4}",
            r.integrator.name(),
            r.law.name(),
            r.critical,
            mercury::core::STABILITY_SAFETY * r.integrator.critical_ratio(r.law.restitution())
        )?;
    }
    write_csv(dir, "stability_limits", &csv)?;
    let names: Vec<&str> = Integrator::ALL.iter().map(|i| i.name()).collect();
    let mut series = Vec::new();
    for law in crate::stability::SweepLaw::ALL {
        series.push(Series {
            label: format!("measured, {}", law.name()),
            points: rows
                .iter()
                .filter(|r| r.law == law)
                .map(|r| (Integrator::ALL.iter().position(|i| *i == r.integrator).unwrap_or(0) as f64, r.critical))
                .collect(),
            dashed: false,
        });
    }
    series.push(Series {
        label: format!("enforced limit, e = 1 ({} x measured)", mercury::core::STABILITY_SAFETY),
        points: Integrator::ALL
            .iter()
            .enumerate()
            .map(|(k, i)| (k as f64, mercury::core::STABILITY_SAFETY * i.critical_ratio(1.0)))
            .collect(),
        dashed: false,
    });
    let c = Chart {
        title: "Stability limit of an isolated contact: critical dt / t_c",
        x: "integrator",
        y: "critical dt / t_c (-)",
        log_x: false,
        log_y: false,
        x_names: &names,
    };
    write_chart(dir, "stability_limits", &c, &series)?;
    println!("chart: stability_limits done");
    Ok(())
}

/// Writes every chart and table into `dir`; prints the time each group took.
pub fn run(dir: &Path) -> anyhow::Result<()> {
    run_only(dir, &[])
}

/// [`run`] for the named chart groups only (`stability`, `collisions`, `stiffness`,
/// `broad-phase`; all when `only` is empty).
pub fn run_only(dir: &Path, only: &[String]) -> anyhow::Result<()> {
    let groups: [(&str, Group); 4] =
        [("stability", stability), ("collisions", collisions), ("stiffness", stiffness), ("broad-phase", broad_phase)];
    if let Some(bad) = only.iter().find(|o| !groups.iter().any(|(n, _)| n == o)) {
        let names: Vec<&str> = groups.iter().map(|(n, _)| *n).collect();
        anyhow::bail!("--only: no chart group '{bad}'; expected some of {}", names.join(", "));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let start = Instant::now();
    for (name, f) in groups {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let t0 = Instant::now();
        f(dir).with_context(|| format!("chart group {name}"))?;
        println!("chart group {name}: {:.1} s", t0.elapsed().as_secs_f64());
    }
    println!("charts written to {} in {:.1} s", dir.display(), start.elapsed().as_secs_f64());
    Ok(())
}

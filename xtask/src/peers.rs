//! `cargo xtask peers chung-ooi [--out DIR]`: Chung & Ooi's tests 5, 6 and 8 through LAMMPS'
//! `pair granular` (the peer) beside mercury, both against the digitised curves and the
//! closed forms of contact-verification.md (sections 1.5, 1.6, 1.8).
//!
//! **The question** (issue 16): the stick / micro-slip parts of the digitised curves are soft
//! checks in the fulltest because no one no-slip Mindlin law reproduced them. Does one of
//! LAMMPS' Mindlin variants (`mindlin`, `mindlin_rescale`, `mindlin/force`,
//! `mindlin_rescale/force`, each run if the installed LAMMPS has it)?
//!
//! **Same model on both sides.** LAMMPS gets mercury's contact exactly: Hertz `kn = 4/3 E*`
//! and Mindlin `kt = 8 G*` of the pair (the plane: the sphere's material with E 1000 times
//! larger, as the fulltest cases; test 8: Kratos' large sphere with E and rho times 1000),
//! given as numbers so that no mixing rule of LAMMPS' intervenes; the normal dashpot `d
//! sqrt(m* k_n)` with mercury's `d` for e = 0.5 without tension (`damping tsuji` fed the
//! coefficient its polynomial maps to `d`, `limit_damping` for the clipped normal force), the
//! tangential dashpot `sqrt(2/3) d sqrt(m* k_t)` (LAMMPS' factor `sqrt(4 G*/E*)` on the normal
//! dashpot), the same friction coefficients, dt = t_c/200 and the contact 3.37 steps after the
//! start. The integrator differs: LAMMPS' `fix nve/sphere` is MercuryDPM's half-step velocity
//! Verlet, mercury runs its default scheme. Measured quantities are computed by the same
//! functions as the fulltest's checks ([`crate::contact_cases`]).
//!
//! Writes `chung_ooi_lammps.md` (the README's table), `chung_ooi_lammps.csv` (every point)
//! and the charts `chung_ooi_t5_lammps` and `chung_ooi_t6_lammps` (SVG, PNG) into DIR
//! (default `target/peers`). Takes about a minute (17 impacts per test, variant and material).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, ensure};
use mercury::DVec3;
use mercury::check::{nan_max, worst};
use mercury::contact::hertz_dissipation_without_tension;

use crate::chart::{Chart, Series, write_chart};
use crate::contact_cases::{
    AL_ALLOY, Material, ONSET_STEPS, POLYETHYLENE, STEEL, STEPS_PER_TC, SpinPoint, T5, T6, WALL_STIFFNESS_FACTOR,
    contact_point_velocity, curve, spin_metrics, spin_outcome, spins, t5_metrics, t5_point, t5_series,
    t5_tangential_speeds, t8_big, t8_hertz, t8_metrics, t8_point, t8_series, wall_e_star, wall_hertz,
};
use crate::lammps::{self, LmpRun, num};
use crate::physics::effective_modulus;
use crate::stability::CollisionLaw;

/// `G* = [(2 - nu1)/G1 + (2 - nu2)/G2]^-1` of two materials.
fn effective_shear(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    let (g1, g2) = (e1 / (2.0 * (1.0 + nu1)), e2 / (2.0 * (1.0 + nu2)));
    1.0 / ((2.0 - nu1) / g1 + (2.0 - nu2) / g2)
}

/// G* of a sphere of `m` against the fulltest's "rigid" plane.
fn wall_g_star(m: Material) -> f64 {
    effective_shear(m.e, m.nu, WALL_STIFFNESS_FACTOR * m.e, m.nu)
}

/// Steps per impact: the onset and 2.5 elastic contact times (a contact with e = 0.5 lasts
/// about 0.9 t_c, an elastic one t_c); the runs check that the contact has ended.
fn steps() -> u64 {
    (ONSET_STEPS + 2.5 * STEPS_PER_TC).ceil() as u64
}

fn one(x: f64) -> Vec<String> {
    vec![num(x)]
}

fn many(xs: &[f64]) -> Vec<String> {
    xs.iter().map(|&x| num(x)).collect()
}

/// The common contact variables of the two inputs.
fn contact_vars(
    kn: f64,
    kt: f64,
    d: f64,
    xgt: f64,
    mu: f64,
    variant: &str,
    dt: f64,
) -> anyhow::Result<Vec<(&'static str, Vec<String>)>> {
    let (damp, dmodel) = if d == 0.0 { (0.0, "velocity") } else { (lammps::tsuji_coefficient(d)?, "tsuji") };
    Ok(vec![
        ("kn", one(kn)),
        ("damp", one(damp)),
        ("dmodel", vec![dmodel.into()]),
        ("kt", one(kt)),
        ("xgt", one(xgt)),
        ("mu", one(mu)),
        ("tmodel", vec![variant.into()]),
        ("dt", one(dt)),
        ("nsteps", vec![steps().to_string()]),
        ("onset", one(ONSET_STEPS)),
    ])
}

/// The final states of a run: one RESULT line per impact, `n` of them.
fn finals(run: &LmpRun, n: usize, what: &str) -> anyhow::Result<Vec<Vec<f64>>> {
    let rows = run.results_at(steps() as f64);
    ensure!(rows.len() == n, "LAMMPS {what}: {} final states for {n} impacts", rows.len());
    Ok(rows)
}

fn v3(r: &[f64], k: usize) -> DVec3 {
    DVec3::new(r[k], r[k + 1], r[k + 2])
}

/// Test 5 for a sphere of `m` through LAMMPS with tangential `variant`: (x, y1, y2).
fn lammps_t5(lmp: &Path, m: Material, variant: &str) -> anyhow::Result<Vec<(f64, f64, f64)>> {
    let (r, v_n, mu, _) = T5;
    let speeds = t5_tangential_speeds();
    let n = speeds.len();
    let dt = wall_hertz(m, r, v_n).contact_time / STEPS_PER_TC;
    let mut vars = contact_vars(4.0 / 3.0 * wall_e_star(m), 8.0 * wall_g_star(m), 0.0, 0.0, mu, variant, dt)?;
    vars.extend([
        ("R", one(r)),
        ("rho", one(m.rho)),
        ("vx", many(&speeds)),
        ("vn", many(&vec![v_n; n])),
        ("wy", many(&vec![0.0; n])),
    ]);
    let run = lammps::run(lmp, "impact_wall.in", &vars)?;
    finals(&run, n, "test 5")?
        .iter()
        .zip(&speeds)
        .map(|(f, &v_t)| {
            ensure!(f[6] > r, "LAMMPS test 5: the contact had not ended (z = {})", f[6]);
            let (v, w) = (v3(f, 0), v3(f, 3));
            Ok(t5_point(v_t, contact_point_velocity(v, w, r, DVec3::Z), w))
        })
        .collect()
}

/// The tangential dashpot factor of LAMMPS (on the normal dashpot) that gives mercury's
/// `sqrt(2/3) d sqrt(m* k_t)`: `sqrt(2/3 k_t/k_n) = sqrt(4 G*/E*)`.
fn tangential_damping_factor(e_star: f64, g_star: f64) -> f64 {
    (4.0 * g_star / e_star).sqrt()
}

/// Test 6 (the Al alloy sphere, spins `spins()`) through LAMMPS: (omega0, chi, beta, recoil).
fn lammps_t6(lmp: &Path, m: Material, variant: &str) -> anyhow::Result<Vec<SpinPoint>> {
    let (r, v_n, mu, e) = T6;
    let d = hertz_dissipation_without_tension(e)?;
    let w0s = spins();
    let n = w0s.len();
    let dt = wall_hertz(m, r, v_n).contact_time / STEPS_PER_TC;
    let (es, gs) = (wall_e_star(m), wall_g_star(m));
    let mut vars = contact_vars(4.0 / 3.0 * es, 8.0 * gs, d, tangential_damping_factor(es, gs), mu, variant, dt)?;
    vars.extend([
        ("R", one(r)),
        ("rho", one(m.rho)),
        ("vx", many(&vec![0.0; n])),
        ("vn", many(&vec![v_n; n])),
        ("wy", many(&w0s)),
    ]);
    let run = lammps::run(lmp, "impact_wall.in", &vars)?;
    finals(&run, n, "test 6")?
        .iter()
        .zip(&w0s)
        .map(|(f, &w0)| {
            ensure!(f[6] > r, "LAMMPS test 6: the contact had not ended (z = {})", f[6]);
            let vc_in = contact_point_velocity(DVec3::new(0.0, 0.0, -v_n), DVec3::new(0.0, w0, 0.0), r, DVec3::Z);
            let vc_out = contact_point_velocity(v3(f, 0), v3(f, 3), r, DVec3::Z);
            let (chi, beta, recoil) = spin_outcome(vc_in, vc_out, DVec3::Z, v_n, mu, e);
            Ok((w0, chi, beta, recoil))
        })
        .collect()
}

/// Test 8 through LAMMPS: (omega0, chi, beta).
fn lammps_t8(lmp: &Path, variant: &str) -> anyhow::Result<Vec<(f64, f64, f64)>> {
    let (r, v_n, mu, e) = T6;
    let d = hertz_dissipation_without_tension(e)?;
    let (big, heavy) = t8_big();
    let m = AL_ALLOY;
    let (es, gs) = (effective_modulus(m.e, m.nu, heavy.e, heavy.nu), effective_shear(m.e, m.nu, heavy.e, heavy.nu));
    let w0s = spins();
    let dt = t8_hertz().contact_time / STEPS_PER_TC;
    let mut vars = contact_vars(4.0 / 3.0 * es, 8.0 * gs, d, tangential_damping_factor(es, gs), mu, variant, dt)?;
    vars.extend([
        ("R1", one(r)),
        ("rho1", one(m.rho)),
        ("R2", one(big)),
        ("rho2", one(heavy.rho)),
        ("vx", one(v_n)),
        ("wy", many(&w0s)),
    ]);
    let run = lammps::run(lmp, "impact_pair.in", &vars)?;
    finals(&run, w0s.len(), "test 8")?
        .iter()
        .zip(&w0s)
        .map(|(f, &w0)| {
            ensure!(f[13] - f[12] > r + big, "LAMMPS test 8: the contact had not ended");
            let (chi, beta) = t8_point(w0, v3(f, 0), v3(f, 3), v3(f, 6), v3(f, 9));
            Ok((w0, chi, beta))
        })
        .collect()
}

/// One code's results: test 5 for steel and polyethylene, test 6 (Al alloy) and test 8.
struct Results {
    name: String,
    t5: [Vec<(f64, f64, f64)>; 2],
    t6: Vec<SpinPoint>,
    t8: Vec<(f64, f64, f64)>,
}

/// The lever factor `1 - <delta>_F/2R` of test 5's sliding spin (both codes put the contact
/// point at `R - delta/2`).
fn t5_lever(m: Material) -> f64 {
    1.0 - wall_hertz(m, T5.0, T5.1).mean_overlap / (2.0 * T5.0)
}

/// Largest difference of the stick-regime values (`select` picks them) between two series
/// on the same abscissae.
fn largest_difference<T>(a: &[T], b: &[T], select: impl Fn(&T) -> Option<f64>) -> f64 {
    worst(a.iter().zip(b).filter_map(|(p, q)| Some((select(p)? - select(q)?).abs())))
}

/// Runs the comparison, writes the files into `out`, returns the Markdown table.
pub fn chung_ooi(out: &Path) -> anyhow::Result<String> {
    let lmp = lammps::binary().context(lammps::MISSING)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let version = lammps::version(&lmp);
    let mut variants = Vec::new();
    for v in lammps::MINDLIN_VARIANTS {
        if lammps::accepts_tangential(&lmp, v)? {
            variants.push(v);
        } else {
            println!("peers: the installed LAMMPS has no tangential model {v}; skipped");
        }
    }
    ensure!(!variants.is_empty(), "the installed LAMMPS ({version}) has none of the Mindlin variants");
    let d = hertz_dissipation_without_tension(T6.3)?;
    let mercury = Results {
        name: "mercury".into(),
        t5: [t5_series(STEEL)?, t5_series(POLYETHYLENE)?],
        t6: spins()
            .into_iter()
            .map(|w0| crate::contact_cases::test6_case(AL_ALLOY, d, w0).map(|o| (w0, o.0, o.1, o.2)))
            .collect::<anyhow::Result<_>>()?,
        t8: t8_series()?,
    };
    let mut all = vec![mercury];
    for &v in &variants {
        println!("peers: LAMMPS {v}");
        all.push(Results {
            name: format!("LAMMPS {v}"),
            t5: [lammps_t5(&lmp, STEEL, v)?, lammps_t5(&lmp, POLYETHYLENE, v)?],
            t6: lammps_t6(&lmp, AL_ALLOY, v)?,
            t8: lammps_t8(&lmp, v)?,
        });
    }

    // ----- the table -----
    type Row = (String, &'static str, Vec<f64>);
    let mut rows: Vec<Row> = Vec::new();
    let t5m: Vec<_> = all
        .iter()
        .map(|r| {
            Ok([
                t5_metrics(STEEL, &r.t5[0], t5_lever(STEEL))?,
                t5_metrics(POLYETHYLENE, &r.t5[1], t5_lever(POLYETHYLENE))?,
            ])
        })
        .collect::<anyhow::Result<_>>()?;
    for (k, m) in [STEEL, POLYETHYLENE].iter().enumerate() {
        let n = m.name;
        rows.push((
            format!("T5 {n}, stick (x < 6): max \\|y1 - digitised\\|"),
            "0.3",
            t5m.iter().map(|t| t[k].stick_y1).collect(),
        ));
        rows.push((
            format!("T5 {n}, stick: max \\|y2 - digitised\\|"),
            "0.3",
            t5m.iter().map(|t| t[k].stick_y2).collect(),
        ));
    }
    rows.push((
        "T5 both, sliding (x >= 6): max \\|y1 - (x - 7)\\|".into(),
        "0.1",
        t5m.iter().map(|t| nan_max(t[0].slide_y1, t[1].slide_y1)).collect(),
    ));
    let t6m: Vec<_> = all.iter().map(|r| spin_metrics(&r.t6, "Test 6")).collect::<anyhow::Result<_>>()?;
    rows.push((
        "T6 Al alloy, stick (chi > 1): max \\|beta - digitised\\|".into(),
        "0.05",
        t6m.iter().map(|t| t.stick_beta).collect(),
    ));
    rows.push((
        "T6 Al alloy, sliding (chi < 0.95): max \\|beta - (chi - 1)\\|".into(),
        "0.02",
        t6m.iter().map(|t| t.slide_beta).collect(),
    ));
    let t8m: Vec<_> = all.iter().map(|r| t8_metrics(&r.t8)).collect::<anyhow::Result<_>>()?;
    rows.push(("T8: max \\|beta - digitised case A\\|".into(), "0.05", t8m.iter().map(|t| t.1).collect()));
    rows.push(("T8, sliding: max \\|beta - (chi - 1)\\|".into(), "0.02", t8m.iter().map(|t| t.0).collect()));
    let base = &all[0];
    rows.push((
        "T5 steel, stick: max \\|y1 - mercury's y1\\|".into(),
        "",
        all.iter().map(|r| largest_difference(&r.t5[0], &base.t5[0], |p| (p.0 < 6.0).then_some(p.1))).collect(),
    ));
    rows.push((
        "T6, stick: max \\|beta - mercury's beta\\|".into(),
        "",
        all.iter().map(|r| largest_difference(&r.t6, &base.t6, |p| (p.1 > 1.0).then_some(p.2))).collect(),
    ));
    let mut md = String::new();
    writeln!(
        md,
        "| Chung & Ooi, measure | limit | {} |",
        all.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(" | ")
    )?;
    writeln!(md, "|---|---|{}", "---|".repeat(all.len()))?;
    for (name, limit, vals) in &rows {
        let cells: Vec<String> = vals.iter().map(|v| format!("{v:.3}")).collect();
        writeln!(md, "| {name} | {limit} | {} |", cells.join(" | "))?;
    }
    writeln!(md, "\n({version}; `cargo xtask peers chung-ooi`)")?;
    std::fs::write(out.join("chung_ooi_lammps.md"), &md)?;

    // ----- every point -----
    let mut csv = String::from("test,material,code,x_or_chi,y1_or_beta,y2\n");
    for r in &all {
        for (k, m) in [STEEL, POLYETHYLENE].iter().enumerate() {
            for p in &r.t5[k] {
                writeln!(csv, "5,{},{},{},{},{}", m.name, r.name, p.0, p.1, p.2)?;
            }
        }
        for p in &r.t6 {
            writeln!(csv, "6,Al alloy,{},{},{},", r.name, p.1, p.2)?;
        }
        for p in &r.t8 {
            writeln!(csv, "8,Al alloy,{},{},{},", r.name, p.1, p.2)?;
        }
    }
    std::fs::write(out.join("chung_ooi_lammps.csv"), &csv)?;

    // ----- charts: test 5 (steel, y1) and test 6 (beta) -----
    let recoil = curve("co_t5_recoil_vs_incident.dat", "Steel")?;
    let mut s5 =
        vec![Series { label: "digitised (Chung & Ooi's DEM, steel)".into(), points: recoil.clone(), dashed: false }];
    let t5_ok = |p: &&(f64, f64, f64)| p.0 < 8.0;
    for r in &all {
        s5.push(Series {
            label: r.name.clone(),
            points: r.t5[0].iter().filter(t5_ok).map(|p| (p.0, p.1)).collect(),
            dashed: false,
        });
    }
    let c = Chart {
        title: "Chung & Ooi test 5 (steel): contact-point recoil",
        x: "x = v_t / (mu v_n) (-)",
        y: "y1 = V_ct' / (mu V_cn') (-)",
        log_x: false,
        log_y: false,
        x_names: &[],
    };
    write_chart(out, "chung_ooi_t5_lammps", &c, &s5)?;
    let t6_ref = curve("co_t6_t8_beta_vs_chi.dat", "Test 6")?;
    let mut s6 = vec![Series { label: "digitised (Chung & Ooi's DEM)".into(), points: t6_ref, dashed: false }];
    for r in &all {
        s6.push(Series { label: r.name.clone(), points: r.t6.iter().map(|p| (p.1, p.2)).collect(), dashed: false });
    }
    let c = Chart {
        title: "Chung & Ooi test 6 (Al alloy): contact-point recoil",
        x: "chi = 3.5 mu (1 + e) v_n / V_ct (-)",
        y: "beta = -V_ct' / V_ct (-)",
        log_x: true,
        log_y: false,
        x_names: &[],
    };
    write_chart(out, "chung_ooi_t6_lammps", &c, &s6)?;
    println!("{md}");
    println!(
        "peers: wrote chung_ooi_lammps.md, .csv and the charts chung_ooi_t5_lammps, chung_ooi_t6_lammps into {}",
        out.display()
    );
    Ok(md)
}

/// The collisions of `cargo xtask chart` (linear and Hertz, elastic and e = 0.5) whose
/// LAMMPS results `cargo xtask peers collisions` stores and the fulltest case
/// `peer_lammps_collisions` compares with mercury's `velocity-verlet-half-step`.
pub const PEER_COLLISIONS: [(CollisionLaw, f64); 4] =
    [(CollisionLaw::Linear, 1.0), (CollisionLaw::Hertz, 1.0), (CollisionLaw::Linear, 0.5), (CollisionLaw::Hertz, 0.5)];

/// The dt/t_c values of [`PEER_COLLISIONS`].
pub const PEER_RATIOS: [f64; 3] = [0.005, 0.02, 0.08];

/// The file `cargo xtask peers collisions` writes (in `testdata/lammps/`).
pub const PEER_COLLISIONS_FILE: &str = "collisions.csv";

fn law_name(law: CollisionLaw) -> &'static str {
    match law {
        CollisionLaw::Linear => "linear",
        CollisionLaw::Hertz => "hertz",
    }
}

/// `cargo xtask peers collisions [--out DIR]`: runs [`PEER_COLLISIONS`] at [`PEER_RATIOS`]
/// through LAMMPS (`stability::lammps_collision`) and writes the restitution and the contact
/// time it measures (15 significant digits, as LAMMPS prints them) to
/// `DIR/collisions.csv` (default `testdata/lammps`), the reference data of the fulltest case
/// `peer_lammps_collisions`.
pub fn collisions(out: &Path) -> anyhow::Result<()> {
    let lmp = lammps::binary().context(lammps::MISSING)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut csv = format!(
        "# Head-on collisions of xtask/src/stability.rs `collision_scene` through LAMMPS (xtask/lammps/collision.in),\n\
         # {}, written by `cargo xtask peers collisions`.\n\
         law,restitution_set,dt_over_tc,restitution,contact_time\n",
        lammps::version(&lmp)
    );
    for (law, e) in PEER_COLLISIONS {
        for r in PEER_RATIOS {
            let row = crate::stability::lammps_collision(&lmp, law, e, r)?;
            writeln!(csv, "{},{e},{r},{:.15e},{:.15e}", law_name(law), row.restitution, row.contact_time)?;
        }
    }
    let path = out.join(PEER_COLLISIONS_FILE);
    std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
    println!("peers: wrote {}", path.display());
    Ok(())
}

/// One stored LAMMPS collision: (law, e, dt/t_c, restitution, contact time).
pub type PeerCollision = (CollisionLaw, f64, f64, f64, f64);

/// The rows of the stored LAMMPS collisions.
pub fn read_peer_collisions(path: &Path) -> anyhow::Result<Vec<PeerCollision>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.starts_with('#') && !l.starts_with("law,")) {
        let f: Vec<&str> = line.split(',').collect();
        ensure!(f.len() == 5, "{}:{}: expected 5 fields, found {}", path.display(), n + 1, f.len());
        let law = match f[0] {
            "linear" => CollisionLaw::Linear,
            "hertz" => CollisionLaw::Hertz,
            other => anyhow::bail!("{}:{}: unknown law '{other}'", path.display(), n + 1),
        };
        let num = |k: usize| -> anyhow::Result<f64> {
            f[k].trim()
                .parse()
                .with_context(|| format!("{}:{}: field {} is not a number", path.display(), n + 1, k + 1))
        };
        rows.push((law, num(1)?, num(2)?, num(3)?, num(4)?));
    }
    Ok(rows)
}

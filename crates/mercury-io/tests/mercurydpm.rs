//! MercuryDPM's restart files (`testdata/mercurydpm/`, written by MercuryDPM 1.0 itself) read
//! by mercury and written back: the same lines with the same keys in the same order, numbers
//! within 1e-12 of their group (15 digits against mercury's exact ones), and only the
//! documented differences. Also: what mercury makes of them, its own restarts read the way
//! MercuryDPM reads them (the body alone), the trailing block's sections, refused layouts.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use mercury_check::exceeds;
use mercury_core::contact::{Friction, LinearViscoelastic, NormalModel, PairLaw, Species};
use mercury_core::geometry::{AxisymmetricIntersectionOfWalls, IntersectionOfWalls, Wall, WallMotion, WallShape};
use mercury_core::{Dimension, NoHooks, NoOutput, Particle, Simulation};
use mercury_io::{
    OutputSettings, RestartExtras, RestartSection, RestartSource, parse_restart, write_restart, write_restart_with,
};

fn testdata(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/mercurydpm").join(rel)
}

fn read(rel: &str) -> String {
    let p = testdata(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const SAMPLES: [&str; 4] = [
    "samples/ChutePeriodicDemo.restart",
    "samples/FreeFallSelfTest.restart",
    "samples/HourGlass2D.restart",
    "samples/HourGlass3DDemo.restart",
];

fn num(t: &str) -> Option<f64> {
    t.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// MercuryDPM's `Quaternion::getAxis` (for comparing planes).
fn axis(q: &[f64]) -> DVec3 {
    let (a, b, c, d) = (q[0], q[1], q[2], q[3]);
    DVec3::new(a * a + b * b - c * c - d * d, 2.0 * (b * c + a * d), 2.0 * (b * d - a * c))
}

/// Where two tokens of corresponding lines may differ, and why (the documented differences).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Allowed {
    /// `revision` and `repository` of the header name the writer.
    Writer,
    /// A plane's `position` is any point on it: the same plane.
    PlanePoint,
    /// Mercury keeps no wall torque, no interaction torque (rolling/torsion friction), no
    /// particle time stamp: written as zero.
    NotKept,
    /// A contact point differs by a period (MercuryDPM computes it at a periodic copy of P).
    Period,
}

/// Compares two corresponding lines token by token; `lengths` are the periodic lengths (0 on
/// other axes). Numbers agree within 1e-12 of the largest magnitude of their run of numbers.
fn compare_line(a: &str, b: &str, lengths: DVec3, used: &mut BTreeMap<Allowed, usize>) -> Result<(), String> {
    let ta: Vec<&str> = a.split_whitespace().collect();
    let tb: Vec<&str> = b.split_whitespace().collect();
    if ta.len() != tb.len() {
        return Err(format!("{} tokens, written back {}", ta.len(), tb.len()));
    }
    let run_scale = |t: &[&str], k: usize| {
        let (mut lo, mut hi) = (k, k);
        while lo > 0 && num(t[lo - 1]).is_some() {
            lo -= 1;
        }
        while hi + 1 < t.len() && num(t[hi + 1]).is_some() {
            hi += 1;
        }
        mercury_check::worst(t[lo..=hi].iter().filter_map(|w| num(w)).map(f64::abs))
    };
    fn key_of<'a>(t: &[&'a str], k: usize) -> &'a str {
        t[..k].iter().rev().find(|w| num(w).is_none()).copied().unwrap_or("")
    }
    let mut k = 0;
    let mut in_planes = false;
    while k < ta.len() {
        let (x, y) = (ta[k], tb[k]);
        if x == "numIntersectionOfWalls" {
            in_planes = true;
        }
        match (num(x), num(y)) {
            (Some(p), Some(q)) => {
                let key = key_of(&ta, k);
                let tol = 1e-12 * run_scale(&ta, k).max(1e-300);
                if (p - q).abs() > tol {
                    let allowed = match key {
                        "revision" | "repository" if k < 12 => Some(Allowed::Writer),
                        "torque" | "timeStamp"
                            if q == 0.0
                                && (ta[0].ends_with("Wall")
                                    || ta[0].ends_with("Walls")
                                    || ta[0].ends_with("Interaction")
                                    || ta[0] == "BaseParticle") =>
                        {
                            Some(Allowed::NotKept)
                        }
                        "contactPoint" => {
                            let c = ta[..k].iter().rposition(|w| *w == "contactPoint").unwrap_or(0);
                            let axis_k = k - c - 1;
                            let l = lengths[axis_k.min(2)];
                            let periods = (p - q) / l;
                            (l > 0.0 && (periods - periods.round()).abs() * l <= tol).then_some(Allowed::Period)
                        }
                        _ => None,
                    };
                    match allowed {
                        Some(a) => *used.entry(a).or_default() += 1,
                        None => return Err(format!("token {k} ({key}): {x} against {y}")),
                    }
                }
                k += 1;
            }
            _ if x == "position" && in_planes && ta.get(k + 4) == Some(&"orientation") => {
                // position p orientation q: the same plane through a different point.
                let pa = DVec3::new(
                    num(ta[k + 1]).unwrap_or(f64::NAN),
                    num(ta[k + 2]).unwrap_or(f64::NAN),
                    num(ta[k + 3]).unwrap_or(f64::NAN),
                );
                let pb = DVec3::new(
                    num(tb[k + 1]).unwrap_or(f64::NAN),
                    num(tb[k + 2]).unwrap_or(f64::NAN),
                    num(tb[k + 3]).unwrap_or(f64::NAN),
                );
                let qa: Vec<f64> = ta[k + 5..k + 9].iter().map(|w| num(w).unwrap_or(f64::NAN)).collect();
                let qb: Vec<f64> = tb[k + 5..k + 9].iter().map(|w| num(w).unwrap_or(f64::NAN)).collect();
                if tb[k] != "position" || tb[k + 4] != "orientation" {
                    return Err(format!("token {k}: plane group written as {} .. {}", tb[k], tb[k + 4]));
                }
                // A token that is not a number (NaN here) is a difference.
                if qa.iter().zip(&qb).any(|(u, v)| exceeds((u - v).abs(), 1e-12)) {
                    return Err(format!("token {k}: plane orientation {qa:?} against {qb:?}"));
                }
                let n = axis(&qa);
                let scale = pa.length().max(pb.length()).max(1.0);
                if exceeds((n.dot(pa) - n.dot(pb)).abs(), 1e-12 * scale) {
                    return Err(format!("token {k}: plane n . x = {} against {}", n.dot(pa), n.dot(pb)));
                }
                if (pa - pb).length() > 1e-12 * scale {
                    *used.entry(Allowed::PlanePoint).or_default() += 1;
                }
                k += 9;
            }
            _ if x != y => {
                let key = key_of(&ta, k);
                if (key == "revision" || key == "repository") && k < 12 {
                    *used.entry(Allowed::Writer).or_default() += 1;
                    k += 1;
                    continue;
                }
                return Err(format!("token {k}: '{x}' against '{y}'"));
            }
            _ => k += 1,
        }
    }
    Ok(())
}

/// The interaction lines of a file, keyed by their ids (mercury writes pairs in index order,
/// then wall contacts; MercuryDPM in its handler's order).
fn interactions(text: &str) -> HashMap<(String, String, String), String> {
    text.lines()
        .filter(|l| l.split_whitespace().next().is_some_and(|w| w.ends_with("Interaction")))
        .map(|l| {
            let t: Vec<&str> = l.split_whitespace().collect();
            ((t[1].to_string(), t[2].to_string(), t[3].to_string()), l.to_string())
        })
        .collect()
}

/// MercuryDPM's file against mercury's rewrite of it (up to the trailing block).
fn compare_files(theirs: &str, ours: &str, lengths: DVec3) -> Result<BTreeMap<Allowed, usize>, String> {
    let body: Vec<&str> = ours.lines().take_while(|l| !l.starts_with("mercury restart ")).collect();
    let is_interaction = |l: &&str| l.split_whitespace().next().is_some_and(|w| w.ends_with("Interaction"));
    let a: Vec<&str> = theirs.lines().filter(|l| !l.trim().is_empty() && !is_interaction(l)).collect();
    let b: Vec<&str> = body.iter().copied().filter(|l| !l.trim().is_empty() && !is_interaction(l)).collect();
    let mut used = BTreeMap::new();
    if a.len() != b.len() {
        return Err(format!("{} lines besides interactions, written back {}", a.len(), b.len()));
    }
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        compare_line(x, y, lengths, &mut used).map_err(|e| format!("line {}: {e}\n  {x}\n  {y}", k + 1))?;
    }
    let (ia, ib) = (interactions(theirs), interactions(&body.join("\n")));
    if ia.len() != ib.len() {
        return Err(format!("{} interactions, written back {}", ia.len(), ib.len()));
    }
    for (key, x) in &ia {
        let y = ib.get(key).ok_or_else(|| format!("interaction {key:?} not written back"))?;
        compare_line(x, y, lengths, &mut used).map_err(|e| format!("interaction {key:?}: {e}\n  {x}\n  {y}"))?;
    }
    Ok(used)
}

/// Each of MercuryDPM's restarts, read by mercury and written back, keeps its lines, keys
/// and order; the differences are only the documented ones, and the rewrite is stable.
#[test]
fn samples_read_and_written_back_with_the_same_keys() {
    for rel in SAMPLES {
        let text = read(rel);
        let r = parse_restart(&testdata(rel), &text).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert_eq!(r.source, RestartSource::MercuryDpm, "{rel}");
        let back = write_restart_with(&r.sim, &r.settings, r.file_lengths, &r.extras);
        let per = r.sim.periodicity();
        let l = per.lengths();
        let lengths = DVec3::new(
            if per.periodic[0] { l.x } else { 0.0 },
            if per.periodic[1] { l.y } else { 0.0 },
            if per.periodic[2] { l.z } else { 0.0 },
        );
        let used = compare_files(&text, &back, lengths).unwrap_or_else(|e| panic!("{rel}: {e}"));
        eprintln!("{rel}: documented differences used: {used:?}");
        assert!(used.contains_key(&Allowed::Writer), "{rel}: the header names mercury");
        // Read again: mercury's own file now, the same state and the same text.
        let again = parse_restart(Path::new("again.restart"), &back).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert_eq!(again.source, RestartSource::Mercury);
        assert_eq!(again.sim.particles(), r.sim.particles(), "{rel}");
        assert_eq!(again.sim.walls(), r.sim.walls(), "{rel}");
        assert_eq!(again.sim.pair_contacts(), r.sim.pair_contacts(), "{rel}");
        assert_eq!(again.sim.wall_contacts(), r.sim.wall_contacts(), "{rel}");
        assert_eq!(again.extras, r.extras, "{rel}");
        assert_eq!(write_restart_with(&again.sim, &again.settings, again.file_lengths, &again.extras), back, "{rel}");
    }
}

/// What mercury reads from MercuryDPM's files: counts, fixed particles, periodicity, the
/// planes of the walls, and contact forces whose split adds up to MercuryDPM's force.
#[test]
fn samples_hold_mercurydpms_state() {
    let chute = parse_restart(Path::new("c.restart"), &read(SAMPLES[0])).unwrap();
    let sim = &chute.sim;
    assert_eq!(sim.particles().len(), 267);
    assert_eq!(sim.particles().fixed().iter().filter(|f| **f).count(), 76, "invMass 0 is fixed");
    assert_eq!(sim.periodicity().periodic, [true, true, false]);
    assert_eq!(sim.pair_contacts().len() + sim.wall_contacts().len(), 46);
    assert_eq!(chute.extras.mercurydpm.boundaries.len(), 1, "the ChuteInsertionBoundary is kept");
    assert!(chute.notes.iter().any(|n| n.contains("ChuteInsertionBoundary")), "{:?}", chute.notes);
    assert_eq!(chute.extras.mercurydpm.full_friction, [0], "LinearViscoelasticFrictionSpecies with zero rolling");
    assert!(chute.extras.mercurydpm.tail.iter().any(|l| l.starts_with("hGrid")));
    // The bottom wall: normal -z through z = -2.4.
    let WallShape::Infinite(w) = &sim.walls()[0].shape else { panic!("infinite wall expected") };
    assert!((w.normal() - DVec3::NEG_Z).length() < 1e-15 && (w.position() - 2.4).abs() < 1e-14, "{w:?}");
    // The masses come from the species (MercuryDPM recomputes them): rho 4/3 pi r^3.
    let p = sim.particles();
    let free = (0..p.len()).find(|&i| !p.fixed()[i]).unwrap();
    let m = 1.90985931710274 * 4.0 / 3.0 * std::f64::consts::PI * 0.125;
    assert!((1.0 / p.inv_mass()[free] / m - 1.0).abs() < 1e-13);
    // The force split recombines to the file's force (first interaction line: ids 94 and 99).
    let index = |id: u64| p.id().iter().position(|&x| x == id).unwrap() as u32;
    let (a, b) = (index(94), index(99));
    let c = sim.pair_contacts().into_iter().find(|c| (c.i, c.j) == (a.min(b), a.max(b))).unwrap();
    let (i, j) = (c.i as usize, c.j as usize);
    let mut d = p.position()[i] - p.position()[j];
    for k in 0..2 {
        let l = sim.periodicity().lengths()[k];
        d[k] -= (d[k] / l).round() * l;
    }
    let f = d.normalize() * c.normal_force + c.tangential_force;
    let f_p = if a < b { f } else { -f };
    assert!((f_p - DVec3::new(-16.2717455859656, -3.07691463893794, 14.3601097738866)).length() < 1e-12, "{f_p}");
    assert!(c.normal_force > 0.0);

    let hg2 = parse_restart(Path::new("h.restart"), &read(SAMPLES[2])).unwrap().sim;
    let WallShape::Intersection(wedge) = &hg2.walls()[2].shape else { panic!("intersection expected") };
    let n: Vec<DVec3> = wedge.planes().iter().map(|p| p.normal()).collect();
    let s5 = 5f64.sqrt();
    assert!((n[0] - DVec3::new(-2.0, 0.0, -1.0) / s5).length() < 1e-14, "{n:?}");
    assert!((n[1] - DVec3::new(-2.0, 0.0, 1.0) / s5).length() < 1e-14, "{n:?}");
    assert_eq!(hg2.pair_contacts().len() + hg2.wall_contacts().len(), 70);

    let hg3 = parse_restart(Path::new("h3.restart"), &read(SAMPLES[3])).unwrap().sim;
    let WallShape::Axisymmetric(neck) = &hg3.walls()[1].shape else { panic!("axisymmetric expected") };
    assert!((neck.axis() - DVec3::Z).length() < 1e-15 && neck.origin() == DVec3::new(0.05, 0.05, 0.0));
    let h = neck.profile().half_planes();
    assert!((h[0].normal() - glam::DVec2::new(2.0, -1.0) / s5).length() < 1e-14);
    assert!((h[1].normal() - glam::DVec2::new(2.0, 1.0) / s5).length() < 1e-14);
    // Particle 550 against wall 0 (the outer cylinder), with rolling and torsion springs.
    let wc = hg3.wall_contacts();
    assert!(wc.iter().any(|c| c.wall == 0 && c.history.rolling != DVec3::ZERO && c.history.torsion != DVec3::ZERO));
    assert_eq!(hg3.particles().len(), 612);
}

/// The 0.14 gold file (no backgroundDrag, no particle time stamp) reads too.
#[test]
fn the_older_gold_file_reads() {
    let r = parse_restart(Path::new("FreeFallSelfTest.restart"), &read("FreeFallSelfTest.restart")).unwrap();
    let p = r.sim.particles();
    assert_eq!(p.position()[0], DVec3::new(0.005, 0.060162719426194, 0.0));
    assert_eq!(p.velocity()[0], DVec3::new(0.0, 0.826766416424872, 0.0));
    assert_eq!((r.sim.dimension(), r.sim.particle_dimension()), (Dimension::Two, Dimension::Three));
    assert_eq!(r.settings.data.save_count, 500);
    assert_eq!((r.settings.data.counter, r.settings.data.last_saved), (2001, Some(1000000)));
    assert!((1.0 / p.inv_mass()[0] - 2000.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3)).abs() < 1e-15);
    assert!(r.extras.mercurydpm.dimension_tail.as_deref().unwrap_or("").starts_with("writeVTK"));
}

/// A scene with what the layout has to carry: two species (one pair overridden), friction,
/// moving walls of every shape, a fixed particle, a user value, periodic x, contacts.
fn scene() -> Simulation {
    let mut sim = Simulation::new("layout");
    sim.set_domain(DVec3::new(-0.01, -0.01, -0.01), DVec3::new(0.01, 0.01, 0.01)).unwrap();
    sim.set_periodic([true, false, false]).unwrap();
    sim.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    sim.set_time_step(1e-6).unwrap();
    sim.set_time_max(2e-5).unwrap();
    sim.add_species(
        Species::linear(2500.0, 1e3, 0.01)
            .unwrap()
            .with_sliding_friction(Friction { stiffness: 500.0, dissipation: 0.0, coefficient: 0.5 })
            .unwrap(),
    );
    sim.add_species(
        Species::linear(1000.0, 3e3, 0.0)
            .unwrap()
            .with_sliding_friction(Friction { stiffness: 400.0, dissipation: 0.1, coefficient: 0.3 })
            .unwrap(),
    );
    let law = PairLaw::new(NormalModel::LinearViscoelastic(LinearViscoelastic::new(2e3, 0.005).unwrap()));
    sim.species_mut().set_mixed(0, 1, law).unwrap();
    sim.add_wall(Wall::infinite(DVec3::new(0.0, 0.3, -1.0), 0.0).unwrap().with_species(1)).unwrap();
    let cube = IntersectionOfWalls::cuboid(DVec3::new(-0.004, -0.002, 0.004), DVec3::new(0.0, 0.002, 0.006)).unwrap();
    sim.add_wall(
        Wall::new(cube)
            .unwrap()
            .with_motion(WallMotion::Oscillation { amplitude: DVec3::X * 1e-4, angular_frequency: 50.0, phase: 0.0 })
            .unwrap(),
    )
    .unwrap();
    let drum = AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::ZERO, DVec3::Z, 0.0135).unwrap();
    sim.add_wall(Wall::new(drum).unwrap().with_angular_velocity(DVec3::Z * 2.0, DVec3::ZERO).unwrap()).unwrap();
    sim.add_particle(Particle::new(DVec3::new(0.0, 0.0, 0.00099), 0.001).with_velocity(DVec3::new(0.1, 0.0, -0.2)))
        .unwrap();
    let mut p = Particle::new(DVec3::new(0.00199, 0.0, 0.001), 0.001).with_species(1).with_xi(7.0);
    p.orientation = DQuat::from_rotation_z(0.3);
    p.angular_velocity = DVec3::new(0.0, 0.0, 2.0);
    sim.add_particle(p).unwrap();
    sim.add_particle(Particle::new(DVec3::new(-0.00199, 0.0, 0.001), 0.001).fixed()).unwrap();
    // Across the periodic x faces from the first particle's neighbour.
    sim.add_particle(Particle::new(DVec3::new(0.0095, 0.0, 0.003), 0.001).with_velocity(DVec3::X * 0.05)).unwrap();
    sim.add_particle(Particle::new(DVec3::new(-0.0094, 0.0, 0.003), 0.001).with_species(1)).unwrap();
    sim.solve(&mut NoHooks, &mut NoOutput).unwrap();
    sim
}

/// Mercury's restart read the way MercuryDPM reads it (the body alone, without the trailing
/// block) gives the same particles, the same planes and the same contact forces, up to the
/// rounding of the orientation convention and of the force split.
#[test]
fn mercury_restarts_read_as_mercurydpm_reads_them() {
    let sim = scene();
    assert!(sim.pair_contacts().iter().any(|c| c.image != [0; 3]), "a contact through the periodic face");
    assert!(!sim.wall_contacts().is_empty());
    let text = write_restart(&sim, &OutputSettings::every(7));
    let body = &text[..text.find("mercury restart ").unwrap()];
    let r = parse_restart(Path::new("body.restart"), body).unwrap();
    assert_eq!(r.source, RestartSource::MercuryDpm);
    let (a, b) = (sim.particles(), r.sim.particles());
    assert_eq!((a.position(), a.velocity(), a.orientation()), (b.position(), b.velocity(), b.orientation()));
    assert_eq!((a.force(), a.torque(), a.fixed()), (b.force(), b.torque(), b.fixed()));
    for i in 0..a.len() {
        assert!((a.inv_mass()[i] - b.inv_mass()[i]).abs() <= 1e-15 * a.inv_mass()[i], "particle {i}");
    }
    assert_eq!(b.xi()[1], None, "MercuryDPM has no key for the user value");
    for (w, v) in sim.walls().iter().zip(r.sim.walls()) {
        let d = |x: DVec3| (w.shape.distance(x) - v.shape.distance(x)).abs();
        for x in [DVec3::ZERO, DVec3::new(0.003, -0.002, 0.001), DVec3::splat(0.005)] {
            assert!(d(x) < 1e-15, "{:?} against {:?}", w.shape, v.shape);
        }
        assert_eq!(w.velocity, v.velocity);
        assert_eq!(w.angular_velocity(), v.angular_velocity());
    }
    let (pa, pb) = (sim.pair_contacts(), r.sim.pair_contacts());
    assert_eq!(pa.len(), pb.len());
    for (x, y) in pa.iter().zip(&pb) {
        assert_eq!((x.i, x.j, x.image, x.history), (y.i, y.j, y.image, y.history));
        let scale = x.normal_force.abs() + x.tangential_force.length();
        assert!((x.normal_force - y.normal_force).abs() < 1e-12 * scale, "{x:?} {y:?}");
        assert!((x.tangential_force - y.tangential_force).length() < 1e-12 * scale, "{x:?} {y:?}");
    }
    assert_eq!(sim.wall_contacts().len(), r.sim.wall_contacts().len());
    assert_eq!(sim.periodicity().periodic, r.sim.periodicity().periodic);
    assert_eq!(r.sim.species().pair(0, 1), sim.species().pair(0, 1), "every mixed species is written");
    // And with the trailing block: exact.
    let full = parse_restart(Path::new("full.restart"), &text).unwrap();
    assert_eq!(full.sim.particles(), sim.particles());
    assert_eq!(full.sim.pair_contacts(), sim.pair_contacts());
    assert!(full.sim.species().is_overridden(0, 1) && !r.sim.species().is_overridden(0, 0));
    assert_eq!(write_restart(&full.sim, &OutputSettings::every(7)), text);
}

/// Sections other code adds to the trailing block come back in order, with line numbers;
/// mercury's own section names and malformed lines are refused.
#[test]
fn sections_round_trip() {
    let sim = scene();
    let mut extras = RestartExtras::default();
    let mut s = RestartSection::new("scene.actions").unwrap();
    s.push("change 3 at 0.5").unwrap();
    s.push("  insert 10 more  ").unwrap();
    extras.set_section(s);
    extras.set_section(RestartSection::new("driver").unwrap());
    let text = write_restart_with(&sim, &OutputSettings::every(7), None, &extras);
    let back = parse_restart(Path::new("s.restart"), &text).unwrap();
    let names: Vec<&str> = back.extras.sections.iter().map(|s| s.name()).collect();
    assert_eq!(names, ["scene.actions", "driver"]);
    let lines = back.extras.section("scene.actions").unwrap().lines();
    assert_eq!(lines.iter().map(|l| l.text.as_str()).collect::<Vec<_>>(), ["change 3 at 0.5", "insert 10 more"]);
    let n = text.lines().position(|l| l == "change 3 at 0.5").unwrap() + 1;
    assert_eq!(lines[0].line, n);
    let e = back.extras.section("driver").unwrap();
    assert!(e.lines().is_empty());
    let err = back.extras.sections[0].error(Path::new("s.restart"), &lines[1], "insert", "bad count").to_string();
    assert_eq!(err, format!("s.restart:{}: insert: bad count", n + 1));
    assert!(RestartSection::new("walls").is_err());
    assert!(RestartSection::new("a b").is_err());
    assert!(RestartSection::new("x").unwrap().push("[y]").is_err());
    assert!(RestartSection::new("x").unwrap().push("two\nlines").is_err());
    // A section twice, or content before a section, is an error naming the line.
    let twice = format!("{text}[driver]\n");
    let e = parse_restart(Path::new("t.restart"), &twice).unwrap_err().to_string();
    assert!(e.contains("section [driver] appears twice"), "{e}");
}

/// Every mixed species is written after the higher species, overridden or not; the trailing
/// block marks which pairs were overridden.
#[test]
fn three_species_write_every_mixed_species() {
    let mut sim = Simulation::new("three");
    sim.set_time_step(1e-6).unwrap();
    for (rho, k) in [(1000.0, 1e3), (2000.0, 2e3), (3000.0, 4e3)] {
        sim.add_species(Species::linear(rho, k, 0.0).unwrap());
    }
    let law = PairLaw::new(NormalModel::LinearViscoelastic(LinearViscoelastic::new(123.0, 0.0).unwrap()));
    sim.species_mut().set_mixed(2, 0, law).unwrap();
    let text = write_restart(&sim, &OutputSettings::every(1));
    let body: Vec<&str> = text.lines().skip_while(|l| !l.starts_with("Species ")).take(7).collect();
    let heads: Vec<String> = body.iter().map(|l| l.split_whitespace().take(5).collect::<Vec<_>>().join(" ")).collect();
    assert_eq!(
        heads,
        [
            "Species 3",
            "LinearViscoelasticSpecies id 0 density 1000",
            "LinearViscoelasticSpecies id 1 density 2000",
            "LinearViscoelasticMixedSpecies idA 1 idB 0",
            "LinearViscoelasticSpecies id 2 density 3000",
            "LinearViscoelasticMixedSpecies idA 2 idB 0",
            "LinearViscoelasticMixedSpecies idA 2 idB 1",
        ]
    );
    assert!(body[5].contains("stiffness 123 "), "{}", body[5]);
    let back = parse_restart(Path::new("three.restart"), &text).unwrap().sim;
    assert!(back.species().is_overridden(0, 2) && !back.species().is_overridden(0, 1));
    let body_only = parse_restart(Path::new("b.restart"), &text[..text.find("mercury restart").unwrap()]).unwrap().sim;
    assert!(body_only.species().is_overridden(0, 2) && !body_only.species().is_overridden(1, 2));
    assert_eq!(body_only.species(), back.species());
}

/// Mercury's restarts of the layout before this one, and unknown layouts, are refused with a
/// message naming the layout.
#[test]
fn earlier_layouts_are_refused_naming_them() {
    let layout1 = "MercuryDPM 1.0 name free_fall revision mercury-0.0.0 repository mercury fileLengths 1 2 3\n\
dataFile    fileType ONE_FILE saveCount 500 lastSavedTimeStep 1000\n";
    let e = parse_restart(Path::new("old.restart"), layout1).unwrap_err().to_string();
    assert!(
        e.contains("old.restart:2: counter: this is a restart file of mercury's layout 1 (written by mercury-0.0.0"),
        "{e}"
    );
    // Four file lines (with counters, as if edited by hand).
    let layout1 = "MercuryDPM 1.0 name free_fall revision mercury-0.0.0 repository mercury\n\
dataFile    fileType ONE_FILE saveCount 500 counter 1 lastSavedTimeStep 1000\n\
fStatFile   fileType ONE_FILE saveCount 500 counter 1 lastSavedTimeStep 1000\n\
eneFile     fileType ONE_FILE saveCount 500 counter 1 lastSavedTimeStep 1000\n\
restartFile fileType ONE_FILE saveCount 500 counter 1 lastSavedTimeStep 1000\n\
xMin 0 xMax 0.01 yMin 0 yMax 0.1 zMin 0 zMax 0\n";
    let e = parse_restart(Path::new("old.restart"), layout1).unwrap_err().to_string();
    assert!(
        e.contains("old.restart:6: statFile: this is a restart file of mercury's layout 1 (written by mercury-0.0.0"),
        "{e}"
    );
    let text = write_restart(&scene(), &OutputSettings::every(7)).replace("mercury restart 2", "mercury restart 3");
    let e = parse_restart(Path::new("new.restart"), &text).unwrap_err().to_string();
    assert!(e.contains("unknown restart layout 'mercury restart 3'"), "{e}");
}

/// For mercury's files the body must agree with the exact sections: an edit of one place is
/// refused with the file, line and key, not ignored.
#[test]
fn a_body_edited_in_one_place_only_is_refused() {
    let text = write_restart(&scene(), &OutputSettings::every(7));
    let edited = text.replacen("stiffness 1000 ", "stiffness 2000 ", 1);
    assert_ne!(edited, text);
    let e = parse_restart(Path::new("e.restart"), &edited).unwrap_err().to_string();
    let line = text.lines().position(|l| l.contains("stiffness 1000 ")).unwrap() + 1;
    assert!(e.starts_with(&format!("e.restart:{line}: stiffness: the body says '2000'")), "{e}");
    let wall = text.lines().find(|l| l.starts_with("IntersectionOfWalls id 1")).unwrap();
    // The cuboid oscillates: change the first component of its velocity, whatever it is.
    let mut words: Vec<&str> = wall.split_whitespace().collect();
    let v = words.iter().position(|w| *w == "velocity").unwrap() + 1;
    assert_ne!(words[v], "1");
    words[v] = "1";
    let moved = words.join(" ");
    let e = parse_restart(Path::new("e.restart"), &text.replacen(wall, &moved, 1)).unwrap_err().to_string();
    assert!(e.contains("velocity: the body says '1' where the [walls] section gives"), "{e}");
}

/// `.fstat`'s `deltat` is minus the sliding spring's length, as MercuryDPM writes it.
#[test]
fn fstat_tangential_overlap_has_mercurydpms_sign() {
    let sim = scene();
    let mut s = String::new();
    mercury_io::formats::write_fstat_record(&mut s, &sim);
    let deltat: Vec<f64> = s
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().nth(7).unwrap().parse().unwrap())
        .collect();
    assert!(!deltat.is_empty() && deltat.iter().all(|d| *d <= 0.0) && deltat.iter().any(|d| *d < 0.0), "{deltat:?}");
}

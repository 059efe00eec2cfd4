//! Interaction lines of a restart file: MercuryDPM 1.0's typed interactions in the body and
//! mercury's exact record of each in the trailing block.
//!
//! Body (one line per contact, `BaseInteraction::write` + `Interaction<...>::write`):
//!
//! ```text
//! LinearViscoelasticSlidingFrictionInteraction particleIds 3 7 timeStamp 1200 contactPoint x y z
//!     force fx fy fz torque 0 0 0 slidingSpring sx sy sz
//! LinearViscoelasticFrictionInteraction particleWallIds 5 0 timeStamp 1200 contactPoint ...
//!     force ... torque ... slidingSpring ... rollingSpring ... torsionSpring ...
//! ```
//!
//! `P` (the first id) is the particle with the lower id, `I` the other particle or the wall;
//! `force` is the force on `P`, the springs are seen from `P`. The parts after `torque` are
//! the ones MercuryDPM's interaction class of the pair's species reads: `maxOverlap` (plastic
//! normal law), `slidingSpring` (any friction), `rollingSpring torsionSpring` (`Friction`,
//! `MindlinRollingTorsion`), `wasInContact` (irreversible adhesion). MercuryDPM derives the class
//! from the species, never from the type word.
//!
//! Trailing block (`[interactions]`, one line per body line, same order, seen from `P`):
//!
//! ```text
//! normalForce fn tangentialForce tx ty tz [image sx sy sz] [history keys the body lacks]
//! ```
//!
//! the force split mercury keeps (the body's `force` is their sum, rounded), the periodic
//! image of `I` (when not the box itself) and any history the body has no key for.

use std::fmt::Write as _;

use glam::DVec3;
use mercury_core::contact::{AdhesionModel, ContactHistory, NormalModel, PairLaw};

use crate::IoError;
use crate::num::fmt_exact as x;
use crate::parse::Tokens;
use crate::species_io::friction_kind;

fn v3(v: DVec3) -> String {
    format!("{} {} {}", x(v.x), x(v.y), x(v.z))
}

/// The history parts the body line of a law carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Parts {
    /// `maxOverlap` (LinearPlasticViscoelastic).
    pub max_overlap: bool,
    /// `slidingSpring` (every friction law).
    pub sliding: bool,
    /// `rollingSpring torsionSpring` (Friction, MindlinRollingTorsion).
    pub spin: bool,
    /// `wasInContact` (IrreversibleAdhesive).
    pub was_in_contact: bool,
}

/// The parts MercuryDPM's interaction class for `law` writes and reads; `spin`: the pair's
/// MercuryDPM class is the full friction one (`species_io::friction_kind`).
pub(crate) fn parts(law: &PairLaw, spin: bool) -> Parts {
    let friction = friction_kind(&law.friction, spin);
    Parts {
        max_overlap: matches!(law.normal, NormalModel::LinearPlasticViscoelastic(_)),
        sliding: !friction.is_empty(),
        spin: friction == "Friction" || friction == "MindlinRollingTorsion",
        was_in_contact: matches!(law.adhesion, AdhesionModel::Irreversible(_)),
    }
}

/// MercuryDPM's class name of the interaction of `law` (`Interaction<...>::getName`): normal,
/// friction and adhesive part + `Interaction`. The Mindlin rolling-torsion interaction calls
/// its friction part `Friction` (`MindlinRollingTorsionInteraction::getBaseName`).
pub(crate) fn interaction_name(law: &PairLaw, spin: bool) -> String {
    let friction = match friction_kind(&law.friction, spin) {
        "MindlinRollingTorsion" => "Friction",
        k => k,
    };
    format!("{}{}{}Interaction", law.normal.kind(), friction, law.adhesion.kind())
}

/// The partner `I` of an interaction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BodyPartner {
    /// A particle id.
    Particle(u64),
    /// A wall id (its index).
    Wall(u64),
}

/// One body line, seen from `P`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BodyInteraction {
    /// Id of `P`.
    pub p: u64,
    /// `I`.
    pub partner: BodyPartner,
    /// `contactPoint` (absent: MercuryDPM's reader allows that).
    pub contact_point: Option<DVec3>,
    /// Force on `P`.
    pub force: DVec3,
    /// MercuryDPM's interaction torque (rolling and torsion friction).
    pub torque: DVec3,
    /// The history parts the line carries (the others default).
    pub history: ContactHistory,
}

/// Appends the body line of `c` for a contact governed by `law` (in the full friction class
/// with `spin`) at step `steps`.
pub(crate) fn write_body(out: &mut String, law: &PairLaw, spin: bool, steps: u64, c: &BodyInteraction) {
    let (key, i) = match c.partner {
        BodyPartner::Particle(i) => ("particleIds", i),
        BodyPartner::Wall(w) => ("particleWallIds", w),
    };
    let _ = write!(out, "{} {key} {} {i} timeStamp {steps}", interaction_name(law, spin), c.p);
    if let Some(cp) = c.contact_point {
        let _ = write!(out, " contactPoint {}", v3(cp));
    }
    let _ = write!(out, " force {} torque {}", v3(c.force), v3(c.torque));
    let p = parts(law, spin);
    let h = &c.history;
    if p.max_overlap {
        let _ = write!(out, " maxOverlap {}", x(h.max_overlap));
    }
    if p.sliding {
        let _ = write!(out, " slidingSpring {}", v3(h.sliding));
    }
    if p.spin {
        let _ = write!(out, " rollingSpring {} torsionSpring {}", v3(h.rolling), v3(h.torsion));
    }
    if p.was_in_contact {
        let _ = write!(out, " wasInContact {}", u8::from(h.bonded));
    }
    out.push('\n');
}

/// Reads the head of a body line: the type word (which must name an interaction; MercuryDPM
/// throws it away), `particleIds` or `particleWallIds` (MercuryDPM compares the word with
/// `particleIds` only) and the two ids.
pub(crate) fn parse_head(t: &mut Tokens) -> Result<(u64, BodyPartner), IoError> {
    let head = t.word("interaction")?;
    if !head.ends_with("Interaction") {
        return Err(t.err("interaction", format!("expected an interaction type (…Interaction), found '{head}'")));
    }
    let kind = t.word("particleIds")?;
    let p = t.u64(kind)?;
    let i = t.u64(kind)?;
    let partner = match kind {
        "particleIds" => BodyPartner::Particle(i),
        "particleWallIds" => BodyPartner::Wall(i),
        other => {
            return Err(t.err("particleIds", format!("expected particleIds or particleWallIds, found '{other}'")));
        }
    };
    Ok((p, partner))
}

fn flag(t: &mut Tokens, key: &str) -> Result<bool, IoError> {
    match t.kv_u64(key)? {
        0 => Ok(false),
        1 => Ok(true),
        b => Err(t.err(key, format!("expected 0 or 1, found {b}"))),
    }
}

/// Reads the rest of a body line after [`parse_head`], with the parts of the pair's `law`
/// (`spin`: in the full friction class).
pub(crate) fn parse_tail(
    t: &mut Tokens,
    p_id: u64,
    partner: BodyPartner,
    law: &PairLaw,
    spin: bool,
) -> Result<BodyInteraction, IoError> {
    t.key("timeStamp")?;
    t.step_count("timeStamp")?;
    let contact_point = if t.peek() == Some("contactPoint") { Some(t.kv_vec3("contactPoint")?) } else { None };
    let force = t.kv_vec3("force")?;
    let torque = t.kv_vec3("torque")?;
    let p = parts(law, spin);
    let mut history = ContactHistory::default();
    if p.max_overlap {
        history.max_overlap = t.kv_f64("maxOverlap")?;
    }
    if p.sliding {
        history.sliding = t.kv_vec3("slidingSpring")?;
    }
    if p.spin {
        history.rolling = t.kv_vec3("rollingSpring")?;
        history.torsion = t.kv_vec3("torsionSpring")?;
    }
    if p.was_in_contact {
        history.bonded = flag(t, "wasInContact")?;
    }
    t.expect_end()?;
    Ok(BodyInteraction { p: p_id, partner, contact_point, force, torque, history })
}

/// Mercury's exact record of one contact, seen from `P`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Exact {
    /// Normal force, positive when repulsive.
    pub normal_force: f64,
    /// Tangential force on `P`.
    pub tangential_force: DVec3,
    /// Periodic image of `I` as seen from `P`.
    pub image: [i8; 3],
    /// A mesh wall's contact: its unit normal from the particle into the wall (which of the
    /// mesh's contacts with the particle this is).
    pub contact_normal: Option<DVec3>,
}

/// Appends the trailing line of a contact: the exact forces, the image (if any) and the
/// history parts `law`'s body line (with `spin`) does not carry (where not zero).
pub(crate) fn write_exact(out: &mut String, law: &PairLaw, spin: bool, e: &Exact, history: &ContactHistory) {
    let _ = write!(out, "normalForce {} tangentialForce {}", x(e.normal_force), v3(e.tangential_force));
    if e.image != [0; 3] {
        let _ = write!(out, " image {} {} {}", e.image[0], e.image[1], e.image[2]);
    }
    if let Some(n) = e.contact_normal {
        let _ = write!(out, " contactNormal {}", v3(n));
    }
    let p = parts(law, spin);
    if !p.sliding && history.sliding != DVec3::ZERO {
        let _ = write!(out, " slidingSpring {}", v3(history.sliding));
    }
    if !p.spin && history.rolling != DVec3::ZERO {
        let _ = write!(out, " rollingSpring {}", v3(history.rolling));
    }
    if !p.spin && history.torsion != DVec3::ZERO {
        let _ = write!(out, " torsionSpring {}", v3(history.torsion));
    }
    if !p.max_overlap && history.max_overlap.to_bits() != 0 {
        let _ = write!(out, " maxOverlap {}", x(history.max_overlap));
    }
    if !p.was_in_contact && history.bonded {
        out.push_str(" bonded 1");
    }
    out.push('\n');
}

/// Reads a trailing line, completing `history` with the parts the body did not carry.
pub(crate) fn parse_exact(t: &mut Tokens, history: &mut ContactHistory) -> Result<Exact, IoError> {
    let normal_force = t.kv_f64("normalForce")?;
    let tangential_force = t.kv_vec3("tangentialForce")?;
    let mut image = [0i8; 3];
    if t.peek() == Some("image") {
        t.key("image")?;
        for s in &mut image {
            let w = t.word("image")?;
            *s = match w {
                "-1" => -1,
                "0" => 0,
                "1" => 1,
                _ => return Err(t.err("image", format!("expected -1, 0 or 1, found '{w}'"))),
            };
        }
    }
    let contact_normal = if t.peek() == Some("contactNormal") { Some(t.kv_vec3("contactNormal")?) } else { None };
    while let Some(key) = t.peek() {
        match key {
            "slidingSpring" => history.sliding = t.kv_vec3(key)?,
            "rollingSpring" => history.rolling = t.kv_vec3(key)?,
            "torsionSpring" => history.torsion = t.kv_vec3(key)?,
            "maxOverlap" => history.max_overlap = t.kv_f64(key)?,
            "bonded" => history.bonded = flag(t, key)?,
            other => {
                return Err(t.err(
                    "interaction",
                    format!(
                        "unexpected '{other}' (expected slidingSpring, rollingSpring, torsionSpring, maxOverlap or bonded)"
                    ),
                ));
            }
        }
    }
    Ok(Exact { normal_force, tangential_force, image, contact_normal })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use mercury_core::contact::{Adhesion, Friction, Species};

    use super::*;

    fn laws() -> Vec<PairLaw> {
        let linear = Species::linear(2000.0, 1e5, 0.63).unwrap();
        let sliding = linear
            .clone()
            .with_sliding_friction(Friction { stiffness: 1.2e4, dissipation: 0.063, coefficient: 0.5 })
            .unwrap();
        let full = sliding
            .clone()
            .with_rolling_friction(Friction { stiffness: 1.2e4, dissipation: 0.063, coefficient: 0.2 })
            .unwrap();
        let plastic = Species::linear_plastic(2000.0, 1e3, 5e3, 500.0, 0.05, 1e-3).unwrap();
        let sticky = linear.clone().with_irreversible_adhesion(Adhesion { max_force: 1e-3, stiffness: 10.0 }).unwrap();
        [linear, sliding, full, plastic, sticky].iter().map(Species::pair_law).collect()
    }

    #[test]
    fn names_and_parts_follow_mercurydpm() {
        let names: Vec<String> = laws().iter().map(|l| interaction_name(l, false)).collect();
        assert_eq!(
            names,
            [
                "LinearViscoelasticInteraction",
                "LinearViscoelasticSlidingFrictionInteraction",
                "LinearViscoelasticFrictionInteraction",
                "LinearPlasticViscoelasticInteraction",
                "LinearViscoelasticIrreversibleAdhesiveInteraction"
            ]
        );
        let line = |law: &PairLaw| {
            let mut s = String::new();
            let h = ContactHistory {
                sliding: DVec3::new(1e-6, 0.0, -2e-6),
                rolling: DVec3::new(0.0, 3e-7, 0.0),
                torsion: DVec3::new(0.0, 0.0, -0.0),
                max_overlap: 1e-5,
                bonded: true,
            };
            let c = BodyInteraction {
                p: 4,
                partner: BodyPartner::Wall(1),
                contact_point: Some(DVec3::new(0.1, 0.2, 0.3)),
                force: DVec3::new(0.0, 0.0, 1.5),
                torque: DVec3::ZERO,
                history: h,
            };
            write_body(&mut s, law, false, 77, &c);
            s
        };
        let all = laws();
        assert_eq!(
            line(&all[2]),
            format!(
                "LinearViscoelasticFrictionInteraction particleWallIds 4 1 timeStamp 77 contactPoint 0.1 0.2 0.3 \
                 force 0 0 1.5 torque 0 0 0 slidingSpring {} 0 {} rollingSpring 0 {} 0 torsionSpring 0 0 -0\n",
                x(1e-6),
                x(-2e-6),
                x(3e-7)
            )
        );
        assert!(line(&all[0]).ends_with("torque 0 0 0\n"));
        assert!(line(&all[3]).ends_with(&format!("torque 0 0 0 maxOverlap {}\n", x(1e-5))));
        assert!(line(&all[4]).ends_with("torque 0 0 0 wasInContact 1\n"));
        // Every line reads back with its law's parts.
        for law in &all {
            let text = line(law);
            let mut t = Tokens::new(Path::new("x.restart"), 3, text.trim_end());
            let (p, partner) = parse_head(&mut t).unwrap();
            let back = parse_tail(&mut t, p, partner, law, false).unwrap();
            let mut again = String::new();
            write_body(&mut again, law, false, 77, &back);
            assert_eq!(again, text);
        }
    }

    #[test]
    fn exact_lines_carry_what_the_body_lacks() {
        let all = laws();
        let h = ContactHistory { sliding: DVec3::new(1.0, 2.0, 3.0), max_overlap: 0.5, ..Default::default() };
        let e = Exact {
            normal_force: 0.25,
            tangential_force: DVec3::new(0.0, -1.0, 0.0),
            image: [1, 0, -1],
            contact_normal: None,
        };
        let mut s = String::new();
        write_exact(&mut s, &all[0], false, &e, &h);
        assert_eq!(s, "normalForce 0.25 tangentialForce 0 -1 0 image 1 0 -1 slidingSpring 1 2 3 maxOverlap 0.5\n");
        let mut back = ContactHistory::default();
        let mut t = Tokens::new(Path::new("x.restart"), 9, s.trim_end());
        assert_eq!(parse_exact(&mut t, &mut back).unwrap(), e);
        assert_eq!(back, h);
        let mut s = String::new();
        write_exact(&mut s, &all[1], false, &e, &h);
        assert!(!s.contains("slidingSpring"), "{s}");
        let mut t = Tokens::new(Path::new("x.restart"), 9, "normalForce 1 tangentialForce 0 0 0 spring 1");
        let err = parse_exact(&mut t, &mut back).unwrap_err().to_string();
        assert!(err.starts_with("x.restart:9: interaction: unexpected 'spring'"), "{err}");
    }
}

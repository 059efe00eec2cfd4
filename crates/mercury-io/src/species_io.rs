//! Restart-file lines for species and species pairs, in two layouts: MercuryDPM 1.0's (the
//! restart body, every pair after the higher of its two species, as `SpeciesHandler::write`
//! writes and `SpeciesHandler::readAndAddObject` reads them) and mercury's exact one (the
//! `[species]` section of the trailing block: overridden pairs only, and mercury's own keys).
//!
//! One line per species, in MercuryDPM's style: the class name is the composition
//! normal + friction + adhesion + `Species` (`LinearViscoelasticSlidingFrictionSpecies`,
//! `HertzianViscoelasticMindlinRollingTorsionSpecies`, ...) and the parameters follow as
//! key-value pairs with MercuryDPM's keys, in MercuryDPM's order:
//!
//! ```text
//! LinearViscoelasticFrictionSpecies id 0 density 2000 stiffness 100000 dissipation 0.63
//!     slidingStiffness 12000 slidingDissipation 0.16 slidingFrictionCoefficient 0.5
//!     slidingFrictionCoefficientStatic 0.5 rollingStiffness ... torsionFrictionCoefficientStatic 0.1
//! ```
//!
//! (one line in the file). An overridden pair is a `...MixedSpecies idA i idB j ...` line with
//! the same parameters and no density. Parts of each law:
//!
//! - normal: `LinearViscoelastic` (`stiffness dissipation`), `HertzianViscoelastic`
//!   (`elasticModulus dissipation [noTension 1]`, the flag a mercury extension), `LinearPlasticViscoelastic` (`loadingStiffness
//!   maxUnloadingStiffness [doConstantUnloadingStiffness 1] cohesionStiffness maxPenetration
//!   dissipation`);
//! - friction: none, `SlidingFriction` (`slidingStiffness slidingDissipation
//!   slidingFrictionCoefficient slidingFrictionCoefficientStatic`), `Friction` (the sliding keys,
//!   then `rollingStiffness rollingDissipation rollingFrictionCoefficient
//!   rollingFrictionCoefficientStatic` and the same four `torsion...` keys), `Mindlin`
//!   (`slidingDissipation slidingFrictionCoefficient slidingFrictionCoefficientStatic
//!   shearModulus`), `MindlinRollingTorsion` (Mindlin's keys, then the rolling and torsion
//!   keys). In `Friction` and `MindlinRollingTorsion` an absent sliding, rolling or torsion part
//!   is written as zeros, and four zeros read back as absent;
//! - adhesion: none, `ReversibleAdhesive` and `IrreversibleAdhesive` (`adhesionForceMax
//!   adhesionStiffness`), `JKRAdhesive` (`surfaceEnergy adhesionReach`; MercuryDPM's JKR keeps a
//!   stiffness instead of a reach, see `mercury_contact::JkrAdhesion`).
//!
//! In MercuryDPM's layout (read in pure stream mode, so a token MercuryDPM does not expect is
//! fatal) the two mercury extensions are left out: a Hertz law's `noTension` flag, and JKR
//! adhesion is written with MercuryDPM's keys `adhesionStiffness k surfaceEnergy w`, `k` the
//! tail stiffness mercury's law has at a representative effective radius (MercuryDPM keeps the
//! stiffness fixed, mercury the reach). The exact layout keeps both.
//!
//! Numbers are exact ([`crate::fmt_exact`]), so writing, reading and writing again gives the
//! same text; every value is validated by the law's constructor on reading, and errors name the
//! file, the line and the key.

use std::fmt::Write as _;

use mercury_core::contact::{
    AdhesionModel, ContactError, FrictionModel, HertzViscoelastic, JkrAdhesion, LinearAdhesion,
    LinearPlasticViscoelastic, LinearViscoelastic, MindlinFriction, NormalModel, PairLaw, RollingFriction,
    SlidingFriction, Species, SpeciesTable, TangentialModel, TorsionFriction,
};

use crate::IoError;
use crate::num::fmt_exact as x;
use crate::parse::{Lines, Tokens};

/// Writes `key value` pairs.
fn kv(out: &mut String, pairs: &[(&str, f64)]) {
    for (k, v) in pairs {
        let _ = write!(out, " {k} {}", x(*v));
    }
}

/// Which layout a line is written or read in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Layout {
    /// Mercury's exact layout (trailing block).
    Exact,
    /// MercuryDPM's layout (restart body); for writing, the effective radius at which a JKR
    /// law's tail stiffness is given.
    MercuryDpm { jkr_radius: f64 },
}

fn normal_text(out: &mut String, n: &NormalModel, layout: Layout) {
    match n {
        NormalModel::LinearViscoelastic(l) => kv(out, &[("stiffness", l.stiffness), ("dissipation", l.dissipation)]),
        NormalModel::HertzianViscoelastic(h) => {
            kv(out, &[("elasticModulus", h.elastic_modulus), ("dissipation", h.dissipation)]);
            if h.no_tension && layout == Layout::Exact {
                out.push_str(" noTension 1");
            }
        }
        NormalModel::LinearPlasticViscoelastic(p) => {
            kv(out, &[("loadingStiffness", p.loading_stiffness), ("maxUnloadingStiffness", p.max_unloading_stiffness)]);
            if p.constant_unloading_stiffness {
                out.push_str(" doConstantUnloadingStiffness 1");
            }
            kv(
                out,
                &[
                    ("cohesionStiffness", p.cohesion_stiffness),
                    ("maxPenetration", p.max_penetration),
                    ("dissipation", p.dissipation),
                ],
            );
        }
    }
}

/// Stiffness, dissipation, dynamic and static coefficient of a spring-Coulomb part.
type Four = [f64; 4];

fn sliding_four(t: &TangentialModel) -> Four {
    match t {
        TangentialModel::Sliding(s) => {
            [s.stiffness, s.dissipation, s.friction_coefficient, s.friction_coefficient_static]
        }
        _ => [0.0; 4],
    }
}

fn four_text(out: &mut String, prefix: &str, v: Four) {
    let _ = write!(
        out,
        " {prefix}Stiffness {} {prefix}Dissipation {} {prefix}FrictionCoefficient {} {prefix}FrictionCoefficientStatic {}",
        x(v[0]),
        x(v[1]),
        x(v[2]),
        x(v[3])
    );
}

fn spin_text(out: &mut String, f: &FrictionModel) {
    let r = f
        .rolling
        .map_or([0.0; 4], |r| [r.stiffness, r.dissipation, r.friction_coefficient, r.friction_coefficient_static]);
    let o = f
        .torsion
        .map_or([0.0; 4], |o| [o.stiffness, o.dissipation, o.friction_coefficient, o.friction_coefficient_static]);
    four_text(out, "rolling", r);
    four_text(out, "torsion", o);
}

/// MercuryDPM's friction class of `f`: [`FrictionModel::kind`], or with `spin` the full
/// `Friction` (`MindlinRollingTorsion`) class with zero rolling and torsion parts. A MercuryDPM
/// species of a full class whose rolling and torsion coefficients are zero is a sliding law
/// in mercury (zero parts are absent); `spin` writes it back in its class.
pub(crate) fn friction_kind(f: &FrictionModel, spin: bool) -> &'static str {
    match (f.kind(), spin) {
        ("" | "SlidingFriction", true) => "Friction",
        ("Mindlin", true) => "MindlinRollingTorsion",
        (k, _) => k,
    }
}

/// MercuryDPM's class of a law without the `Species` suffix (see [`friction_kind`]).
fn class(law: &PairLaw, spin: bool) -> String {
    format!("{}{}{}", law.normal.kind(), friction_kind(&law.friction, spin), law.adhesion.kind())
}

fn friction_text(out: &mut String, f: &FrictionModel, kind: &str) {
    match kind {
        "" => {}
        "SlidingFriction" => four_text(out, "sliding", sliding_four(&f.tangential)),
        "Friction" => {
            four_text(out, "sliding", sliding_four(&f.tangential));
            spin_text(out, f);
        }
        "Mindlin" | "MindlinRollingTorsion" => {
            if let TangentialModel::Mindlin(m) = &f.tangential {
                kv(
                    out,
                    &[
                        ("slidingDissipation", m.dissipation),
                        ("slidingFrictionCoefficient", m.friction_coefficient),
                        ("slidingFrictionCoefficientStatic", m.friction_coefficient_static),
                        ("shearModulus", m.shear_modulus),
                    ],
                );
            }
            if kind == "MindlinRollingTorsion" {
                spin_text(out, f);
            }
        }
        other => unreachable!("FrictionModel::kind returned an unknown kind '{other}'"),
    }
}

fn adhesion_text(out: &mut String, a: &AdhesionModel, layout: Layout) {
    match a {
        AdhesionModel::None => {}
        AdhesionModel::Reversible(l) | AdhesionModel::Irreversible(l) => {
            kv(out, &[("adhesionForceMax", l.max_force), ("adhesionStiffness", l.stiffness)])
        }
        AdhesionModel::Jkr(j) => match layout {
            Layout::Exact => kv(out, &[("surfaceEnergy", j.surface_energy), ("adhesionReach", j.reach)]),
            Layout::MercuryDpm { jkr_radius } => kv(
                out,
                &[("adhesionStiffness", j.pull_off_force(jkr_radius) / j.reach), ("surfaceEnergy", j.surface_energy)],
            ),
        },
    }
}

fn law_text(out: &mut String, law: &PairLaw, layout: Layout, spin: bool) {
    normal_text(out, &law.normal, layout);
    friction_text(out, &law.friction, friction_kind(&law.friction, spin));
    adhesion_text(out, &law.adhesion, layout);
}

/// The restart line of species `id` (without newline).
pub(crate) fn species_line(id: usize, s: &Species, layout: Layout) -> String {
    species_line_in(id, s, layout, false)
}

fn species_line_in(id: usize, s: &Species, layout: Layout, spin: bool) -> String {
    let law = s.pair_law();
    let mut o = format!("{}Species id {id} density {}", class(&law, spin), x(s.density));
    law_text(&mut o, &law, layout, spin);
    o
}

/// The restart line of the pair `(a, b)`, `a > b` (without newline).
pub(crate) fn mixed_line(a: usize, b: usize, law: &PairLaw, layout: Layout) -> String {
    mixed_line_in(a, b, law, layout, false)
}

fn mixed_line_in(a: usize, b: usize, law: &PairLaw, layout: Layout, spin: bool) -> String {
    let mut o = format!("{}MixedSpecies idA {a} idB {b}", class(law, spin));
    law_text(&mut o, law, layout, spin);
    o
}

/// Writes mercury's exact species lines (the trailing block's `[species]` section): each
/// species followed by its overridden pairs with lower-index species.
pub(crate) fn write_species(out: &mut String, table: &SpeciesTable) {
    for (i, s) in table.iter().enumerate() {
        let _ = writeln!(out, "{}", species_line(i, s, Layout::Exact));
        for b in 0..i {
            if table.is_overridden(i, b) {
                let _ = writeln!(out, "{}", mixed_line(i, b, table.pair(i, b), Layout::Exact));
            }
        }
    }
}

/// Writes MercuryDPM's species block (the restart body): `Species N`, then each species `k`
/// followed by its `k` mixed species with species `0 .. k-1` (`idA k idB b`), overridden or
/// not: MercuryDPM's reader takes exactly `k` mixed species after species `k`. A JKR law's
/// stiffness is given at the effective radius `jkr_radius`. The species in `full_friction`
/// (and their mixed species) are written in the full friction class (see [`friction_kind`]).
pub(crate) fn write_species_mdpm(out: &mut String, table: &SpeciesTable, jkr_radius: f64, full_friction: &[usize]) {
    let layout = Layout::MercuryDpm { jkr_radius };
    let _ = writeln!(out, "Species {}", table.len());
    for (i, s) in table.iter().enumerate() {
        let spin = full_friction.contains(&i);
        let _ = writeln!(out, "{}", species_line_in(i, s, layout, spin));
        for b in 0..i {
            let _ = writeln!(out, "{}", mixed_line_in(i, b, table.pair(i, b), layout, spin));
        }
    }
}

/// Whether a body species line of type `word` is a full friction class that mercury's law
/// `s` holds without rolling and torsion parts (zero in the file).
pub(crate) fn is_full_friction_without_spin(word: &str, s: &Species) -> bool {
    let full = word
        .strip_suffix("Species")
        .and_then(|name| {
            let normal = NORMAL_KINDS.iter().find(|k| name.starts_with(**k))?;
            let rest = &name[normal.len()..];
            Some(rest.starts_with("Friction") || rest.starts_with("MindlinRollingTorsion"))
        })
        .unwrap_or(false);
    full && !matches!(s.friction.kind(), "Friction" | "MindlinRollingTorsion")
}

/// Reads MercuryDPM's species block after its `Species N` line: `n` species, each followed by
/// its mixed species with every lower-index species (in order `idB = 0 .. k-1`). A mixed
/// species that differs from mercury's own mix of the two species overrides the pair. Also
/// returns the species of a full friction class without rolling and torsion parts
/// ([`is_full_friction_without_spin`]).
pub(crate) fn parse_species_mdpm(lines: &mut Lines, n: usize) -> Result<(SpeciesTable, Vec<usize>), IoError> {
    let mut table = SpeciesTable::new();
    let mut full = Vec::new();
    for k in 0..n {
        let mut t = lines.next_tokens("species")?;
        let word = t.peek().unwrap_or("");
        match parse_line(&mut t, Layout::MercuryDpm { jkr_radius: 0.0 })? {
            SpeciesLine::Species(id, s) if id == k => {
                if is_full_friction_without_spin(word, &s) {
                    full.push(k);
                }
                table.add(s);
            }
            SpeciesLine::Species(id, _) => return Err(t.err("id", format!("expected species id {k}, found {id}"))),
            SpeciesLine::Mixed(..) => {
                return Err(t.err("species", format!("expected species {k}, found a mixed species")));
            }
        }
        for b in 0..k {
            let mut t = lines.next_tokens("mixed species")?;
            match parse_line(&mut t, Layout::MercuryDpm { jkr_radius: 0.0 })? {
                SpeciesLine::Mixed(ia, ib, law) if ia == k && ib == b => {
                    if law != *table.pair(k, b) {
                        table.set_mixed(k, b, law).map_err(|e| invalid(&t, e))?;
                    }
                }
                _ => {
                    return Err(t.err(
                        "species",
                        format!(
                            "expected the mixed species of species {k} and {b} (…MixedSpecies idA {k} idB {b}): \
                             MercuryDPM writes species {k}'s {k} mixed species right after it"
                        ),
                    ));
                }
            }
        }
    }
    Ok((table, full))
}

/// One parsed line of the species section.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SpeciesLine {
    /// A species with its id.
    Species(usize, Species),
    /// An overridden pair.
    Mixed(usize, usize, PairLaw),
}

const NORMAL_KINDS: [&str; 3] = ["LinearPlasticViscoelastic", "LinearViscoelastic", "HertzianViscoelastic"];
const FRICTION_KINDS: [&str; 5] = ["MindlinRollingTorsion", "Mindlin", "SlidingFriction", "Friction", ""];
const ADHESION_KINDS: [&str; 4] = ["ReversibleAdhesive", "IrreversibleAdhesive", "JKRAdhesive", ""];

/// Splits a composite name (without the `Species` suffix) into its three kinds.
fn split_kind<'a>(t: &Tokens, name: &'a str) -> Result<(&'a str, &'a str, &'a str), IoError> {
    let unknown = || {
        t.err(
            "species",
            format!(
                "unknown species '{name}Species' (known: {{{}}}{{{}}}{{{}}}Species)",
                NORMAL_KINDS.join(", "),
                FRICTION_KINDS[..4].join(", ") + ", none",
                ADHESION_KINDS[..3].join(", ") + ", none"
            ),
        )
    };
    let normal = NORMAL_KINDS.iter().find(|k| name.starts_with(*k)).ok_or_else(unknown)?;
    let rest = &name[normal.len()..];
    for friction in FRICTION_KINDS {
        if let Some(adhesion) = rest.strip_prefix(friction).filter(|a| ADHESION_KINDS.contains(a)) {
            return Ok((normal, friction, adhesion));
        }
    }
    Err(unknown())
}

/// Maps a law constructor's error onto the line, naming the parameter.
fn invalid(t: &Tokens, e: ContactError) -> IoError {
    let field = match &e {
        ContactError::OutOfRange { name, .. } => name.to_string(),
        _ => "species".to_string(),
    };
    t.err(&field, e.to_string())
}

/// An optional `key 0|1` (absent: false).
fn optional_flag(t: &mut Tokens, key: &str) -> Result<bool, IoError> {
    if t.peek() != Some(key) {
        return Ok(false);
    }
    match t.kv_u64(key)? {
        0 => Ok(false),
        1 => Ok(true),
        b => Err(t.err(key, format!("expected 0 or 1, found {b}"))),
    }
}

fn read_normal(t: &mut Tokens, kind: &str, layout: Layout) -> Result<NormalModel, IoError> {
    Ok(match kind {
        "LinearViscoelastic" => {
            let k = t.kv_f64("stiffness")?;
            let g = t.kv_f64("dissipation")?;
            LinearViscoelastic::new(k, g).map_err(|e| invalid(t, e))?.into()
        }
        "HertzianViscoelastic" => {
            let e = t.kv_f64("elasticModulus")?;
            let d = t.kv_f64("dissipation")?;
            let no_tension = layout == Layout::Exact && optional_flag(t, "noTension")?;
            HertzViscoelastic::new(e, d).map_err(|e| invalid(t, e))?.with_no_tension(no_tension).into()
        }
        _ => {
            let k1 = t.kv_f64("loadingStiffness")?;
            let k2 = t.kv_f64("maxUnloadingStiffness")?;
            let constant = optional_flag(t, "doConstantUnloadingStiffness")?;
            let kc = t.kv_f64("cohesionStiffness")?;
            let phi = t.kv_f64("maxPenetration")?;
            let g = t.kv_f64("dissipation")?;
            let law = if constant {
                LinearPlasticViscoelastic::walton_braun(k1, k2, kc, phi, g)
            } else {
                LinearPlasticViscoelastic::new(k1, k2, kc, phi, g)
            };
            law.map_err(|e| invalid(t, e))?.into()
        }
    })
}

fn read_four(t: &mut Tokens, prefix: &str) -> Result<Four, IoError> {
    let mut v = [0.0; 4];
    for (i, key) in ["Stiffness", "Dissipation", "FrictionCoefficient", "FrictionCoefficientStatic"].iter().enumerate()
    {
        v[i] = t.kv_f64(&format!("{prefix}{key}"))?;
    }
    Ok(v)
}

/// Builds a spring-Coulomb part from its four values; all zero is absent.
fn four_part<T>(
    t: &Tokens,
    v: Four,
    new: impl Fn(f64, f64, f64) -> Result<T, ContactError>,
    with_static: impl Fn(T, f64) -> Result<T, ContactError>,
) -> Result<Option<T>, IoError> {
    if v == [0.0; 4] {
        return Ok(None);
    }
    let part = new(v[0], v[1], v[2]).and_then(|p| with_static(p, v[3])).map_err(|e| invalid(t, e))?;
    Ok(Some(part))
}

fn read_spin(t: &mut Tokens, f: &mut FrictionModel) -> Result<(), IoError> {
    let r = read_four(t, "rolling")?;
    f.rolling = four_part(t, r, RollingFriction::new, RollingFriction::with_static_coefficient)?;
    let o = read_four(t, "torsion")?;
    f.torsion = four_part(t, o, TorsionFriction::new, TorsionFriction::with_static_coefficient)?;
    Ok(())
}

fn read_friction(t: &mut Tokens, kind: &str) -> Result<FrictionModel, IoError> {
    let mut f = FrictionModel::NONE;
    match kind {
        "" => {}
        "SlidingFriction" | "Friction" => {
            let v = read_four(t, "sliding")?;
            let s = four_part(t, v, SlidingFriction::new, SlidingFriction::with_static_coefficient)?;
            f.tangential = match (s, kind) {
                (Some(s), _) => TangentialModel::Sliding(s),
                (None, "Friction") => TangentialModel::None,
                (None, _) => return Err(t.err("slidingStiffness", "SlidingFriction with all parameters zero")),
            };
            if kind == "Friction" {
                read_spin(t, &mut f)?;
            }
        }
        _ => {
            let d = t.kv_f64("slidingDissipation")?;
            let mu = t.kv_f64("slidingFrictionCoefficient")?;
            let mu_s = t.kv_f64("slidingFrictionCoefficientStatic")?;
            let g = t.kv_f64("shearModulus")?;
            let m = MindlinFriction::new(g, d, mu)
                .and_then(|m| m.with_static_coefficient(mu_s))
                .map_err(|e| invalid(t, e))?;
            f.tangential = TangentialModel::Mindlin(m);
            if kind == "MindlinRollingTorsion" {
                read_spin(t, &mut f)?;
            }
        }
    }
    Ok(f)
}

fn read_adhesion(t: &mut Tokens, kind: &str, layout: Layout) -> Result<AdhesionModel, IoError> {
    Ok(match kind {
        "" => AdhesionModel::None,
        "JKRAdhesive" if layout != Layout::Exact => {
            return Err(t.err(
                "adhesionStiffness",
                "MercuryDPM's JKRAdhesive keeps a fixed tail stiffness, mercury's a fixed reach: \
                 such a species is not converted",
            ));
        }
        "JKRAdhesive" => {
            let w = t.kv_f64("surfaceEnergy")?;
            let reach = t.kv_f64("adhesionReach")?;
            AdhesionModel::Jkr(JkrAdhesion::new(w, reach).map_err(|e| invalid(t, e))?)
        }
        _ => {
            let f = t.kv_f64("adhesionForceMax")?;
            let k = t.kv_f64("adhesionStiffness")?;
            let l = LinearAdhesion::new(f, k).map_err(|e| invalid(t, e))?;
            if kind == "ReversibleAdhesive" { AdhesionModel::Reversible(l) } else { AdhesionModel::Irreversible(l) }
        }
    })
}

fn read_law(t: &mut Tokens, name: &str, layout: Layout) -> Result<PairLaw, IoError> {
    let (n, f, a) = split_kind(t, name)?;
    let normal = read_normal(t, n, layout)?;
    let friction = read_friction(t, f)?;
    let adhesion = read_adhesion(t, a, layout)?;
    t.expect_end()?;
    Ok(PairLaw { normal, friction, adhesion })
}

/// Parses one species or mixed-species line of mercury's exact layout (the whole line).
pub(crate) fn parse_species_line(t: &mut Tokens) -> Result<SpeciesLine, IoError> {
    parse_line(t, Layout::Exact)
}

fn parse_line(t: &mut Tokens, layout: Layout) -> Result<SpeciesLine, IoError> {
    let head = t.word("species")?;
    if let Some(name) = head.strip_suffix("MixedSpecies") {
        let a = usize::try_from(t.kv_u64("idA")?).map_err(|_| t.err("idA", "index too large"))?;
        let b = usize::try_from(t.kv_u64("idB")?).map_err(|_| t.err("idB", "index too large"))?;
        return Ok(SpeciesLine::Mixed(a, b, read_law(t, name, layout)?));
    }
    let name = head
        .strip_suffix("Species")
        .ok_or_else(|| t.err("species", format!("expected a species line, found '{head}'")))?;
    let id = usize::try_from(t.kv_u64("id")?).map_err(|_| t.err("id", "index too large"))?;
    if layout != Layout::Exact && t.peek() == Some("groupID") {
        t.kv_u64("groupID")?;
    }
    let density = t.kv_f64("density")?;
    if layout != Layout::Exact && t.peek() == Some("constantRestitution") && optional_flag(t, "constantRestitution")? {
        return Err(
            t.err("constantRestitution", "species with constant restitution (forces per unit mass) are not supported")
        );
    }
    let law = read_law(t, name, layout)?;
    let s = Species::new(density, law.normal).map_err(|e| invalid(t, e))?;
    Ok(SpeciesLine::Species(id, s.with_friction(law.friction).with_adhesion(law.adhesion)))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    /// Every composition of normal x friction x adhesion, with awkward numbers.
    fn all_species() -> Vec<Species> {
        let normals: Vec<Species> = vec![
            Species::linear(2000.0, 1e5, 0.63).unwrap(),
            Species::hertz(2700.0, 7.0e10, 0.33, 0.5).unwrap(),
            Species::new(2700.0, HertzViscoelastic::from_restitution_without_tension(3e10, 0.7).unwrap().into())
                .unwrap(),
            Species::linear_plastic(1.0 / 3.0, 1e3, 5e3, 500.0, 0.05, 1e-3).unwrap(),
            Species::walton_braun(2500.0, 1e3, 4e3, 0.0, 1.0, 0.0).unwrap(),
        ];
        let sliding = SlidingFriction::new(1.2e4, 0.16, 0.5).unwrap().with_static_coefficient(0.6).unwrap();
        let mindlin = MindlinFriction::new(2.6e10, 0.1, 0.4).unwrap();
        let rolling = RollingFriction::new(1.2e4, 6.3e-2, 0.2).unwrap();
        let torsion = TorsionFriction::new(1.2e4, 0.0, 0.1).unwrap().with_static_coefficient(0.15).unwrap();
        let mut frictions = vec![FrictionModel::NONE];
        for tangential in [
            TangentialModel::None,
            TangentialModel::Sliding(sliding),
            TangentialModel::Sliding(SlidingFriction::viscous(0.1, 0.3).unwrap()),
            TangentialModel::Mindlin(mindlin),
        ] {
            for (r, o) in [(None, None), (Some(rolling), None), (None, Some(torsion)), (Some(rolling), Some(torsion))] {
                let f = FrictionModel { tangential, rolling: r, torsion: o };
                if f != FrictionModel::NONE {
                    frictions.push(f);
                }
            }
        }
        let adhesions = [
            AdhesionModel::None,
            AdhesionModel::Reversible(LinearAdhesion::new(1e-3, 10.0).unwrap()),
            AdhesionModel::Irreversible(LinearAdhesion::new(0.1, 1.0 / 7.0).unwrap()),
            AdhesionModel::Jkr(JkrAdhesion::new(0.05, 1e-7).unwrap()),
        ];
        let mut all = Vec::new();
        for n in &normals {
            for f in &frictions {
                for a in &adhesions {
                    all.push(n.clone().with_friction(*f).with_adhesion(*a));
                }
            }
        }
        all
    }

    fn parse(text: &str) -> SpeciesLine {
        let mut t = Tokens::new(Path::new("x.restart"), 7, text);
        parse_species_line(&mut t).unwrap()
    }

    #[test]
    fn every_composition_round_trips() {
        let all = all_species();
        assert_eq!(all.len(), 5 * 16 * 4);
        for (i, s) in all.iter().enumerate() {
            let line = species_line(i, s, Layout::Exact);
            let SpeciesLine::Species(id, back) = parse(&line) else { panic!("species line expected: {line}") };
            assert_eq!(id, i);
            assert_eq!(&back, s, "{line}");
            assert_eq!(species_line(id, &back, Layout::Exact), line);
            let law = s.pair_law();
            let mixed = mixed_line(3, 1, &law, Layout::Exact);
            assert_eq!(parse(&mixed), SpeciesLine::Mixed(3, 1, law), "{mixed}");
        }
    }

    #[test]
    fn mercurydpm_names_and_keys() {
        let s = Species::linear(2000.0, 1e5, 0.63)
            .unwrap()
            .with_sliding_friction(mercury_core::contact::Friction {
                stiffness: 1.2e4,
                dissipation: 0.16,
                coefficient: 0.5,
            })
            .unwrap()
            .with_rolling_friction(mercury_core::contact::Friction {
                stiffness: 1.2e4,
                dissipation: 6.3e-2,
                coefficient: 0.2,
            })
            .unwrap()
            .with_torsion_friction(mercury_core::contact::Friction {
                stiffness: 1.2e4,
                dissipation: 0.0,
                coefficient: 0.1,
            })
            .unwrap();
        assert_eq!(
            species_line(0, &s, Layout::Exact),
            "LinearViscoelasticFrictionSpecies id 0 density 2000 stiffness 100000 dissipation 0.63 \
             slidingStiffness 12000 slidingDissipation 0.16 slidingFrictionCoefficient 0.5 \
             slidingFrictionCoefficientStatic 0.5 rollingStiffness 12000 rollingDissipation 0.063 \
             rollingFrictionCoefficient 0.2 rollingFrictionCoefficientStatic 0.2 torsionStiffness 12000 \
             torsionDissipation 0 torsionFrictionCoefficient 0.1 torsionFrictionCoefficientStatic 0.1"
        );
        let l = Species::linear(2000.0, 1e4, 0.0).unwrap();
        assert_eq!(
            species_line(0, &l, Layout::Exact),
            "LinearViscoelasticSpecies id 0 density 2000 stiffness 10000 dissipation 0"
        );
        let wb = Species::walton_braun(1.0, 1.0, 2.0, 0.5, 0.25, 0.0).unwrap();
        assert_eq!(
            species_line(1, &wb, Layout::Exact),
            "LinearPlasticViscoelasticSpecies id 1 density 1 loadingStiffness 1 maxUnloadingStiffness 2 \
             doConstantUnloadingStiffness 1 cohesionStiffness 0.5 maxPenetration 0.25 dissipation 0"
        );
    }

    #[test]
    fn errors_name_line_and_key() {
        let bad = [
            ("LinearViscoelasticSpecies id 0 density 1 stiffness -1 dissipation 0", "stiffness"),
            ("LinearViscoelasticSpecies id 0 density 0 stiffness 1 dissipation 0", "density"),
            ("FooSpecies id 0 density 1", "species"),
            ("LinearViscoelasticFooSpecies id 0 density 1 stiffness 1 dissipation 0", "species"),
            ("LinearViscoelasticSpecies id 0 density 1 stiffness 1 damping 0", "dissipation"),
            (
                "LinearViscoelasticSlidingFrictionSpecies id 0 density 1 stiffness 1 dissipation 0 slidingStiffness 1 \
                 slidingDissipation 0 slidingFrictionCoefficient 0.5 slidingFrictionCoefficientStatic 0.4",
                "slidingFrictionCoefficientStatic",
            ),
            ("LinearViscoelasticSpecies id 0 density 1 stiffness 1 dissipation 0 extra", "end of line"),
            (
                "HertzianViscoelasticJKRAdhesiveSpecies id 0 density 1 elasticModulus 1 dissipation 0 surfaceEnergy 1",
                "adhesionReach",
            ),
        ];
        for (text, field) in bad {
            let mut t = Tokens::new(Path::new("x.restart"), 12, text);
            let e = parse_species_line(&mut t).unwrap_err();
            let msg = e.to_string();
            assert!(msg.starts_with("x.restart:12: "), "{msg}");
            match e {
                IoError::Format { field: f, .. } => assert_eq!(f, field, "{msg}"),
                other => panic!("format error expected, got {other}"),
            }
        }
    }
}

//! An independent check of restart files against MercuryDPM 1.0's reader, written from the
//! grammar notes `../shared/reference/mercurydpm-files/restart-format.md` (MercuryDPM's
//! `DPMBase::read`, `MercuryBase::read` and the objects' `read`, at fb0ebf1d), not from
//! mercury's parser: a file passes because MercuryDPM would read it, not because mercury's
//! writer and reader agree.
//!
//! The checker reads like MercuryDPM does:
//!
//! - **line mode** (header, file lines, domain, time, dimension line, walls, boundaries): a
//!   line is read on its own; extra tokens are never looked at, missing ones leave values
//!   unread;
//! - **stream mode, then skip to the end of the line** (particles, interactions): an object
//!   takes the tokens it wants from the stream, so a missing token pulls tokens from the
//!   next line;
//! - **pure stream mode** (species): line breaks mean nothing, a token too many is read as the
//!   next species' type or as the `Walls` keyword.
//!
//! It compares only the words MercuryDPM compares (`MercuryDPM`, the version, `runNumber`,
//! `interactionFile`, `writeVTK`, `random`, `xBallsArguments`, the section words `Walls`,
//! `Boundaries`, `Particles`, the type names, `groupID`, `constantRestitution`,
//! `positionAbsolute`, `vtkVisibility`, `renderedWalls`, `normal`, `timeStamp`,
//! `contactPoint`, `particleIds`, `hGrid`, `gridNeedsUpdate`). Every other key is skipped by
//! position, as MercuryDPM skips it; a second, stricter level ([`Severity::Layout`]) reports
//! where a key or a type word differs from what MercuryDPM itself writes.
//!
//! [`check`] returns what MercuryDPM would hold after reading ([`View`]) and the findings.

use mercury::DVec3;

/// How bad a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// MercuryDPM writes a different key or type word (its reader does not care).
    Layout,
    /// MercuryDPM reads the file but gets values other than those written.
    Misread,
    /// MercuryDPM stops (`logger(ERROR)`, `logger(FATAL)`, a crash, a loop that never ends).
    Fatal,
}

/// One finding: the line (1-based), its severity and what happens.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Line number.
    pub line: usize,
    /// Severity.
    pub severity: Severity,
    /// What MercuryDPM would do.
    pub message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {:?}: {}", self.line, self.severity, self.message)
    }
}

/// A file line (`File::read`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileView {
    /// `NO_FILE`, `ONE_FILE`, ...
    pub file_type: String,
    /// `saveCount`.
    pub save_count: u64,
    /// `counter`.
    pub counter: u64,
    /// `lastSavedTimeStep` (read only when the counter is not 0).
    pub last_saved: Option<u64>,
}

/// A species or mixed species: its type and its values in reading order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpeciesView {
    /// Type word.
    pub type_name: String,
    /// `id` (species) or `idA` (mixed).
    pub id: u64,
    /// `idB` of a mixed species.
    pub id_b: Option<u64>,
    /// `density` (species only).
    pub density: Option<f64>,
    /// `(key, value)` of the normal, friction and adhesive parts.
    pub values: Vec<(String, f64)>,
}

/// A wall (`BaseInteractable::read` and the wall's own `read`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WallView {
    /// Type word.
    pub type_name: String,
    /// `id`.
    pub id: u64,
    /// `indSpecies`.
    pub species: u64,
    /// `position`.
    pub position: DVec3,
    /// `orientation` (q0 first).
    pub orientation: [f64; 4],
    /// `velocity`.
    pub velocity: DVec3,
    /// `angularVelocity`.
    pub angular_velocity: DVec3,
    /// `force`.
    pub force: DVec3,
    /// An InfiniteWall's optional `normal`.
    pub normal: Option<DVec3>,
    /// An intersection's planes: a point and the orientation of the normal.
    pub planes: Vec<(DVec3, [f64; 4])>,
}

/// A boundary line: its type and values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoundaryView {
    /// Type word.
    pub type_name: String,
    /// `(key, values)` in reading order.
    pub values: Vec<(String, Vec<f64>)>,
}

/// A particle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParticleView {
    /// `id`.
    pub id: u64,
    /// `indSpecies`.
    pub species: u64,
    /// `position`.
    pub position: DVec3,
    /// `orientation`.
    pub orientation: [f64; 4],
    /// `velocity`.
    pub velocity: DVec3,
    /// `angularVelocity`.
    pub angular_velocity: DVec3,
    /// `force`.
    pub force: DVec3,
    /// `torque`.
    pub torque: DVec3,
    /// `radius`.
    pub radius: f64,
    /// `invMass` (0: fixed).
    pub inv_mass: f64,
}

/// An interaction.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InteractionView {
    /// Type word (thrown away by MercuryDPM).
    pub type_name: String,
    /// Whether `I` is a wall.
    pub wall: bool,
    /// `P`'s id.
    pub p: u64,
    /// `I`'s id.
    pub i: u64,
    /// `contactPoint`.
    pub contact_point: Option<DVec3>,
    /// `force`.
    pub force: DVec3,
    /// `torque`.
    pub torque: DVec3,
    /// `(key, values)` of the normal, friction and adhesive parts.
    pub parts: Vec<(String, Vec<f64>)>,
}

/// What MercuryDPM holds after reading a file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct View {
    /// The run's name.
    pub name: String,
    /// dataFile, fStatFile, eneFile, restartFile, statFile.
    pub files: Vec<FileView>,
    /// xMin, xMax, yMin, yMax, zMin, zMax.
    pub domain: [f64; 6],
    /// timeStep, time, timeMax.
    pub time: [f64; 3],
    /// ntimeSteps.
    pub steps: u64,
    /// systemDimensions, particleDimensions.
    pub dimensions: [u64; 2],
    /// gravity.
    pub gravity: DVec3,
    /// backgroundDrag.
    pub drag: f64,
    /// Species, in order.
    pub species: Vec<SpeciesView>,
    /// Mixed species, in MercuryDPM's order (01, 02, 12, 03, ...).
    pub mixed: Vec<SpeciesView>,
    /// Walls.
    pub walls: Vec<WallView>,
    /// Boundaries.
    pub boundaries: Vec<BoundaryView>,
    /// Particles.
    pub particles: Vec<ParticleView>,
    /// Interactions.
    pub interactions: Vec<InteractionView>,
    /// Whether an `hGrid` line followed the interactions.
    pub hgrid: bool,
}

/// MercuryDPM's `Quaternion::getAxis`: the image of the x axis.
pub fn quaternion_axis(q: [f64; 4]) -> DVec3 {
    let [a, b, c, d] = q;
    DVec3::new(a * a + b * b - c * c - d * d, 2.0 * (b * c + a * d), 2.0 * (b * d - a * c))
}

const FILE_TYPES: [&str; 4] = ["NO_FILE", "ONE_FILE", "MULTIPLE_FILES", "MULTIPLE_FILES_PADDED"];

/// The tokens of the file with their line numbers.
struct Src<'a> {
    lines: Vec<(usize, Vec<&'a str>)>,
    /// Next line (index into `lines`) and next token in it.
    line: usize,
    tok: usize,
    findings: Vec<Finding>,
}

impl<'a> Src<'a> {
    fn new(text: &'a str) -> Self {
        let lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.split_whitespace().collect())).collect();
        Self { lines, line: 0, tok: 0, findings: Vec::new() }
    }

    fn line_no(&self) -> usize {
        self.lines.get(self.line).map_or_else(|| self.lines.last().map_or(0, |l| l.0) + 1, |l| l.0)
    }

    fn find(&mut self, line: usize, severity: Severity, message: impl Into<String>) {
        self.findings.push(Finding { line, severity, message: message.into() });
    }

    /// The rest of the current line as a line-mode stream, moving to the next line
    /// (`helpers::getLineFromStringStream`).
    fn take_line(&mut self) -> Option<LineStream<'a>> {
        let (n, toks) = self.lines.get(self.line)?.clone();
        let rest = toks[self.tok.min(toks.len())..].to_vec();
        self.line += 1;
        self.tok = 0;
        Some(LineStream { line: n, toks: rest, pos: 0, failed: false })
    }

    /// Line mode: the whole next line.
    fn next_line(&mut self, what: &str) -> Option<LineStream<'a>> {
        let l = self.take_line();
        if l.is_none() {
            let n = self.line_no();
            self.find(n, Severity::Fatal, format!("end of file where the {what} line should be"));
        }
        l
    }

    /// Stream mode: the next token, across line ends; `(line, token)`.
    fn word(&mut self) -> Option<(usize, &'a str)> {
        while let Some((n, toks)) = self.lines.get(self.line) {
            if let Some(&t) = toks.get(self.tok) {
                self.tok += 1;
                return Some((*n, t));
            }
            self.line += 1;
            self.tok = 0;
        }
        None
    }

    /// Stream mode: the next token without taking it.
    fn peek(&self) -> Option<&'a str> {
        let (mut l, mut t) = (self.line, self.tok);
        while let Some((_, toks)) = self.lines.get(l) {
            if let Some(&w) = toks.get(t) {
                return Some(w);
            }
            l += 1;
            t = 0;
        }
        None
    }

    /// `is.ignore(..., '\n')` after an object: drops the rest of the current line. Returns the
    /// tokens dropped.
    fn skip_to_line_end(&mut self) -> usize {
        let dropped = self.lines.get(self.line).map_or(0, |(_, t)| t.len().saturating_sub(self.tok));
        if self.tok > 0 {
            self.line += 1;
            self.tok = 0;
        }
        dropped
    }

    /// Whether the stream sits at the start of a line (the previous object ended its line).
    fn at_line_start(&self) -> bool {
        self.tok == 0
    }
}

/// One line read in line mode.
struct LineStream<'a> {
    line: usize,
    toks: Vec<&'a str>,
    pos: usize,
    /// A value failed to parse or was missing: the rest of the line is not read.
    failed: bool,
}

impl<'a> LineStream<'a> {
    fn word(&mut self) -> Option<&'a str> {
        if self.failed {
            return None;
        }
        let w = self.toks.get(self.pos).copied();
        self.pos += 1;
        if w.is_none() {
            self.failed = true;
        }
        w
    }

    fn peek(&self) -> Option<&'a str> {
        if self.failed { None } else { self.toks.get(self.pos).copied() }
    }

    fn rest(&self) -> usize {
        self.toks.len().saturating_sub(self.pos)
    }
}

/// Parses a C++ `double` token as `operator>>` would take it whole.
fn parse_f64(t: &str) -> Option<f64> {
    let lower = t.to_ascii_lowercase();
    if ["nan", "-nan", "inf", "-inf", "infinity"].contains(&lower.as_str()) {
        return None;
    }
    t.parse::<f64>().ok()
}

/// The key/value reader shared by line mode and stream mode.
trait Reader<'a> {
    fn take(&mut self) -> Option<(usize, &'a str)>;
    fn look(&self) -> Option<&'a str>;
    fn src(&mut self) -> &mut Vec<Finding>;

    fn note(&mut self, line: usize, severity: Severity, message: String) {
        self.src().push(Finding { line, severity, message });
    }

    /// Skips the key (reporting when it is not `key`, MercuryDPM's own word).
    fn key(&mut self, key: &str, line: usize) -> bool {
        match self.take() {
            Some((n, w)) => {
                if w != key {
                    self.note(n, Severity::Layout, format!("'{w}' where MercuryDPM writes '{key}' (skipped)"));
                }
                true
            }
            None => {
                self.note(line, Severity::Misread, format!("'{key}' and its value are missing"));
                false
            }
        }
    }

    fn num(&mut self, key: &str, line: usize) -> f64 {
        match self.take() {
            Some((n, w)) => parse_f64(w).unwrap_or_else(|| {
                self.note(n, Severity::Misread, format!("{key}: '{w}' is not a number"));
                f64::NAN
            }),
            None => {
                self.note(line, Severity::Misread, format!("{key}: value missing"));
                f64::NAN
            }
        }
    }

    fn unsigned(&mut self, key: &str, line: usize) -> u64 {
        match self.take() {
            Some((n, w)) => w.parse::<u64>().unwrap_or_else(|_| {
                self.note(n, Severity::Misread, format!("{key}: '{w}' is not an unsigned integer"));
                0
            }),
            None => {
                self.note(line, Severity::Misread, format!("{key}: value missing"));
                0
            }
        }
    }

    fn kv(&mut self, key: &str, line: usize) -> f64 {
        self.key(key, line);
        self.num(key, line)
    }

    fn kv_u(&mut self, key: &str, line: usize) -> u64 {
        self.key(key, line);
        self.unsigned(key, line)
    }

    fn kv3(&mut self, key: &str, line: usize) -> DVec3 {
        self.key(key, line);
        DVec3::new(self.num(key, line), self.num(key, line), self.num(key, line))
    }

    fn kv4(&mut self, key: &str, line: usize) -> [f64; 4] {
        self.key(key, line);
        [self.num(key, line), self.num(key, line), self.num(key, line), self.num(key, line)]
    }

    /// `helpers::readOptionalVariable`: reads `key value` only when the next word is `key`.
    fn optional(&mut self, key: &str, line: usize) -> Option<f64> {
        if self.look() == Some(key) {
            self.take();
            Some(self.num(key, line))
        } else {
            None
        }
    }
}

struct InLine<'s, 'a> {
    ls: &'s mut LineStream<'a>,
    findings: &'s mut Vec<Finding>,
}

impl<'a> Reader<'a> for InLine<'_, 'a> {
    fn take(&mut self) -> Option<(usize, &'a str)> {
        self.ls.word().map(|w| (self.ls.line, w))
    }
    fn look(&self) -> Option<&'a str> {
        self.ls.peek()
    }
    fn src(&mut self) -> &mut Vec<Finding> {
        self.findings
    }
}

impl<'a> Reader<'a> for Src<'a> {
    fn take(&mut self) -> Option<(usize, &'a str)> {
        self.word()
    }
    fn look(&self) -> Option<&'a str> {
        self.peek()
    }
    fn src(&mut self) -> &mut Vec<Finding> {
        &mut self.findings
    }
}

/// Runs `f` on line `ls` in line mode, then reports tokens left over (MercuryDPM never looks
/// at them; MercuryDPM's writer leaves none).
fn line_mode<'a, T>(
    src: &mut Src<'a>,
    mut ls: LineStream<'a>,
    what: &str,
    f: impl FnOnce(&mut InLine<'_, 'a>) -> T,
) -> T {
    let line = ls.line;
    let out = {
        let mut r = InLine { ls: &mut ls, findings: &mut src.findings };
        f(&mut r)
    };
    if ls.rest() > 0 && !ls.failed {
        src.find(line, Severity::Layout, format!("{} token(s) after the {what} are never read", ls.rest()));
    }
    out
}

/// The parts of a species class from its type name: (normal, friction, adhesive).
fn species_parts(name: &str) -> Option<(&'static str, &'static str, &'static str)> {
    const NORMAL: [&str; 3] = ["LinearPlasticViscoelastic", "LinearViscoelastic", "HertzianViscoelastic"];
    const FRICTION: [&str; 5] = ["MindlinRollingTorsion", "Mindlin", "SlidingFriction", "Friction", ""];
    const ADHESIVE: [&str; 4] = ["ReversibleAdhesive", "IrreversibleAdhesive", "JKRAdhesive", ""];
    let n = NORMAL.iter().find(|n| name.starts_with(**n))?;
    let rest = &name[n.len()..];
    for f in FRICTION {
        if let Some(a) = rest.strip_prefix(f)
            && let Some(a) = ADHESIVE.iter().find(|x| **x == a)
        {
            // SpeciesHandler reads HertzianViscoelasticFriction as MindlinRollingTorsion.
            let f = if *n == "HertzianViscoelastic" && f == "Friction" { "MindlinRollingTorsion" } else { f };
            return Some((n, f, a));
        }
    }
    None
}

/// The species (and mixed species, with the `MixedSpecies` suffix) `SpeciesHandler` of
/// MercuryDPM 1.0 knows among the compositions of linear, plastic and Hertz laws; any other
/// type is replaced by a default `LinearViscoelasticSpecies` with a warning.
fn known_species(base: &str) -> bool {
    const KNOWN: [&str; 21] = [
        "LinearViscoelastic",
        "LinearPlasticViscoelastic",
        "LinearViscoelasticSlidingFriction",
        "LinearPlasticViscoelasticSlidingFriction",
        "LinearViscoelasticFriction",
        "LinearPlasticViscoelasticFriction",
        "LinearViscoelasticIrreversibleAdhesive",
        "LinearPlasticViscoelasticIrreversibleAdhesive",
        "LinearViscoelasticSlidingFrictionIrreversibleAdhesive",
        "LinearPlasticViscoelasticSlidingFrictionIrreversibleAdhesive",
        "LinearViscoelasticFrictionIrreversibleAdhesive",
        "LinearPlasticViscoelasticFrictionIrreversibleAdhesive",
        "LinearViscoelasticReversibleAdhesive",
        "LinearPlasticViscoelasticReversibleAdhesive",
        "LinearViscoelasticSlidingFrictionReversibleAdhesive",
        "LinearPlasticViscoelasticSlidingFrictionReversibleAdhesive",
        "LinearViscoelasticFrictionReversibleAdhesive",
        "LinearPlasticViscoelasticFrictionReversibleAdhesive",
        "LinearViscoelasticFrictionJKRAdhesive",
        "HertzianViscoelasticMindlin",
        "HertzianViscoelasticMindlinRollingTorsion",
    ];
    KNOWN.contains(&base) || base == "HertzianViscoelasticFriction"
}

fn normal_keys(n: &str) -> &'static [&'static str] {
    match n {
        "LinearViscoelastic" => &["stiffness", "dissipation"],
        "HertzianViscoelastic" => &["elasticModulus", "dissipation"],
        _ => &["loadingStiffness", "maxUnloadingStiffness", "cohesionStiffness", "maxPenetration", "dissipation"],
    }
}

const SLIDING: [&str; 4] =
    ["slidingStiffness", "slidingDissipation", "slidingFrictionCoefficient", "slidingFrictionCoefficientStatic"];
const SPIN: [&str; 8] = [
    "rollingStiffness",
    "rollingDissipation",
    "rollingFrictionCoefficient",
    "rollingFrictionCoefficientStatic",
    "torsionStiffness",
    "torsionDissipation",
    "torsionFrictionCoefficient",
    "torsionFrictionCoefficientStatic",
];
const MINDLIN: [&str; 4] =
    ["slidingDissipation", "slidingFrictionCoefficient", "slidingFrictionCoefficientStatic", "shearModulus"];

fn friction_keys(f: &str) -> Vec<&'static str> {
    match f {
        "SlidingFriction" => SLIDING.to_vec(),
        "Friction" => SLIDING.iter().chain(&SPIN).copied().collect(),
        "Mindlin" => MINDLIN.to_vec(),
        "MindlinRollingTorsion" => MINDLIN.iter().chain(&SPIN).copied().collect(),
        _ => Vec::new(),
    }
}

fn adhesive_keys(a: &str) -> &'static [&'static str] {
    match a {
        "ReversibleAdhesive" | "IrreversibleAdhesive" => &["adhesionForceMax", "adhesionStiffness"],
        "JKRAdhesive" => &["adhesionStiffness", "surfaceEnergy"],
        _ => &[],
    }
}

/// Reads one species or mixed species in pure stream mode; `None` when MercuryDPM does not
/// know the type (it then drops the rest of the line).
fn read_species(src: &mut Src, mixed: bool) -> Option<SpeciesView> {
    let (line, type_name) = match src.word() {
        Some(w) => w,
        None => {
            let n = src.line_no();
            src.find(n, Severity::Fatal, "end of file in the species block");
            return None;
        }
    };
    let suffix = if mixed { "MixedSpecies" } else { "Species" };
    let base = type_name.strip_suffix(suffix).filter(|b| !mixed || !b.is_empty());
    let parts = base.filter(|b| !b.ends_with("Mixed") && known_species(b)).and_then(species_parts);
    let Some((n, f, a)) = parts else {
        src.find(
            line,
            Severity::Misread,
            format!(
                "species type '{type_name}' is not known to SpeciesHandler: MercuryDPM warns, drops the line and uses a default {}",
                if mixed { "LinearViscoelasticMixedSpecies" } else { "LinearViscoelasticSpecies" }
            ),
        );
        src.skip_to_line_end();
        return None;
    };
    let mut s = SpeciesView { type_name: type_name.to_string(), ..Default::default() };
    if mixed {
        s.id = src.kv_u("idA", line);
        s.id_b = Some(src.kv_u("idB", line));
    } else {
        s.id = src.kv_u("id", line);
        src.optional("groupID", line);
        s.density = Some(src.kv("density", line));
        if src.optional("constantRestitution", line).is_some() {
            src.find(line, Severity::Layout, "constantRestitution is written only when true");
        }
    }
    let mut keys: Vec<&str> = normal_keys(n).to_vec();
    keys.extend(friction_keys(f));
    keys.extend(adhesive_keys(a));
    for (k, key) in keys.iter().enumerate() {
        if n == "LinearPlasticViscoelastic" && k == 2 && src.peek() == Some("doConstantUnloadingStiffness") {
            let v = src.optional("doConstantUnloadingStiffness", line).unwrap_or(0.0);
            s.values.push(("doConstantUnloadingStiffness".into(), v));
        }
        let v = src.kv(key, line);
        s.values.push((key.to_string(), v));
    }
    // MercuryDPM writes one species per line.
    if !src.at_line_start() && src.lines.get(src.line).is_some_and(|(_, t)| t.len() > src.tok) {
        let n = src.line_no();
        src.find(n, Severity::Layout, format!("more tokens on the line of {type_name} than its keys"));
    }
    Some(s)
}

fn friction_of(type_name: &str) -> (&'static str, &'static str, &'static str) {
    let base = type_name.strip_suffix("MixedSpecies").or_else(|| type_name.strip_suffix("Species")).unwrap_or("");
    species_parts(base).unwrap_or(("LinearViscoelastic", "", ""))
}

/// Checks `text` as MercuryDPM 1.0 reads it; returns MercuryDPM's view and the findings (none
/// for a file MercuryDPM reads exactly as written, with MercuryDPM's own keys).
pub fn check(text: &str) -> (View, Vec<Finding>) {
    let mut src = Src::new(text);
    let mut v = View::default();
    if read_head(&mut src, &mut v) {
        read_objects(&mut src, &mut v);
    }
    src.findings.sort_by_key(|f| f.line);
    (v, src.findings)
}

/// Header, file, domain, time and dimension lines; false if MercuryDPM stops.
fn read_head(src: &mut Src, v: &mut View) -> bool {
    let Some(mut ls) = src.next_line("header") else { return false };
    let line = ls.line;
    match ls.word() {
        Some("MercuryDPM") | Some("restart_version") => {}
        w => {
            src.find(line, Severity::Fatal, format!("first word {w:?}: not a valid restart file"));
            return false;
        }
    }
    match ls.word() {
        Some("1.0") | Some("0.14") => {}
        w => {
            src.find(line, Severity::Fatal, format!("version {w:?}: not 1.0 or 0.14 (3 is the legacy reader)"));
            return false;
        }
    }
    v.name = line_mode(src, ls, "header", |r| {
        if r.look().is_some_and(|w| w.starts_with('r')) {
            r.take();
            r.unsigned("runNumber", line);
        }
        r.key("name", line);
        let name = r.take().map(|(_, w)| w.to_string()).unwrap_or_default();
        // revision and repository are ignored.
        while r.take().is_some() {}
        name
    });
    if v.name.is_empty() {
        src.find(line, Severity::Misread, "no name: the output file names are not set");
    }
    for label in ["dataFile", "fStatFile", "eneFile", "restartFile", "statFile"] {
        let Some(ls) = src.next_line(label) else { return false };
        let Some(f) = read_file(src, ls, label) else { return false };
        v.files.push(f);
    }
    if src.peek_line_word() == Some("interactionFile") {
        let Some(ls) = src.next_line("interactionFile") else { return false };
        if read_file(src, ls, "interactionFile").is_none() {
            return false;
        }
    }
    let Some(ls) = src.next_line("domain") else { return false };
    v.domain = line_mode(src, ls, "domain", |r| {
        let line = 0;
        ["xMin", "xMax", "yMin", "yMax", "zMin", "zMax"].map(|k| r.kv(k, line))
    });
    let Some(ls) = src.next_line("time") else { return false };
    let (t, n) = line_mode(src, ls, "time", |r| {
        let dt = r.kv("timeStep", 0);
        let t = r.kv("time", 0);
        let n = r.kv_u("ntimeSteps", 0);
        let tmax = r.kv("timeMax", 0);
        ([dt, t, tmax], n)
    });
    v.time = t;
    v.steps = n;
    let Some(mut ls) = src.next_line("dimension") else { return false };
    let line = ls.line;
    let mut fatal = false;
    {
        let mut r = InLine { ls: &mut ls, findings: &mut src.findings };
        v.dimensions = [r.kv_u("systemDimensions", line), r.kv_u("particleDimensions", line)];
        v.gravity = r.kv3("gravity", line);
        v.drag = r.kv("backgroundDrag", line);
        loop {
            match r.take() {
                None => break,
                Some((_, "writeVTK")) => {
                    r.unsigned("writeVTK particles", line);
                    for what in ["walls", "interactions"] {
                        match r.take() {
                            Some((_, w)) if FILE_TYPES.contains(&w) => {}
                            w => {
                                r.note(
                                    line,
                                    Severity::Fatal,
                                    format!("writeVTK {what}: FileType {w:?} not recognized"),
                                );
                                fatal = true;
                            }
                        }
                    }
                    for what in
                        ["boundaries", "particle counter", "wall counter", "interaction counter", "boundary counter"]
                    {
                        r.unsigned(what, line);
                    }
                }
                Some((_, "writeWallDetailsVTK")) => {
                    let k = r.unsigned("writeWallDetailsVTK", line);
                    for _ in 0..k.min(1000) {
                        r.unsigned("writeWallDetailsVTK type", line);
                        if !r.take().is_some_and(|(_, w)| FILE_TYPES.contains(&w)) {
                            r.note(line, Severity::Fatal, "writeWallDetailsVTK: FileType not recognized".into());
                            fatal = true;
                        }
                    }
                    r.unsigned("writeWallDetailsVTK counter", line);
                }
                Some((_, "random")) => {
                    for k in ["type", "a", "c", "m", "p", "q", "seed"] {
                        r.unsigned(&format!("random {k}"), line);
                    }
                }
                Some((_, "xBallsArguments")) => while r.take().is_some() {},
                Some((n, w)) => {
                    r.note(
                        n,
                        Severity::Misread,
                        format!("'{w}' after backgroundDrag: MercuryDPM drops it and the rest of the line"),
                    );
                    while r.take().is_some() {}
                }
            }
        }
    }
    !fatal
}

impl Src<'_> {
    /// The first word of the next line.
    fn peek_line_word(&self) -> Option<&str> {
        self.lines.get(self.line).and_then(|(_, t)| t.get(self.tok)).copied()
    }
}

fn read_file<'a>(src: &mut Src<'a>, ls: LineStream<'a>, label: &str) -> Option<FileView> {
    let line = ls.line;
    let mut fatal = false;
    let f = line_mode(src, ls, label, |r| {
        r.key(label, line);
        if r.look() == Some("name") {
            r.take();
            r.take();
        }
        r.key("fileType", line);
        let file_type = match r.take() {
            Some((_, w)) if FILE_TYPES.contains(&w) => w.to_string(),
            w => {
                r.note(line, Severity::Fatal, format!("operator>>: FileType {:?} not recognized", w.map(|w| w.1)));
                fatal = true;
                String::new()
            }
        };
        let save_count = r.kv_u("saveCount", line);
        let counter = r.kv_u("counter", line);
        let last_saved = (counter != 0).then(|| r.kv_u("lastSavedTimeStep", line));
        FileView { file_type, save_count, counter, last_saved }
    });
    (!fatal).then_some(f)
}

/// Species, walls, boundaries, particles, interactions and the hGrid line.
fn read_objects(src: &mut Src, v: &mut View) {
    // Species: pure stream mode.
    let line = src.line_no();
    src.key("Species", line);
    let n_species = src.unsigned("Species", line);
    for k in 0..n_species.min(1 << 16) {
        let s = read_species(src, false);
        if let Some(s) = &s
            && s.id != k
        {
            src.find(line, Severity::Layout, format!("species {k} has id {}", s.id));
        }
        v.species.push(s.unwrap_or_default());
        for b in 0..k {
            let m = read_species(src, true);
            if let Some(m) = &m
                && (m.id != k || m.id_b != Some(b))
            {
                let n = src.line_no();
                src.find(
                    n,
                    Severity::Layout,
                    format!("mixed species {b}-{k} written as idA {} idB {:?}", m.id, m.id_b),
                );
            }
            v.mixed.push(m.unwrap_or_default());
        }
    }
    // DPMBase::read: the Walls word is compared.
    match src.word() {
        Some((_, "Walls")) => {}
        w => {
            let n = w.map_or(src.line_no(), |w| w.0);
            src.find(
                n,
                Severity::Fatal,
                format!("Error during restart: 'Walls' argument could not be found (found {:?})", w.map(|w| w.1)),
            );
            return;
        }
    }
    let line = src.line_no();
    let n_walls = src.unsigned("Walls", line);
    src.skip_to_line_end();
    for k in 0..n_walls.min(1 << 16) {
        let Some(ls) = src.next_line("wall") else { return };
        let w = read_wall(src, ls);
        if w.id != k {
            let n = src.line_no() - 1;
            src.find(n, Severity::Layout, format!("wall {k} has id {}", w.id));
        }
        v.walls.push(w);
    }
    match src.word() {
        Some((_, "Boundaries")) => {}
        w => {
            let n = w.map_or(src.line_no(), |w| w.0);
            src.find(
                n,
                Severity::Fatal,
                format!("'Boundaries' argument could not be found (found {:?})", w.map(|w| w.1)),
            );
            return;
        }
    }
    let line = src.line_no();
    let n_b = src.unsigned("Boundaries", line);
    src.skip_to_line_end();
    for _ in 0..n_b.min(1 << 16) {
        let Some(ls) = src.next_line("boundary") else { return };
        if let Some(b) = read_boundary(src, ls) {
            v.boundaries.push(b);
        }
    }
    match src.word() {
        Some((_, "Particles")) => {}
        w => {
            let n = w.map_or(src.line_no(), |w| w.0);
            src.find(
                n,
                Severity::Fatal,
                format!("'Particles' argument could not be found (found {:?})", w.map(|w| w.1)),
            );
            return;
        }
    }
    let line = src.line_no();
    let n_p = src.unsigned("Particles", line);
    src.skip_to_line_end();
    for _ in 0..n_p.min(1 << 24) {
        match read_particle(src) {
            Some(p) => v.particles.push(p),
            None => return,
        }
    }
    // InteractionHandler::read: the word is not compared.
    let line = src.line_no();
    src.key("Interactions", line);
    let n_i = src.unsigned("Interactions", line);
    src.skip_to_line_end();
    for _ in 0..n_i.min(1 << 24) {
        match read_interaction(src, v) {
            Some(i) => v.interactions.push(i),
            None => return,
        }
    }
    // MercuryBase::read: the next line is parsed only if it starts with hGrid.
    if let Some(ls) = src.take_line()
        && ls.toks.first() == Some(&"hGrid")
    {
        v.hgrid = true;
        match ls.toks.iter().position(|w| *w == "gridNeedsUpdate") {
            None => {
                src.find(ls.line, Severity::Fatal, "hGrid line without gridNeedsUpdate: the reader's loop never ends")
            }
            Some(k) if ls.toks.len() < k + 8 => src.find(ls.line, Severity::Misread, "hGrid line ends early"),
            Some(_) => {}
        }
    }
}

fn read_wall<'a>(src: &mut Src<'a>, ls: LineStream<'a>) -> WallView {
    let line = ls.line;
    line_mode(src, ls, "wall", |r| {
        let mut w = WallView::default();
        let Some((_, type_name)) = r.take() else { return w };
        w.type_name = type_name.to_string();
        let intersection = match type_name {
            "InfiniteWall" => false,
            "IntersectionOfWalls" | "AxisymmetricIntersectionOfWalls" => true,
            other => {
                r.note(
                    line,
                    Severity::Misread,
                    format!("wall type '{other}' unknown: MercuryDPM puts a default InfiniteWall in its place"),
                );
                while r.take().is_some() {}
                return w;
            }
        };
        w.id = r.kv_u("id", line);
        r.optional("groupID", line);
        w.species = r.kv_u("indSpecies", line);
        w.position = r.kv3("position", line);
        if r.look() == Some("positionAbsolute") {
            r.kv3("positionAbsolute", line);
        }
        w.orientation = r.kv4("orientation", line);
        w.velocity = r.kv3("velocity", line);
        w.angular_velocity = r.kv3("angularVelocity", line);
        // BaseInteractable::read: a '0' where 'force' should be makes it skip one more word.
        if r.look() == Some("0") {
            r.note(line, Severity::Misread, "'0' where 'force' should be: one more word is skipped".into());
            r.take();
        }
        w.force = r.kv3("force", line);
        r.kv3("torque", line);
        r.optional("vtkVisibility", line);
        if r.look() == Some("renderedWalls") {
            r.note(line, Severity::Layout, "renderedWalls is not checked".into());
            while r.take().is_some() {}
            return w;
        }
        if !intersection {
            if r.look() == Some("normal") {
                w.normal = Some(r.kv3("normal", line));
            }
        } else {
            let m = r.kv_u("numIntersectionOfWalls", line);
            for _ in 0..m.min(1 << 12) {
                if r.look() == Some("normal") {
                    let n = r.kv3("normal", line);
                    let p = r.kv3("position", line);
                    r.note(
                        line,
                        Severity::Layout,
                        "older normal/position group (MercuryDPM writes position/orientation)".into(),
                    );
                    w.planes.push((p, normal_quaternion_of(n)));
                } else {
                    let p = r.kv3("position", line);
                    let q = r.kv4("orientation", line);
                    w.planes.push((p, q));
                }
            }
        }
        for q in std::iter::once(&w.orientation).chain(w.planes.iter().map(|p| &p.1)) {
            let len = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            // A NaN component is not a unit quaternion either.
            if mercury::check::exceeds((len - 1.0).abs(), 1e-9) {
                r.note(line, Severity::Misread, format!("orientation {q:?} is not a unit quaternion"));
            }
        }
        w
    })
}

/// The grammar notes' `setOrientationViaNormal`, for the older `normal` groups only.
fn normal_quaternion_of(n: DVec3) -> [f64; 4] {
    let n = n.normalize_or_zero();
    if n.x <= -1.0 + 1e-14 {
        return [0.0, 0.0, 1.0, 0.0];
    }
    let q = [1.0 + n.x, 0.0, -n.z, n.y];
    let l = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    q.map(|c| c / l)
}

/// MercuryDPM 1.0's boundary classes other than the periodic ones (anchor §2).
const OTHER_BOUNDARIES: [&str; 22] = [
    "AngledPeriodicBoundary",
    "CircularPeriodicBoundary",
    "TimeDependentPeriodicBoundary",
    "ShearBoxBoundary",
    "InsertionBoundary",
    "CubeInsertionBoundary",
    "HopperInsertionBoundary",
    "ChuteInsertionBoundary",
    "CylinderInsertionBoundary",
    "SphereInsertionBoundary",
    "BidisperseCubeInsertionBoundary",
    "PolydisperseInsertionBoundary",
    "FixedClusterInsertionBoundary",
    "RandomClusterInsertionBoundary",
    "DropletBoundary",
    "DeletionBoundary",
    "CubeDeletionBoundary",
    "FluxBoundary",
    "ConstantMassFlowMaserBoundary",
    "SubcriticalMaserBoundary",
    "StressStrainControlBoundary",
    "HeaterBoundary",
];

fn read_boundary<'a>(src: &mut Src<'a>, ls: LineStream<'a>) -> Option<BoundaryView> {
    let line = ls.line;
    line_mode(src, ls, "boundary", |r| {
        let (_, type_name) = r.take()?;
        let mut b = BoundaryView { type_name: type_name.to_string(), values: Vec::new() };
        let keys: &[(&str, usize)] = match type_name {
            "PeriodicBoundary" => {
                &[("normal", 3), ("scaleFactor", 1), ("distanceLeft", 1), ("distanceRight", 1), ("shift", 3)]
            }
            "LeesEdwardsBoundary" => &[("left", 1), ("right", 1), ("down", 1), ("up", 1), ("shift", 1), ("vel", 1)],
            other if OTHER_BOUNDARIES.contains(&other) => {
                // MercuryDPM's own boundary with its own grammar (not checked here: mercury
                // writes such lines only as it read them).
                while r.take().is_some() {}
                return Some(b);
            }
            other => {
                r.note(
                    line,
                    Severity::Misread,
                    format!("boundary type '{other}' unknown: MercuryDPM warns and skips the line"),
                );
                while r.take().is_some() {}
                return None;
            }
        };
        b.values.push(("id".into(), vec![r.kv_u("id", line) as f64]));
        r.optional("groupID", line);
        for (k, n) in keys {
            r.key(k, line);
            let vals = (0..*n).map(|_| r.num(k, line)).collect();
            b.values.push((k.to_string(), vals));
        }
        Some(b)
    })
}

fn read_particle(src: &mut Src) -> Option<ParticleView> {
    let Some((line, type_name)) = src.word() else {
        let n = src.line_no();
        src.find(n, Severity::Fatal, "end of file in the particles");
        return None;
    };
    if !src_started_line(src, line) {
        src.find(line, Severity::Misread, "a particle does not start its own line");
    }
    if type_name != "BaseParticle" && type_name != "SphericalParticle" {
        src.find(line, Severity::Fatal, format!("particle type '{type_name}': a null particle, MercuryDPM crashes"));
        return None;
    }
    let mut p = ParticleView { id: src.kv_u("id", line), ..Default::default() };
    src.optional("groupID", line);
    p.species = src.kv_u("indSpecies", line);
    p.position = src.kv3("position", line);
    if src.peek() == Some("positionAbsolute") {
        src.kv3("positionAbsolute", line);
    }
    p.orientation = src.kv4("orientation", line);
    p.velocity = src.kv3("velocity", line);
    p.angular_velocity = src.kv3("angularVelocity", line);
    if src.peek() == Some("0") {
        src.find(line, Severity::Misread, "'0' where 'force' should be: one more word is skipped");
        src.word();
    }
    p.force = src.kv3("force", line);
    p.torque = src.kv3("torque", line);
    p.radius = src.kv("radius", line);
    p.inv_mass = src.kv("invMass", line);
    src.optional("timeStamp", line);
    end_object(src, line, "particle");
    Some(p)
}

/// Whether the last token taken (at `line`) was the first of its line.
fn src_started_line(src: &Src, line: usize) -> bool {
    src.tok == 1 && src.lines.get(src.line).is_some_and(|(n, _)| *n == line)
}

/// After an object in stream mode: it must have ended on its own line; the rest of the line is
/// dropped.
fn end_object(src: &mut Src, line: usize, what: &str) {
    let now = src.lines.get(src.line).map_or(0, |l| l.0);
    if now != line {
        src.find(line, Severity::Misread, format!("the {what} took tokens from line {now}: a token is missing"));
    }
    let dropped = src.skip_to_line_end();
    if dropped > 0 {
        src.find(line, Severity::Layout, format!("{dropped} token(s) after the {what} are dropped"));
    }
}

fn read_interaction(src: &mut Src, v: &View) -> Option<InteractionView> {
    let Some((line, type_name)) = src.word() else {
        let n = src.line_no();
        src.find(n, Severity::Fatal, "end of file in the interactions");
        return None;
    };
    let mut it = InteractionView { type_name: type_name.to_string(), ..Default::default() };
    // The second word is compared with particleIds; anything else is particle-wall.
    let kind = src.word().map(|w| w.1).unwrap_or("");
    it.wall = kind != "particleIds";
    if it.wall && kind != "particleWallIds" {
        src.find(line, Severity::Layout, format!("'{kind}' where MercuryDPM writes particleIds or particleWallIds"));
    }
    it.p = src.unsigned("idP", line);
    it.i = src.unsigned("idI", line);
    let p = v.particles.iter().find(|q| q.id == it.p);
    let species_i = if it.wall {
        v.walls.iter().find(|w| w.id == it.i).map(|w| w.species)
    } else {
        v.particles.iter().find(|q| q.id == it.i).map(|q| q.species)
    };
    let (Some(p), Some(si)) = (p, species_i) else {
        src.find(
            line,
            Severity::Fatal,
            format!("ids {} / {} not in the file: a null pointer, MercuryDPM crashes", it.p, it.i),
        );
        return None;
    };
    src.kv("timeStamp", line);
    if src.peek() == Some("contactPoint") {
        it.contact_point = Some(src.kv3("contactPoint", line));
    }
    it.force = src.kv3("force", line);
    it.torque = src.kv3("torque", line);
    // The class comes from the mixed species of the two objects.
    let (a, b) = (p.species.max(si), p.species.min(si));
    let class = if a == b {
        v.species.get(a as usize).map(|s| s.type_name.clone())
    } else {
        let k = (a * (a.saturating_sub(1)) / 2 + b) as usize;
        v.mixed.get(k).map(|s| s.type_name.clone())
    };
    let Some(class) = class else {
        src.find(line, Severity::Fatal, format!("no species for the pair ({a}, {b})"));
        return None;
    };
    let (n, f, ad) = friction_of(&class);
    let mut parts: Vec<&str> = Vec::new();
    if n == "LinearPlasticViscoelastic" {
        parts.push("maxOverlap");
    }
    match f {
        "SlidingFriction" | "Mindlin" => parts.push("slidingSpring"),
        "Friction" | "MindlinRollingTorsion" => parts.extend(["slidingSpring", "rollingSpring", "torsionSpring"]),
        _ => {}
    }
    if ad == "IrreversibleAdhesive" {
        parts.push("wasInContact");
    }
    for key in parts {
        let vals = if key == "maxOverlap" || key == "wasInContact" {
            vec![src.kv(key, line)]
        } else {
            let v3 = src.kv3(key, line);
            vec![v3.x, v3.y, v3.z]
        };
        it.parts.push((key.to_string(), vals));
    }
    let friction_word = if f == "MindlinRollingTorsion" { "Friction" } else { f };
    let expected = format!("{n}{friction_word}{ad}Interaction");
    if it.type_name != expected {
        src.find(line, Severity::Layout, format!("type '{}' where MercuryDPM writes '{expected}'", it.type_name));
    }
    end_object(src, line, "interaction");
    Some(it)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(rel: &str) -> String {
        let p = crate::util::testdata_dir("mercurydpm").join(rel);
        std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    }

    /// The checker accepts MercuryDPM's own files without a finding (it was written from the
    /// grammar notes; these files were written by MercuryDPM).
    #[test]
    fn mercurydpm_samples_have_no_findings() {
        for (rel, particles, interactions, walls) in [
            ("samples/FreeFallSelfTest.restart", 1, 0, 1),
            ("samples/ChutePeriodicDemo.restart", 267, 46, 1),
            ("samples/HourGlass2D.restart", 105, 70, 5),
            ("samples/HourGlass3DDemo.restart", 612, 22, 3),
        ] {
            let (v, findings) = check(&sample(rel));
            let serious: Vec<_> = findings.iter().filter(|f| f.severity > Severity::Layout).collect();
            assert!(serious.is_empty(), "{rel}: {serious:?}");
            // The chute's insertion boundary is MercuryDPM's but not checked here.
            let layout: Vec<_> = findings.iter().filter(|f| f.severity == Severity::Layout).collect();
            assert!(layout.is_empty(), "{rel}: {layout:?}");
            assert_eq!(
                (v.particles.len(), v.interactions.len(), v.walls.len()),
                (particles, interactions, walls),
                "{rel}"
            );
            assert!(v.hgrid, "{rel}");
        }
    }

    /// mercury's gold restart files (testdata/<case>/) pass the checker: MercuryDPM reads them
    /// as written (the check beside `cargo xtask bless` for their format).
    #[test]
    fn mercurys_gold_restarts_have_no_findings() {
        let root = crate::util::testdata_dir("");
        let mut n = 0;
        for case in ["free_fall", "free_fall_fixed_particle", "elastic_collision", "inelastic_collision"] {
            for e in std::fs::read_dir(root.join(case)).unwrap() {
                let p = e.unwrap().path();
                if p.extension().is_some_and(|x| x == "restart") {
                    let (v, findings) = check(&std::fs::read_to_string(&p).unwrap());
                    assert!(findings.is_empty(), "{}: {findings:?}", p.display());
                    assert!(!v.particles.is_empty() && !v.hgrid, "{}", p.display());
                    n += 1;
                }
            }
        }
        assert_eq!(n, 4);
    }

    /// The 0.14 gold file (an older revision) has no backgroundDrag: MercuryDPM 1.0 reads its
    /// writeVTK key as the drag's and drops the rest of that line, and nothing else.
    #[test]
    fn the_older_gold_file_misreads_only_its_dimension_line() {
        let (v, findings) = check(&sample("FreeFallSelfTest.restart"));
        assert!(findings.iter().all(|f| f.line == 10 && f.severity <= Severity::Misread), "{findings:?}");
        assert_eq!(findings.len(), 2, "{findings:?}");
        assert_eq!((v.particles.len(), v.walls.len(), v.species.len()), (1, 1, 1));
        assert_eq!(v.particles[0].inv_mass, 954.929658551372);
    }

    #[test]
    fn the_quaternion_convention_gives_the_samples_normals() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((quaternion_axis([s, 0.0, s, 0.0]) - DVec3::NEG_Z).length() < 1e-15);
        assert!((quaternion_axis([s, 0.0, 0.0, -s]) - DVec3::NEG_Y).length() < 1e-15);
        assert_eq!(quaternion_axis([0.0, 0.0, 1.0, 0.0]), DVec3::NEG_X);
        assert_eq!(quaternion_axis([1.0, 0.0, 0.0, 0.0]), DVec3::X);
    }

    /// The faults the grammar notes found with mercury's old files are found again.
    #[test]
    fn known_faults_are_found() {
        let good = sample("samples/FreeFallSelfTest.restart");
        let worst = |text: &str| check(text).1.iter().map(|f| f.severity).max();
        assert_eq!(worst(&good), None);
        // Four file lines: the fifth read takes the domain line.
        let four: String = good
            .lines()
            .filter(|l| !l.starts_with("statFile") && !l.starts_with("interactionFile"))
            .map(|l| format!("{l}\n"))
            .collect();
        let (_, f) = check(&four);
        assert!(f.iter().any(|f| f.severity == Severity::Fatal && f.message.contains("FileType")), "{f:?}");
        // A periodic line after the dimension line.
        let periodic = good.replace("Species 1", "periodic 1 1 0 skin 0.001\nSpecies 1");
        assert_eq!(worst(&periodic), Some(Severity::Fatal));
        // An extra token on a species line.
        let extra = good.replace("dissipation 0\n", "dissipation 0 extra 1\n");
        assert_eq!(worst(&extra), Some(Severity::Fatal));
        // A missing particle token pulls from the next line.
        let short = good.replace(" invMass 954.929658551372 timeStamp 0", "");
        assert_eq!(worst(&short), Some(Severity::Misread));
        // An extra token at the end of a particle line is dropped (tolerated, not MercuryDPM's).
        let tail = good.replace("invMass 954.929658551372", "invMass 954.929658551372 invInertia 0");
        assert_eq!(worst(&tail), Some(Severity::Layout));
        // hGrid without gridNeedsUpdate loops forever.
        let hgrid = good.replace("gridNeedsUpdate", "gridNeedsUpdateX");
        assert_eq!(worst(&hgrid), Some(Severity::Fatal));
        // A key misspelt is skipped by position: only the layout level notices.
        let key = good.replace("timeMax 1", "timeMaximum 1");
        assert_eq!(worst(&key), Some(Severity::Layout));
    }
}

//! Per-particle time series (`NAME.track`): the state of chosen particles every N steps, the
//! record every validation used to write by hand (a bouncing ball's height, a tracer's path
//! through a hopper, a rolling sphere's spin).
//!
//! `NAME.track`: a comment line `# mercury particle track: every N steps, particles id A B ...`,
//! a header line [`TRACK_HEADER`], then one line per tracked particle and record: the time,
//! the particle's id, position, velocity, angular velocity and the force on it (from the
//! last force computation, i.e. the force acting at that time), as exact round-trip numbers.
//! Records are taken at the start of every step whose number is a multiple of N, and at the
//! end of the run, as MercuryDPM's files are; a particle that is not in the simulation at a
//! record (not yet inserted, or deleted) has no line there.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;
use mercury_core::{BoxError, Output, OutputEvent, Simulation};

use crate::error::IoError;
use crate::num::fmt_exact;
use crate::output::write_atomic;

/// Header line of a track file (after the comment line).
pub const TRACK_HEADER: &str = "time id x y z vx vy vz wx wy wz fx fy fz";

/// One line of a track file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackRow {
    /// Simulated time.
    pub time: f64,
    /// Particle id.
    pub id: u64,
    /// Position.
    pub position: DVec3,
    /// Velocity.
    pub velocity: DVec3,
    /// Angular velocity.
    pub angular_velocity: DVec3,
    /// Force on the particle.
    pub force: DVec3,
}

impl TrackRow {
    /// The value of a column of [`TRACK_HEADER`] by name (`time`, `id`, `x`, ..., `fz`).
    pub fn column(&self, name: &str) -> Option<f64> {
        let v = |a: DVec3, i: usize| Some(a.to_array()[i]);
        match name {
            "time" => Some(self.time),
            "id" => Some(self.id as f64),
            "x" => v(self.position, 0),
            "y" => v(self.position, 1),
            "z" => v(self.position, 2),
            "vx" => v(self.velocity, 0),
            "vy" => v(self.velocity, 1),
            "vz" => v(self.velocity, 2),
            "wx" => v(self.angular_velocity, 0),
            "wy" => v(self.angular_velocity, 1),
            "wz" => v(self.angular_velocity, 2),
            "fx" => v(self.force, 0),
            "fy" => v(self.force, 1),
            "fz" => v(self.force, 2),
            _ => None,
        }
    }
}

/// The output sink writing `NAME.track` for the particles `ids` every `every` steps (see the
/// module documentation). A run continued from a restart keeps the file's records before the
/// restart time and appends after them, so a run killed and resumed writes the same lines as
/// one that was not.
///
/// ```no_run
/// use mercury_io::TrackOutput;
/// # use mercury_core::{NoHooks, Simulation};
/// # let mut sim = Simulation::new("bounce");
/// let mut track = TrackOutput::new("out/bounce", "bounce", vec![0], 100).unwrap();
/// sim.solve(&mut NoHooks, &mut track).unwrap();
/// ```
#[derive(Debug)]
pub struct TrackOutput {
    path: PathBuf,
    ids: Vec<u64>,
    every: u64,
    file: Option<BufWriter<File>>,
    last_step: Option<u64>,
}

impl TrackOutput {
    /// A sink writing `dir/NAME.track` (the folder is created); `ids` are particle ids (not
    /// indices, which change when particles are removed), `every >= 1` steps between records.
    pub fn new(dir: impl AsRef<Path>, name: &str, ids: Vec<u64>, every: u64) -> Result<Self, IoError> {
        let dir = dir.as_ref();
        if every == 0 {
            return Err(IoError::Format {
                path: dir.join(format!("{name}.track")),
                line: 0,
                field: "every".into(),
                message: "expected a whole number of steps >= 1, got 0".into(),
            });
        }
        std::fs::create_dir_all(dir).map_err(|e| IoError::os("cannot create folder", dir, e))?;
        let mut ids = ids;
        ids.sort_unstable();
        ids.dedup();
        Ok(Self { path: dir.join(format!("{name}.track")), ids, every, file: None, last_step: None })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Steps between records.
    pub fn every(&self) -> u64 {
        self.every
    }

    /// The ids tracked (sorted, without repeats).
    pub fn ids(&self) -> &[u64] {
        &self.ids
    }

    /// Opens the file at the first record: a fresh run writes the header; a continued run
    /// keeps the lines before its start time.
    fn open(&mut self, sim: &Simulation) -> Result<BufWriter<File>, IoError> {
        let list: Vec<String> = self.ids.iter().map(u64::to_string).collect();
        let mut head = format!(
            "# mercury particle track: every {} steps, particles id {}\n{TRACK_HEADER}\n",
            self.every,
            list.join(" ")
        );
        if sim.is_restarted() && self.path.exists() {
            // The records of the run before the restart point (a killed run may have written
            // later ones, which this run writes again).
            let t0 = sim.time();
            for row in read_track(&self.path)? {
                if row.time < t0 {
                    head.push_str(&row_line(&row));
                }
            }
        }
        write_atomic(&self.path, head.as_bytes())?;
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(&self.path)
            .map_err(|e| IoError::os("cannot open", &self.path, e))?;
        Ok(BufWriter::new(f))
    }

    fn record(&mut self, sim: &Simulation) -> Result<(), IoError> {
        if self.file.is_none() {
            let f = self.open(sim)?;
            self.file = Some(f);
        }
        let p = sim.particles();
        let mut rows: Vec<TrackRow> = (0..p.len())
            .filter(|&i| self.ids.binary_search(&p.id()[i]).is_ok())
            .map(|i| TrackRow {
                time: sim.time(),
                id: p.id()[i],
                position: p.position()[i],
                velocity: p.velocity()[i],
                angular_velocity: p.angular_velocity()[i],
                force: p.force()[i],
            })
            .collect();
        // Lines in id order, whatever the particles' indices.
        rows.sort_by_key(|r| r.id);
        let Some(file) = self.file.as_mut() else { return Ok(()) };
        for r in &rows {
            file.write_all(row_line(r).as_bytes()).map_err(|e| IoError::os("cannot write", &self.path, e))?;
        }
        self.last_step = Some(sim.steps());
        Ok(())
    }
}

fn row_line(r: &TrackRow) -> String {
    table_line(r.time, r.id, &[r.position, r.velocity, r.angular_velocity, r.force])
}

/// One line of a keyed table (the track, the wall loads): time, the key (a particle id or a
/// wall index), then the vectors' components, every number exact.
pub(crate) fn table_line(time: f64, key: impl std::fmt::Display, vectors: &[DVec3]) -> String {
    let mut s = format!("{} {key}", fmt_exact(time));
    for v in vectors {
        for c in v.to_array() {
            s.push(' ');
            s.push_str(&fmt_exact(c));
        }
    }
    s.push('\n');
    s
}

impl Output for TrackOutput {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        let due = match event {
            OutputEvent::Step => sim.steps().is_multiple_of(self.every),
            OutputEvent::Final => self.last_step != Some(sim.steps()),
        };
        if due {
            self.record(sim)?;
        }
        if event == OutputEvent::Final
            && let Some(f) = self.file.as_mut()
        {
            f.flush().map_err(|e| IoError::os("cannot write", &self.path, e))?;
        }
        Ok(())
    }
}

/// Reads a track file written by [`TrackOutput`]; errors name the file, the line and the
/// column.
pub fn read_track(path: &Path) -> Result<Vec<TrackRow>, IoError> {
    let rows = read_keyed_table::<u64>(path, TRACK_HEADER, "id", "a particle id")?;
    Ok(rows
        .into_iter()
        .map(|(id, v)| {
            let d = |i: usize| DVec3::new(v[i], v[i + 1], v[i + 2]);
            TrackRow { time: v[0], id, position: d(2), velocity: d(5), angular_velocity: d(8), force: d(11) }
        })
        .collect())
}

/// Reads a keyed table under `header` (the track, the wall loads): per row the key of column
/// 1 (of type `K`, the field `key`, described as `what` in errors) and every column as a
/// finite number (column 1 left 0). Errors name the file, the line and the column.
pub(crate) fn read_keyed_table<K: std::str::FromStr>(
    path: &Path,
    header: &str,
    key: &str,
    what: &str,
) -> Result<Vec<(K, Vec<f64>)>, IoError> {
    let text = crate::read_text(path)?;
    let err = |line: usize, field: &str, message: String| IoError::Format {
        path: path.to_path_buf(),
        line,
        field: field.into(),
        message,
    };
    let names: Vec<&str> = header.split(' ').collect();
    let mut rows = Vec::new();
    let mut seen_header = false;
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        if !seen_header {
            if line.trim() != header {
                return Err(err(n, "header", format!("expected '{header}', got '{line}'")));
            }
            seen_header = true;
            continue;
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        if toks.len() != names.len() {
            return Err(err(n, "line", format!("expected {} columns, found {}", names.len(), toks.len())));
        }
        let id = toks[1].parse::<K>().map_err(|_| err(n, key, format!("expected {what}, got '{}'", toks[1])))?;
        let mut v = vec![0.0; names.len()];
        for (c, tok) in toks.iter().enumerate() {
            if c == 1 {
                continue;
            }
            v[c] = tok
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(n, names[c], format!("expected a finite number, got '{tok}'")))?;
        }
        rows.push((id, v));
    }
    if !seen_header {
        return Err(err(1, "header", format!("missing '{header}' (an empty or foreign file)")));
    }
    Ok(rows)
}

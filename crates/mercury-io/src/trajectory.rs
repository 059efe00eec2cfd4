//! Trajectory files for VMD and OVITO, and the sink that writes them (and the binary file)
//! during a run.
//!
//! - `NAME.xyz`, extended XYZ (OVITO, ASE; VMD reads the plain XYZ part): per record a line
//!   with the number of particles, a comment line
//!   `Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="x0 y0 z0" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:id:I:1:type:I:1:fixed:I:1 Time=T pbc="T T F"`,
//!   then one line per particle `X x y z vx vy vz r id species fixed` (`X`: a dummy element,
//!   `type` the species index).
//! - `NAME.dump`, LAMMPS text dump (VMD's `lammpstrj`, OVITO, ASE's `lammps-dump-text`):
//!   `ITEM: TIMESTEP`, `ITEM: NUMBER OF ATOMS`, `ITEM: BOX BOUNDS xx yy zz` (`pp` periodic,
//!   `ff` fixed), `ITEM: ATOMS id type x y z vx vy vz radius mass` with `type` the species
//!   index + 1 (LAMMPS types start at 1).
//!
//! Numbers are exact round-trip decimals. A 2D scene is written in the plane z = 0 with a
//! box of thickness 1 about it (the readers need a volume).

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mercury_cg::Snapshot;
use mercury_core::{BoxError, Output, OutputEvent, Simulation};

use crate::IoError;
use crate::binary::{file_header, write_record};
use crate::num::fmt_exact;
use crate::output::{FileKind, FileSpec, open_resumable};

/// A format of per-record particle files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryFormat {
    /// mercury's binary file (`.mbin`, particles and contacts; see [`crate::binary`]).
    Binary,
    /// Extended XYZ (`.xyz`).
    ExtXyz,
    /// LAMMPS text dump (`.dump`).
    LammpsDump,
}

impl TrajectoryFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Binary => "mbin",
            Self::ExtXyz => "xyz",
            Self::LammpsDump => "dump",
        }
    }

    /// The format of a file extension ([`Self::extension`]).
    pub fn from_extension(ext: &str) -> Option<Self> {
        [Self::Binary, Self::ExtXyz, Self::LammpsDump].into_iter().find(|f| f.extension() == ext)
    }
}

fn box_of(s: &Snapshot) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = (s.domain_min.to_array(), s.domain_max.to_array());
    for a in 0..3 {
        if hi[a] <= lo[a] {
            let m = 0.5 * (lo[a] + hi[a]);
            lo[a] = m - 0.5;
            hi[a] = m + 0.5;
        }
    }
    (lo, hi)
}

/// Appends one extended-XYZ record.
pub fn write_xyz_record(out: &mut String, s: &Snapshot) {
    let (lo, hi) = box_of(s);
    let e = fmt_exact;
    let pbc: Vec<&str> = s.periodic.iter().map(|&p| if p { "T" } else { "F" }).collect();
    let _ = writeln!(out, "{}", s.particles.len());
    let _ = writeln!(
        out,
        "Lattice=\"{} 0 0 0 {} 0 0 0 {}\" Origin=\"{} {} {}\" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:id:I:1:type:I:1:fixed:I:1 Time={} pbc=\"{}\"",
        e(hi[0] - lo[0]),
        e(hi[1] - lo[1]),
        e(hi[2] - lo[2]),
        e(lo[0]),
        e(lo[1]),
        e(lo[2]),
        e(s.time),
        pbc.join(" ")
    );
    for p in &s.particles {
        let (x, v) = (p.position, p.velocity);
        let _ = writeln!(
            out,
            "X {} {} {} {} {} {} {} {} {} {}",
            e(x.x),
            e(x.y),
            e(x.z),
            e(v.x),
            e(v.y),
            e(v.z),
            e(p.radius),
            p.id,
            p.species,
            u8::from(p.fixed)
        );
    }
}

/// Appends one LAMMPS dump record.
pub fn write_dump_record(out: &mut String, s: &Snapshot) {
    let (lo, hi) = box_of(s);
    let e = fmt_exact;
    let _ = writeln!(out, "ITEM: TIMESTEP\n{}", s.step);
    let _ = writeln!(out, "ITEM: NUMBER OF ATOMS\n{}", s.particles.len());
    let b: Vec<&str> = s.periodic.iter().map(|&p| if p { "pp" } else { "ff" }).collect();
    let _ = writeln!(out, "ITEM: BOX BOUNDS {}", b.join(" "));
    for a in 0..3 {
        let _ = writeln!(out, "{} {}", e(lo[a]), e(hi[a]));
    }
    let _ = writeln!(out, "ITEM: ATOMS id type x y z vx vy vz radius mass");
    for p in &s.particles {
        let (x, v) = (p.position, p.velocity);
        let _ = writeln!(
            out,
            "{} {} {} {} {} {} {} {} {} {}",
            p.id,
            p.species + 1,
            e(x.x),
            e(x.y),
            e(x.z),
            e(v.x),
            e(v.y),
            e(v.z),
            e(p.radius),
            e(p.mass)
        );
    }
}

/// Writes snapshots in `format` to `path` (replacing it, atomically).
pub fn write_snapshots(path: &Path, format: TrajectoryFormat, snapshots: &[Snapshot]) -> Result<(), IoError> {
    let bytes = match format {
        TrajectoryFormat::Binary => {
            let mut b = file_header().to_vec();
            snapshots.iter().for_each(|s| write_record(&mut b, s));
            b
        }
        TrajectoryFormat::ExtXyz | TrajectoryFormat::LammpsDump => {
            let mut t = String::new();
            for s in snapshots {
                if format == TrajectoryFormat::ExtXyz {
                    write_xyz_record(&mut t, s);
                } else {
                    write_dump_record(&mut t, s);
                }
            }
            t.into_bytes()
        }
    };
    crate::write_atomic(path, &bytes)
}

/// An [`Output`] sink appending `NAME.mbin`, `NAME.xyz` or `NAME.dump` records at its own
/// interval (the `.data` file's when chosen with `--files`). Each record is one buffer,
/// written whole; a run continued from a restart appends.
///
/// Given to a [`crate::FileOutput`] ([`crate::FileOutput::with_trajectories`]), the file is
/// written with `.data` and its length goes into the restart's `fileLengths`, so a resumed run
/// cuts it back to the restart point as it does `.data`: the length recorded is the file's
/// before the record of the restart's own step, which the resumed run writes again (its
/// first step is that step), so a killed-and-resumed run's file equals an uninterrupted run's.
pub struct TrajectoryOutput {
    path: PathBuf,
    format: TrajectoryFormat,
    spec: FileSpec,
    writer: Option<BufWriter<File>>,
    bytes: Vec<u8>,
    text: String,
    /// Length of the file including what is buffered (once opened).
    len: u64,
    /// Length before the record of step `spec.last_saved`.
    len_before_last: u64,
    /// For a resumed run: the file's length at the restart point (the file is cut back to it).
    resume_len: Option<u64>,
}

impl TrajectoryOutput {
    /// Output to `dir/NAME.EXT`.
    pub fn new(dir: &Path, name: &str, format: TrajectoryFormat, spec: FileSpec) -> Self {
        Self {
            path: dir.join(format!("{name}.{}", format.extension())),
            format,
            spec,
            writer: None,
            bytes: Vec::new(),
            text: String::new(),
            len: 0,
            len_before_last: 0,
            resume_len: None,
        }
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file's format.
    pub fn format(&self) -> TrajectoryFormat {
        self.format
    }

    /// For a run continued from a restart file: the file's length at the restart point. A
    /// longer file is cut back to it when first opened; a shorter, non-empty one is an error
    /// ([`IoError::Resume`]), reported here, before the run.
    pub(crate) fn set_resume_len(&mut self, len: u64) -> Result<(), IoError> {
        self.resume_len = Some(len);
        let found = std::fs::metadata(&self.path).map(|m| m.len()).unwrap_or(0);
        if self.spec.kind == FileKind::OneFile && found > 0 && found < len {
            return Err(IoError::Resume { path: self.path.clone(), found, expected: len });
        }
        Ok(())
    }

    /// Opens the file (truncating, or appending for a restarted run; a resumed run's file cut
    /// back to the restart point) on first use.
    pub(crate) fn open(&mut self, append: bool) -> Result<(), IoError> {
        if self.writer.is_some() || self.spec.kind != FileKind::OneFile {
            return Ok(());
        }
        let (file, mut len) = open_resumable(&self.path, append, self.resume_len)?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        if len == 0 && self.format == TrajectoryFormat::Binary {
            let header = file_header();
            w.write_all(&header).map_err(|e| IoError::os("cannot write", &self.path, e))?;
            len = header.len() as u64;
        }
        self.len = len;
        self.len_before_last = len;
        self.writer = Some(w);
        Ok(())
    }

    /// Flushes what is buffered.
    pub(crate) fn flush(&mut self) -> Result<(), IoError> {
        if let Some(w) = self.writer.as_mut() {
            w.flush().map_err(|e| IoError::os("cannot write", &self.path, e))?;
        }
        Ok(())
    }

    /// The length a restart file written at step `step` records: the file without the record
    /// of that step (a resumed run starts at `step` and writes it again).
    pub(crate) fn restart_len(&self, step: u64) -> u64 {
        if self.spec.last_saved == Some(step) { self.len_before_last } else { self.len }
    }

    /// Writes the record of the current state if one is due (at the interval, and at the end).
    pub(crate) fn write_due(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), IoError> {
        let n = sim.steps();
        if self.spec.kind == FileKind::OneFile && self.spec.due(n, event) {
            self.save(sim)?;
            self.spec.last_saved = Some(n);
        }
        if event == OutputEvent::Final {
            self.flush()?;
        }
        Ok(())
    }

    fn save(&mut self, sim: &Simulation) -> Result<(), IoError> {
        self.open(sim.is_restarted())?;
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| IoError::os("cannot write", &self.path, std::io::Error::other("not open")))?;
        let record: &[u8] = match self.format {
            TrajectoryFormat::Binary => {
                self.bytes.clear();
                write_record(&mut self.bytes, &Snapshot::from_simulation(sim));
                &self.bytes
            }
            f => {
                self.text.clear();
                let s = Snapshot::particles_of(sim);
                if f == TrajectoryFormat::ExtXyz {
                    write_xyz_record(&mut self.text, &s);
                } else {
                    write_dump_record(&mut self.text, &s);
                }
                self.text.as_bytes()
            }
        };
        w.write_all(record).map_err(|e| IoError::os("cannot write", &self.path, e))?;
        self.len_before_last = self.len;
        self.len += record.len() as u64;
        Ok(())
    }
}

impl Output for TrajectoryOutput {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        self.write_due(sim, event).map_err(|e| Box::new(e) as BoxError)
    }
}

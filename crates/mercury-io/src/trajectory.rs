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
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mercury_cg::Snapshot;
use mercury_core::{BoxError, Output, OutputEvent, Simulation};

use crate::IoError;
use crate::binary::{file_header, write_record};
use crate::num::fmt_exact;
use crate::output::{FileKind, FileSpec};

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
pub struct TrajectoryOutput {
    path: PathBuf,
    format: TrajectoryFormat,
    spec: FileSpec,
    writer: Option<BufWriter<File>>,
    bytes: Vec<u8>,
    text: String,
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
        }
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn save(&mut self, sim: &Simulation) -> Result<(), IoError> {
        if self.writer.is_none() {
            let append = sim.is_restarted();
            let file = OpenOptions::new()
                .create(true)
                .write(true)
                .append(append)
                .truncate(!append)
                .open(&self.path)
                .map_err(|e| IoError::os("cannot open for writing", &self.path, e))?;
            let empty = file.metadata().map(|m| m.len() == 0).unwrap_or(true);
            let mut w = BufWriter::with_capacity(1 << 16, file);
            if empty && self.format == TrajectoryFormat::Binary {
                w.write_all(&file_header()).map_err(|e| IoError::os("cannot write", &self.path, e))?;
            }
            self.writer = Some(w);
        }
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| IoError::os("cannot write", &self.path, std::io::Error::other("not open")))?;
        match self.format {
            TrajectoryFormat::Binary => {
                self.bytes.clear();
                write_record(&mut self.bytes, &Snapshot::from_simulation(sim));
                w.write_all(&self.bytes)
            }
            f => {
                self.text.clear();
                let s = Snapshot::particles_of(sim);
                if f == TrajectoryFormat::ExtXyz {
                    write_xyz_record(&mut self.text, &s);
                } else {
                    write_dump_record(&mut self.text, &s);
                }
                w.write_all(self.text.as_bytes())
            }
        }
        .map_err(|e| IoError::os("cannot write", &self.path, e))
    }
}

impl Output for TrajectoryOutput {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        let n = sim.steps();
        if self.spec.kind == FileKind::OneFile && self.spec.due(n, event) {
            self.save(sim)?;
            self.spec.last_saved = Some(n);
        }
        if event == OutputEvent::Final
            && let Some(w) = self.writer.as_mut()
        {
            w.flush().map_err(|e| IoError::os("cannot write", &self.path, e))?;
        }
        Ok(())
    }
}

//! Files of coarse-grained fields (`mercury-cg`): MercuryCG's `.stat` text layout, ParaView
//! image data (`.vti` + `.pvd`), and the in-run sink that coarse-grains a running
//! simulation without writing particle files.
//!
//! **`NAME.stat`** (MercuryCG's layout): a first line
//! `CG<COORDS> min X Y Z max X Y Z timeMin T n NX NY NZ width W KERNEL cutoff C timeMax T samples S`
//! (MercuryCG's keys in its order, mercury's `timeMax` and `samples` appended), a second line
//! naming the columns as MercuryCG does (`time z 3:VolumeFraction 4:Density 5-7:Momentum
//! ...`: 1-based column numbers, a range for a vector or tensor), then one line per point:
//! the time, the coordinates of the resolved axes, then the values. The columns after the
//! coordinates are MercuryCG's `StandardFields` (`VolumeFraction`, `Density`, `Momentum` 3,
//! `MomentumFlux` 6, `ContactStress` 9, `InteractionForce` 3, `ParticleSize` 6; symmetric
//! tensors as `xx xy xz yy yz zz`, full ones row by row), then mercury's `Fabric` 6,
//! `Velocity` 3, `KineticStress` 6, `Stress` 9 and `Temperature`. Per-record output writes
//! one block of lines per snapshot (the header once); a time average one block, its time
//! that of the last snapshot. Numbers carry 10 significant digits.
//!
//! **`NAME.vti`** (one per block, `NAME_K.vti`, listed in `NAME.pvd`): VTK image data with a
//! point at every grid point (an averaged axis has one point), base64 binary `Float64`
//! point arrays named as the columns; tensors as 9 components.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use mercury_cg::{COLUMNS, CgFields, CgSettings, Coarse, Snapshot};
use mercury_core::{BoxError, Output, OutputEvent, Simulation};

use crate::num::{fmt_exact, fmt_g};
use crate::output::FileSpec;
use crate::vtk::{PvdEntry, base64_encode, pvd_text};
use crate::{IoError, read_text, write_atomic};

const AXES: [&str; 3] = ["x", "y", "z"];

/// The two header lines of a `.stat` file.
pub fn stat_header(f: &CgFields) -> String {
    let i = &f.info;
    let g = &i.grid;
    let e = |x: f64| fmt_g(x, 10);
    let mut s = format!(
        "CG<{}> min {} {} {} max {} {} {} timeMin {} n {} {} {} width {} {} cutoff {} timeMax {} samples {}\n",
        g.coordinates_name(),
        e(g.min.x),
        e(g.min.y),
        e(g.min.z),
        e(g.max.x),
        e(g.max.y),
        e(g.max.z),
        e(f.time_min),
        g.n[0],
        g.n[1],
        g.n[2],
        e(i.width),
        i.kernel.name(),
        e(i.cutoff),
        e(f.time_max),
        f.samples
    );
    s.push_str("time");
    let resolved = g.resolved();
    for &a in &resolved {
        s.push(' ');
        s.push_str(AXES[a]);
    }
    let mut col = 2 + resolved.len();
    for c in COLUMNS {
        if c.components == 1 {
            let _ = write!(s, " {col}:{}", c.name);
        } else {
            let _ = write!(s, " {col}-{}:{}", col + c.components - 1, c.name);
        }
        col += c.components;
    }
    s.push('\n');
    s
}

/// Appends one block of `.stat` lines (one per point): time, resolved coordinates, values.
pub fn write_stat_block(out: &mut String, f: &CgFields) {
    let resolved = f.info.grid.resolved();
    let t = fmt_g(f.time_max, 10);
    for k in 0..f.len() {
        out.push_str(&t);
        let p = f.point(k);
        for &a in &resolved {
            out.push(' ');
            out.push_str(&fmt_g(p[a], 10));
        }
        for v in f.values(k) {
            out.push(' ');
            out.push_str(&fmt_g(v, 10));
        }
        out.push('\n');
    }
}

/// The content of a `.stat` file.
#[derive(Debug, Clone, PartialEq)]
pub struct StatFile {
    /// The first line.
    pub header: String,
    /// One name per column: `time`, the coordinates, then each component (`Density`,
    /// `MomentumX`, `ContactStressXZ`, ...).
    pub names: Vec<String>,
    /// The rows.
    pub rows: Vec<Vec<f64>>,
}

impl StatFile {
    /// The index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

fn component_suffixes(n: usize) -> Vec<String> {
    let v: &[&str] = match n {
        3 => &["X", "Y", "Z"],
        6 => &["XX", "XY", "XZ", "YY", "YZ", "ZZ"],
        9 => &["XX", "XY", "XZ", "YX", "YY", "YZ", "ZX", "ZY", "ZZ"],
        _ => &[],
    };
    if v.is_empty() { (0..n).map(|k| k.to_string()).collect() } else { v.iter().map(|s| s.to_string()).collect() }
}

/// Parses `.stat` text written by [`stat_header`] and [`write_stat_block`] (or MercuryCG).
pub fn parse_stat(path: &Path, text: &str) -> Result<StatFile, IoError> {
    let err = |line: usize, field: &str, m: String| IoError::Format {
        path: path.to_path_buf(),
        line,
        field: field.into(),
        message: m,
    };
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| err(1, "header", "empty file".into()))?;
    if !header.starts_with("CG<") {
        return Err(err(1, "header", format!("expected a line starting with 'CG<', found '{header}'")));
    }
    let (n2, names_line) = lines.next().ok_or_else(|| err(2, "column names", "missing second line".into()))?;
    let mut names = Vec::new();
    for tok in names_line.split_whitespace() {
        match tok.split_once(':') {
            None => names.push(tok.to_string()),
            Some((range, name)) => {
                let (a, b) = match range.split_once('-') {
                    Some((a, b)) => (a.parse::<usize>(), b.parse::<usize>()),
                    None => (range.parse::<usize>(), range.parse::<usize>()),
                };
                let (Ok(a), Ok(b)) = (a, b) else {
                    return Err(err(n2 + 1, "column names", format!("cannot read the column range '{range}'")));
                };
                if b < a || a != names.len() + 1 {
                    return Err(err(
                        n2 + 1,
                        "column names",
                        format!("'{tok}' does not continue at column {}", names.len() + 1),
                    ));
                }
                let n = b - a + 1;
                if n == 1 {
                    names.push(name.to_string());
                } else if name == "ParticleSize" {
                    (0..n).for_each(|m| names.push(format!("ParticleSize{m}")));
                } else {
                    component_suffixes(n).iter().for_each(|s| names.push(format!("{name}{s}")));
                }
            }
        }
    }
    let mut rows = Vec::new();
    for (k, l) in lines {
        let row: Result<Vec<f64>, _> = l.split_whitespace().map(str::parse::<f64>).collect();
        let row = row.map_err(|_| err(k + 1, "values", "expected numbers".into()))?;
        if row.len() != names.len() {
            return Err(err(k + 1, "values", format!("expected {} columns, found {}", names.len(), row.len())));
        }
        rows.push(row);
    }
    Ok(StatFile { header: header.to_string(), names, rows })
}

/// Reads a `.stat` file.
pub fn read_stat(path: &Path) -> Result<StatFile, IoError> {
    parse_stat(path, &read_text(path)?)
}

/// The text of one `.vti` file of `f`.
pub fn vti_text(f: &CgFields) -> String {
    let g = &f.info.grid;
    let mut origin = [0.0; 3];
    let mut spacing = [1.0; 3];
    let mut ext = [0usize; 3];
    for a in 0..3 {
        if g.averaged[a] {
            origin[a] = 0.5 * (g.min[a] + g.max[a]);
        } else {
            spacing[a] = g.spacing(a);
            origin[a] = g.min[a] + 0.5 * spacing[a];
            ext[a] = g.n[a] - 1;
        }
    }
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    let _ = writeln!(
        s,
        "  <ImageData WholeExtent=\"0 {} 0 {} 0 {}\" Origin=\"{} {} {}\" Spacing=\"{} {} {}\">",
        ext[0],
        ext[1],
        ext[2],
        fmt_exact(origin[0]),
        fmt_exact(origin[1]),
        fmt_exact(origin[2]),
        fmt_exact(spacing[0]),
        fmt_exact(spacing[1]),
        fmt_exact(spacing[2])
    );
    let _ = writeln!(
        s,
        "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>\n    </FieldData>",
        fmt_exact(f.time_max)
    );
    let _ = writeln!(s, "    <Piece Extent=\"0 {} 0 {} 0 {}\">", ext[0], ext[1], ext[2]);
    s.push_str("      <PointData Scalars=\"Density\" Vectors=\"Velocity\">\n");
    // VTK's point order: x fastest.
    let mut order = Vec::with_capacity(f.len());
    for iz in 0..g.n[2] {
        for iy in 0..g.n[1] {
            for ix in 0..g.n[0] {
                order.push(g.index([ix, iy, iz]));
            }
        }
    }
    let values: Vec<Vec<f64>> = order.iter().map(|&k| f.values(k)).collect();
    let mut col = 0;
    let mut bytes = Vec::new();
    for c in COLUMNS {
        let n = c.components;
        bytes.clear();
        bytes.extend_from_slice(&[0u8; 8]);
        let full = n == 6 && c.name != "ParticleSize";
        for v in &values {
            let x = &v[col..col + n];
            if full {
                // Symmetric xx xy xz yy yz zz as a full 3x3 tensor.
                for y in [x[0], x[1], x[2], x[1], x[3], x[4], x[2], x[4], x[5]] {
                    bytes.extend_from_slice(&y.to_le_bytes());
                }
            } else {
                x.iter().for_each(|y| bytes.extend_from_slice(&y.to_le_bytes()));
            }
        }
        let len = (bytes.len() - 8) as u64;
        bytes[..8].copy_from_slice(&len.to_le_bytes());
        let comps = if full { 9 } else { n };
        let _ = write!(
            s,
            "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{comps}\" format=\"binary\">",
            c.name
        );
        base64_encode(&bytes, &mut s);
        s.push_str("</DataArray>\n");
        col += n;
    }
    s.push_str("      </PointData>\n    </Piece>\n  </ImageData>\n</VTKFile>\n");
    s
}

/// Writes blocks of fields as `NAME.stat` and, with `vtk`, `NAME_K.vti` + `NAME.pvd`, into
/// `dir` (each file atomically). Returns the files written.
pub fn write_cg_files(dir: &Path, name: &str, blocks: &[CgFields], vtk: bool) -> Result<Vec<PathBuf>, IoError> {
    std::fs::create_dir_all(dir).map_err(|e| IoError::os("cannot create output folder", dir, e))?;
    let mut written = Vec::new();
    let mut text = String::new();
    if let Some(first) = blocks.first() {
        text.push_str(&stat_header(first));
    }
    for b in blocks {
        write_stat_block(&mut text, b);
    }
    let stat = dir.join(format!("{name}.stat"));
    write_atomic(&stat, text.as_bytes())?;
    written.push(stat);
    if vtk {
        let mut entries = Vec::new();
        for (k, b) in blocks.iter().enumerate() {
            let file = format!("{name}_{k}.vti");
            let path = dir.join(&file);
            write_atomic(&path, vti_text(b).as_bytes())?;
            entries.push(PvdEntry { time: b.time_max, file });
        }
        let pvd = dir.join(format!("{name}.pvd"));
        write_atomic(&pvd, pvd_text(&entries).as_bytes())?;
        written.push(pvd);
    }
    Ok(written)
}

/// Coarse-grains a running simulation at its own interval, without writing particle files:
/// each save adds the current state (particles and the contacts of the last force
/// computation) to a time average; at the end of the run it writes `NAME.stat` (and with
/// `vtk`, `NAME_0.vti` + `NAME.pvd`). With `from`, states before that time are skipped.
pub struct CgOutput {
    dir: PathBuf,
    name: String,
    spec: FileSpec,
    acc: Coarse,
    from: f64,
    vtk: bool,
}

impl CgOutput {
    /// A sink writing `dir/NAME.stat`.
    pub fn new(
        dir: &Path,
        name: &str,
        settings: CgSettings,
        spec: FileSpec,
        from: f64,
        vtk: bool,
    ) -> Result<Self, BoxError> {
        Ok(Self { dir: dir.to_path_buf(), name: name.to_string(), spec, acc: Coarse::new(settings)?, from, vtk })
    }

    /// The accumulator (fields so far).
    pub fn fields(&self) -> CgFields {
        self.acc.fields()
    }
}

impl Output for CgOutput {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        let n = sim.steps();
        if self.spec.due(n, event) && sim.time() >= self.from {
            self.acc.add(&Snapshot::from_simulation(sim))?;
            self.spec.last_saved = Some(n);
        }
        if event == OutputEvent::Final && self.acc.samples() > 0 {
            write_cg_files(&self.dir, &self.name, &[self.acc.fields()], self.vtk)?;
        }
        Ok(())
    }
}

//! The file output sink: writes `NAME.data`, `NAME.fstat`, `NAME.ene` and `NAME.restart`,
//! each at its own interval.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mercury_core::{BoxError, Output, OutputEvent, Simulation};

use crate::IoError;
use crate::formats::{write_data_record, write_ene_header, write_ene_record, write_fstat_record};
use crate::restart::{FileLengths, RestartExtras, write_restart_with};
use crate::trajectory::{TrajectoryFormat, TrajectoryOutput};

/// Whether a file is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// Not written.
    NoFile,
    /// One file, a record appended at every save (the restart file is overwritten instead).
    OneFile,
}

impl FileKind {
    /// MercuryDPM's name (`NO_FILE`, `ONE_FILE`).
    pub fn name(self) -> &'static str {
        match self {
            Self::NoFile => "NO_FILE",
            Self::OneFile => "ONE_FILE",
        }
    }

    /// Parses [`FileKind::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "NO_FILE" => Some(Self::NoFile),
            "ONE_FILE" => Some(Self::OneFile),
            _ => None,
        }
    }
}

/// When one file is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FileSpec {
    /// Written or not.
    pub kind: FileKind,
    /// A record is written at the start of every step whose number is a multiple of this
    /// (MercuryDPM's `saveCount`), and once at the end.
    pub save_count: u64,
    /// Step of the last record written (a step is never written twice, also across a
    /// restart).
    pub last_saved: Option<u64>,
    /// Records written so far (MercuryDPM's `counter`; for the restart file, the restart
    /// points written on schedule).
    pub counter: u64,
}

impl FileSpec {
    /// Written every `save_count` steps.
    pub fn every(save_count: u64) -> Self {
        Self { kind: FileKind::OneFile, save_count: save_count.max(1), last_saved: None, counter: 0 }
    }

    /// Not written.
    pub fn none() -> Self {
        Self { kind: FileKind::NoFile, save_count: 1, last_saved: None, counter: 0 }
    }

    fn record(&mut self, nsteps: u64) {
        self.last_saved = Some(nsteps);
        self.counter += 1;
    }

    pub(crate) fn due(&self, nsteps: u64, event: OutputEvent) -> bool {
        self.kind == FileKind::OneFile
            && self.last_saved != Some(nsteps)
            && (event == OutputEvent::Final || nsteps.is_multiple_of(self.save_count))
    }
}

/// Save settings of the four files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputSettings {
    /// `NAME.data`.
    pub data: FileSpec,
    /// `NAME.fstat`.
    pub fstat: FileSpec,
    /// `NAME.ene`.
    pub ene: FileSpec,
    /// `NAME.restart`.
    pub restart: FileSpec,
}

impl Default for OutputSettings {
    /// All four files every 500 steps.
    fn default() -> Self {
        Self::every(500)
    }
}

impl OutputSettings {
    /// All four files every `n` steps.
    pub fn every(n: u64) -> Self {
        Self {
            data: FileSpec::every(n),
            fstat: FileSpec::every(n),
            ene: FileSpec::every(n),
            restart: FileSpec::every(n),
        }
    }

    /// Nothing written.
    pub fn none() -> Self {
        Self { data: FileSpec::none(), fstat: FileSpec::none(), ene: FileSpec::none(), restart: FileSpec::none() }
    }

    /// The extensions of the files written, in the order `data`, `fstat`, `ene`, `restart`.
    pub fn written(&self) -> Vec<&'static str> {
        self.named().into_iter().filter(|(_, f)| f.kind == FileKind::OneFile).map(|(n, _)| n).collect()
    }

    /// What will be written, for the line printed when a run starts and for `mercury check`:
    /// `.data every 500 steps, .ene every 500 steps, ...` (with `vtk`: ParaView files at the
    /// `.data` interval), or `no files`.
    pub fn describe(&self, vtk: bool) -> String {
        let mut parts: Vec<String> = self
            .named()
            .into_iter()
            .filter(|(_, f)| f.kind == FileKind::OneFile)
            .map(|(n, f)| format!(".{n} every {} steps", f.save_count))
            .collect();
        if vtk {
            parts.push(format!(".vtu/.pvd every {} steps", self.data.save_count));
        }
        if parts.is_empty() { "no files".into() } else { parts.join(", ") }
    }

    /// Whether `.fstat` records are written at the `.data` records' steps: both files on,
    /// the same interval. MercuryCG's `fstatistics` pairs the two files' records by their order,
    /// so [`FileOutput`] writes an `.fstat` record with every `.data` record ([`Self::aligned`]).
    pub fn fstat_matches_data(&self) -> bool {
        self.data.kind != FileKind::OneFile
            || self.fstat.kind != FileKind::OneFile
            || self.fstat.save_count == self.data.save_count
    }

    /// These settings with `.fstat` written at `.data`'s interval when both are on (a
    /// different `.fstat` interval would pair MercuryDPM's `fstatistics` forces with positions
    /// of other times).
    pub fn aligned(mut self) -> Self {
        if self.data.kind == FileKind::OneFile && self.fstat.kind == FileKind::OneFile {
            self.fstat.save_count = self.data.save_count;
        }
        self
    }

    fn named(&self) -> [(&'static str, &FileSpec); 4] {
        [("data", &self.data), ("fstat", &self.fstat), ("ene", &self.ene), ("restart", &self.restart)]
    }
}

struct Appender {
    path: PathBuf,
    writer: Option<BufWriter<File>>,
    /// Length of the file including what is buffered.
    len: u64,
    /// For a resumed run: the file's length at the restart point (the file is cut back to it).
    resume_len: Option<u64>,
}

impl Appender {
    fn new(path: PathBuf) -> Self {
        Self { path, writer: None, len: 0, resume_len: None }
    }

    /// Opens (truncating, or appending for a restarted run) on first use. A resumed run's file
    /// is cut back to its length at the restart point ([`open_resumable`]).
    fn open(&mut self, append: bool) -> Result<(), IoError> {
        if self.writer.is_some() {
            return Ok(());
        }
        let (file, len) = open_resumable(&self.path, append, self.resume_len)?;
        self.len = len;
        self.writer = Some(BufWriter::with_capacity(1 << 16, file));
        Ok(())
    }

    fn write(&mut self, text: &str) -> Result<(), IoError> {
        let Some(w) = self.writer.as_mut() else {
            return Err(IoError::os("cannot write", &self.path, std::io::Error::other("file not open")));
        };
        w.write_all(text.as_bytes()).map_err(|e| IoError::os("cannot write", &self.path, e))?;
        self.len += text.len() as u64;
        Ok(())
    }

    fn flush(&mut self) -> Result<(), IoError> {
        if let Some(w) = self.writer.as_mut() {
            w.flush().map_err(|e| IoError::os("cannot write", &self.path, e))?;
        }
        Ok(())
    }
}

/// Writes MercuryDPM's output files into a folder. Implements the core's [`Output`] trait.
///
/// At each restart point the other files are flushed first and the restart file is written
/// to `NAME.restart.tmp` and renamed, so the restart on disk is always complete and agrees
/// with the other files up to that time.
///
/// When `.data` and `.fstat` are both written, `.fstat` is written with every `.data` record
/// (its own interval is replaced by `.data`'s, [`OutputSettings::aligned`]): MercuryCG's
/// `fstatistics` pairs the records of the two files by their order.
pub struct FileOutput {
    dir: PathBuf,
    name: String,
    settings: OutputSettings,
    data: Appender,
    fstat: Appender,
    ene: Appender,
    buf: String,
    extras: RestartExtras,
    /// Trajectory and binary files written with `.data` ([`Self::with_trajectories`]).
    trajectories: Vec<TrajectoryOutput>,
    /// The restart's lengths of other files, for trajectories given after them.
    resume_others: Option<Vec<(String, u64)>>,
}

impl std::fmt::Debug for FileOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FileOutput")
            .field("dir", &self.dir)
            .field("name", &self.name)
            .field("settings", &self.settings)
            .finish()
    }
}

impl FileOutput {
    /// Output into `dir` (created if missing) with file names `NAME.*`. Fails at once if the
    /// folder cannot be created or written. `.fstat` follows `.data`'s interval when both
    /// are on ([`OutputSettings::aligned`]).
    pub fn new(dir: impl Into<PathBuf>, name: &str, settings: OutputSettings) -> Result<Self, IoError> {
        let settings = settings.aligned();
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| IoError::os("cannot create output folder", &dir, e))?;
        let probe = dir.join(format!(".{name}.write-test"));
        std::fs::write(&probe, b"ok").map_err(|e| IoError::os("cannot write into output folder", &dir, e))?;
        let _ = std::fs::remove_file(&probe);
        let file = |ext: &str| dir.join(format!("{name}.{ext}"));
        Ok(Self {
            data: Appender::new(file("data")),
            fstat: Appender::new(file("fstat")),
            ene: Appender::new(file("ene")),
            dir,
            name: name.to_string(),
            settings,
            buf: String::new(),
            extras: RestartExtras::default(),
            trajectories: Vec::new(),
            resume_others: None,
        })
    }

    /// What restart files carry besides the state (other code's sections of the trailing
    /// block, MercuryDPM content kept from the restart a run continues: [`crate::Restart`]'s
    /// `extras`).
    pub fn with_restart_extras(mut self, extras: RestartExtras) -> Self {
        self.extras = extras;
        self
    }

    /// The extras written with every restart file; change them between restart points to
    /// update sections.
    pub fn restart_extras_mut(&mut self) -> &mut RestartExtras {
        &mut self.extras
    }

    /// Trajectory and binary files (`.xyz`, `.dump`, `.mbin`) written with the other files,
    /// each at its own interval, before a restart point's restart file, which records their
    /// lengths (`fileLengths`), so a resumed run cuts them back as it does `.data`. The file of
    /// a resumed run that the restart names no length for (not written at that point) is
    /// started anew.
    pub fn with_trajectories(mut self, trajectories: Vec<TrajectoryOutput>) -> Result<Self, IoError> {
        self.trajectories = trajectories;
        if let Some(others) = self.resume_others.clone() {
            self.resume_trajectories(&others)?;
        }
        Ok(self)
    }

    /// For a run continued from a restart file without a choice of files (`mercury resume`):
    /// the trajectory and binary files the restart's `fileLengths` names, continued at the
    /// `.data` interval (as `--files` writes them). Call after [`Self::with_resume_lengths`].
    pub fn with_resumed_trajectories(self) -> Result<Self, IoError> {
        let spec = FileSpec::every(self.settings.data.save_count);
        let trajectories = (self.resume_others.iter().flatten())
            .filter_map(|(ext, _)| TrajectoryFormat::from_extension(ext))
            .map(|f| TrajectoryOutput::new(&self.dir, &self.name, f, spec))
            .collect();
        self.with_trajectories(trajectories)
    }

    /// The trajectory and binary files written ([`Self::with_trajectories`]).
    pub fn trajectories(&self) -> &[TrajectoryOutput] {
        &self.trajectories
    }

    fn resume_trajectories(&mut self, others: &[(String, u64)]) -> Result<(), IoError> {
        for t in &mut self.trajectories {
            let ext = t.format().extension();
            let len = others.iter().find(|(e, _)| e == ext).map_or(0, |&(_, l)| l);
            t.set_resume_len(len)?;
        }
        Ok(())
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Path of `NAME.ext` in the output folder.
    pub fn path(&self, ext: &str) -> PathBuf {
        self.dir.join(format!("{}.{ext}", self.name))
    }

    /// The save settings (with the last saved steps).
    pub fn settings(&self) -> &OutputSettings {
        &self.settings
    }

    /// For a run continued from a restart file: the lengths of the `.data`, `.fstat` and
    /// `.ene` files at the restart point ([`crate::Restart::file_lengths`]). Files longer
    /// than that (records written after the restart point by a run that was then stopped)
    /// are cut back when first opened, so the continued files equal an uninterrupted run's;
    /// a shorter, non-empty file is an error ([`IoError::Resume`]), reported here, before
    /// the run.
    pub fn with_resume_lengths(mut self, lengths: Option<FileLengths>) -> Result<Self, IoError> {
        if let Some(l) = lengths {
            for (spec, f, len) in [
                (&self.settings.data, &mut self.data, l.data),
                (&self.settings.fstat, &mut self.fstat, l.fstat),
                (&self.settings.ene, &mut self.ene, l.ene),
            ] {
                f.resume_len = Some(len);
                let found = std::fs::metadata(&f.path).map(|m| m.len()).unwrap_or(0);
                if spec.kind == FileKind::OneFile && found > 0 && found < len {
                    return Err(IoError::Resume { path: f.path.clone(), found, expected: len });
                }
            }
            self.resume_trajectories(&l.others)?;
            self.resume_others = Some(l.others);
        }
        Ok(self)
    }

    /// Flushes the `.data`, `.fstat` and `.ene` files and the trajectories.
    pub fn flush_all(&mut self) -> Result<(), IoError> {
        self.data.flush()?;
        self.fstat.flush()?;
        for t in &mut self.trajectories {
            t.flush()?;
        }
        self.ene.flush()
    }

    /// Opens the files that are written, flushes them and returns their lengths (a
    /// trajectory's without the record of step `step`, [`TrajectoryOutput`]).
    fn flushed_lengths(&mut self, append: bool, step: u64) -> Result<FileLengths, IoError> {
        for (spec, f) in [
            (&self.settings.data, &mut self.data),
            (&self.settings.fstat, &mut self.fstat),
            (&self.settings.ene, &mut self.ene),
        ] {
            if spec.kind == FileKind::OneFile {
                f.open(append)?;
            }
            f.flush()?;
        }
        let mut others = Vec::with_capacity(self.trajectories.len());
        for t in &mut self.trajectories {
            t.open(append)?;
            t.flush()?;
            others.push((t.format().extension().to_string(), t.restart_len(step)));
        }
        Ok(FileLengths { data: self.data.len, fstat: self.fstat.len, ene: self.ene.len, others })
    }

    /// Writes the restart file now, atomically, after flushing the other files (whose lengths
    /// it records).
    pub fn write_restart_now(&mut self, sim: &Simulation) -> Result<(), IoError> {
        let lengths = self.flushed_lengths(sim.is_restarted(), sim.steps())?;
        let text = write_restart_with(sim, &self.settings, Some(lengths), &self.extras);
        let path = self.path("restart");
        write_atomic(&path, text.as_bytes())
    }

    /// Writes the restart file of the current state only if it reads back as a valid
    /// simulation (finite numbers, particles inside the domain, ...): after a fault, a state
    /// that would not read back is not written, and the last restart on disk, the last good
    /// state, stays. Returns the reason when the state was not written. The other files are
    /// flushed either way.
    pub fn write_restart_if_valid(&mut self, sim: &Simulation) -> Result<Result<(), IoError>, IoError> {
        let lengths = self.flushed_lengths(sim.is_restarted(), sim.steps())?;
        let text = write_restart_with(sim, &self.settings, Some(lengths), &self.extras);
        let path = self.path("restart");
        if let Err(e) = crate::restart::parse_restart(&path, &text) {
            return Ok(Err(e));
        }
        write_atomic(&path, text.as_bytes()).map(Ok)
    }

    fn write_all(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), IoError> {
        let n = sim.steps();
        let append = sim.is_restarted();
        if self.settings.fstat.due(n, event) {
            self.fstat.open(append)?;
            self.buf.clear();
            write_fstat_record(&mut self.buf, sim);
            self.fstat.write(&self.buf)?;
            self.settings.fstat.record(n);
        }
        if self.settings.ene.due(n, event) {
            self.ene.open(append)?;
            self.buf.clear();
            if self.ene.len == 0 {
                write_ene_header(&mut self.buf);
            }
            write_ene_record(&mut self.buf, sim);
            self.ene.write(&self.buf)?;
            self.settings.ene.record(n);
        }
        if self.settings.data.due(n, event) {
            self.data.open(append)?;
            self.buf.clear();
            write_data_record(&mut self.buf, sim);
            self.data.write(&self.buf)?;
            self.settings.data.record(n);
        }
        for t in &mut self.trajectories {
            t.write_due(sim, event)?;
        }
        if self.settings.restart.due(n, event) {
            self.settings.restart.record(n);
            self.write_restart_now(sim)?;
        }
        if event == OutputEvent::Final {
            self.data.flush()?;
            self.fstat.flush()?;
            self.ene.flush()?;
        }
        Ok(())
    }
}

impl Output for FileOutput {
    fn write(&mut self, sim: &Simulation, event: OutputEvent) -> Result<(), BoxError> {
        self.write_all(sim, event).map_err(|e| Box::new(e) as BoxError)
    }
    fn wants_hook_state(&self, sim: &Simulation, event: OutputEvent) -> bool {
        self.settings.restart.due(sim.steps(), event)
    }
}

/// Writes `bytes` to `path` via a temporary file in the same folder that then takes the old
/// file's place in one atomic step, so `path` is either the old complete file or the new
/// complete file, never a partial one (if the process dies; the data is not forced to disk
/// against power loss). See `replace_with` for the step.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let written = File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        // No fsync: the rename makes a crash of the process harmless, and an fsync per
        // restart point (every 500 steps in the seed's scenes) would dominate small runs.
        // Closing reports late write errors (a full NFS or FUSE disk) through flush.
        f.flush()
    });
    if let Err(e) = written {
        // Never leave a half-written temporary file behind (disk full, say).
        let _ = std::fs::remove_file(&tmp);
        return Err(IoError::os("cannot write", &tmp, e));
    }
    replace_with(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        IoError::os("cannot rename temporary file onto", path, e)
    })
}

/// Puts the complete file `tmp` in the place of `path`, atomically (a process that dies at
/// any point leaves `path` either old or new). On Linux the two names are exchanged
/// (`renameat2(RENAME_EXCHANGE)`) and the old file, now at `tmp`, is removed: a plain
/// rename over an existing file makes ext4 (`auto_da_alloc`) write the new file's data out
/// before the rename returns (0.7-1.7 ms per call here against 0.08 ms for the exchange:
/// most of the wall time of a small scene writing a restart every 500 steps). The ordering
/// against power loss that this write-out gave on ext4 was never promised
/// ([`write_atomic`]). Where the exchange is not available (another OS, a file system
/// without it, no old file) this is a plain rename.
pub(crate) fn replace_with(tmp: &Path, path: &Path) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{CWD, RenameFlags, renameat_with};
        // Only over a regular file: exchanging with a directory would move it to `tmp`
        // where a rename fails, and a symbolic link is replaced itself either way.
        let over_file = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file());
        if over_file && renameat_with(CWD, tmp, CWD, path, RenameFlags::EXCHANGE).is_ok() {
            // `path` is the new file; `tmp` holds the old one. Left behind if this fails
            // (a complete earlier file, harmless, replaced by the next write).
            let _ = std::fs::remove_file(tmp);
            return Ok(());
        }
    }
    std::fs::rename(tmp, path)
}

/// Opens `path` for writing: truncated, or for a restarted run (`append`) appended to, the file
/// cut back to `resume_len` (its length at the restart point) when it is longer; a shorter,
/// non-empty file is an error (records the restart counts on are missing). Returns the file
/// and its length. Shared by every file a resumed run continues.
pub(crate) fn open_resumable(path: &Path, append: bool, resume_len: Option<u64>) -> Result<(File, u64), IoError> {
    let file = OpenOptions::new()
        .create(true)
        .write(true)
        .append(append)
        .truncate(!append)
        .open(path)
        .map_err(|e| IoError::os("cannot open for writing", path, e))?;
    let mut len = file.metadata().map_err(|e| IoError::os("cannot read the length of", path, e))?.len();
    if let (true, Some(expected)) = (append, resume_len) {
        if len > expected {
            file.set_len(expected).map_err(|e| IoError::os("cannot cut back to the restart point", path, e))?;
            len = expected;
        } else if len < expected && len > 0 {
            return Err(IoError::Resume { path: path.to_path_buf(), found: len, expected });
        }
    }
    Ok((file, len))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fresh(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mercury-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn write_atomic_replaces_the_old_file_and_leaves_no_temporary() {
        let dir = fresh("replace");
        let path = dir.join("run.restart");
        // No old file (a plain rename), then twice over one (the exchange on Linux).
        for text in ["first", "second, longer than the first", "third"] {
            write_atomic(&path, text.as_bytes()).unwrap();
            assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
            let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
            assert_eq!(names, [std::ffi::OsString::from("run.restart")], "only the file, no temporary");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn write_atomic_never_replaces_a_directory() {
        let dir = fresh("directory");
        let path = dir.join("run.restart");
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("inside"), b"kept").unwrap();
        let err = write_atomic(&path, b"text").unwrap_err();
        assert!(err.to_string().contains("run.restart"), "{err}");
        assert_eq!(std::fs::read_to_string(path.join("inside")).unwrap(), "kept");
        assert!(!dir.join("run.restart.tmp").exists(), "temporary file removed");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

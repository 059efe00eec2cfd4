//! Forces and torques on walls over time (`NAME.walls`): what users measure on a mixer blade,
//! a drum or a hopper insert.
//!
//! `NAME.walls`: a comment line `# mercury wall loads: every N steps, walls A B ...`, a header
//! line [`WALL_LOADS_HEADER`], then one line per chosen wall and record: the time, the wall's
//! index, the total contact force on it, the total torque on it about its pivot (the moment
//! of the contact forces at their contact points plus the contacts' couples, from the last
//! force computation, i.e. acting at that time) and the pivot, as exact round-trip numbers.
//! Records are taken at the start of every step whose number is a multiple of N and at the
//! end of the run; a run continued from a restart keeps the records before its start time.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;
use mercury_core::{BoxError, Output, OutputEvent, Simulation};

use crate::error::IoError;
use crate::output::write_atomic;

/// Header line of a wall-loads file (after the comment line).
pub const WALL_LOADS_HEADER: &str = "time wall fx fy fz tx ty tz px py pz";

/// One line of a wall-loads file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallLoadRow {
    /// Simulated time.
    pub time: f64,
    /// Wall index.
    pub wall: usize,
    /// Total force on the wall.
    pub force: DVec3,
    /// Total torque on the wall about its pivot.
    pub torque: DVec3,
    /// The pivot.
    pub pivot: DVec3,
}

/// The output sink writing `NAME.walls` for the walls `walls` (indices) every `every` steps.
#[derive(Debug)]
pub struct WallLoadOutput {
    path: PathBuf,
    walls: Vec<usize>,
    every: u64,
    file: Option<BufWriter<File>>,
    last_step: Option<u64>,
}

impl WallLoadOutput {
    /// A sink writing `dir/NAME.walls` (the folder is created) for the walls of these indices,
    /// `every >= 1` steps between records.
    pub fn new(dir: impl AsRef<Path>, name: &str, walls: Vec<usize>, every: u64) -> Result<Self, IoError> {
        let dir = dir.as_ref();
        let path = dir.join(format!("{name}.walls"));
        if every == 0 {
            return Err(IoError::Format {
                path,
                line: 0,
                field: "every".into(),
                message: "expected a whole number of steps >= 1, got 0".into(),
            });
        }
        std::fs::create_dir_all(dir).map_err(|e| IoError::os("cannot create folder", dir, e))?;
        let mut walls = walls;
        walls.sort_unstable();
        walls.dedup();
        Ok(Self { path, walls, every, file: None, last_step: None })
    }

    /// The mesh walls of `sim` (the walls users measure loads on), or `None` when it has none.
    pub fn mesh_walls(sim: &Simulation) -> Option<Vec<usize>> {
        let v: Vec<usize> = (0..sim.walls().len()).filter(|&w| sim.walls()[w].mesh().is_some()).collect();
        (!v.is_empty()).then_some(v)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Steps between records.
    pub fn every(&self) -> u64 {
        self.every
    }

    fn open(&mut self, sim: &Simulation) -> Result<BufWriter<File>, IoError> {
        let list: Vec<String> = self.walls.iter().map(usize::to_string).collect();
        let mut head = format!(
            "# mercury wall loads: every {} steps, walls {} (torque about the pivot)\n{WALL_LOADS_HEADER}\n",
            self.every,
            list.join(" ")
        );
        if sim.is_restarted() && self.path.exists() {
            let t0 = sim.time();
            for row in read_wall_loads(&self.path)? {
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
        let Some(file) = self.file.as_mut() else { return Ok(()) };
        for &w in &self.walls {
            let Some(wall) = sim.walls().get(w) else { continue };
            let row = WallLoadRow {
                time: sim.time(),
                wall: w,
                force: sim.wall_forces()[w],
                torque: sim.wall_torques()[w],
                pivot: wall.pivot(),
            };
            file.write_all(row_line(&row).as_bytes()).map_err(|e| IoError::os("cannot write", &self.path, e))?;
        }
        self.last_step = Some(sim.steps());
        Ok(())
    }
}

fn row_line(r: &WallLoadRow) -> String {
    crate::track::table_line(r.time, r.wall, &[r.force, r.torque, r.pivot])
}

impl Output for WallLoadOutput {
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

/// Reads a wall-loads file written by [`WallLoadOutput`]; errors name the file, the line and
/// the column.
pub fn read_wall_loads(path: &Path) -> Result<Vec<WallLoadRow>, IoError> {
    let rows = crate::track::read_keyed_table::<usize>(path, WALL_LOADS_HEADER, "wall", "a wall index")?;
    Ok(rows
        .into_iter()
        .map(|(wall, v)| {
            let d = |i: usize| DVec3::new(v[i], v[i + 1], v[i + 2]);
            WallLoadRow { time: v[0], wall, force: d(2), torque: d(5), pivot: d(8) }
        })
        .collect())
}

//! mercury's binary particle file `NAME.mbin`: the particle and contact records of a run,
//! exact (every number as its IEEE 754 bits) and compact. Layout (all little-endian; the
//! README's *Binary output* has the same table):
//!
//! - file header, 16 bytes: magic `MERCBIN\n` (8 bytes), `u32` version (1), `u32`
//!   byte-order mark `0x01020304` (read back as `04 03 02 01` on disk);
//! - then records, each:
//!   - `u32` tag `0x3143_4552` (`"REC1"` read as bytes `R E C 1`), `u32` flags (bit 0: 2D
//!     system, bit 1: disks, bits 2-4: periodic in x, y, z), `u64` length of the record in
//!     bytes from the tag on;
//!   - `f64` time, `u64` step, 6 `f64` domain min and max, `u64` particles N, `u64`
//!     contacts M (96 bytes up to here);
//!   - N particles of 144 bytes: `u64` id, `u32` species, `u32` flags (bit 0: fixed),
//!     position, velocity, angular velocity (3 `f64` each), orientation (4 `f64`, w x y z),
//!     `f64` radius, mass, user value;
//!   - M contacts of 112 bytes (a particle pair once): `u32` particle index i, `u32` kind
//!     (0: particle, 1: wall), `u32` partner index, `u32` 0, contact point, unit normal
//!     from the partner to i (3 `f64` each), `f64` overlap, tangential overlap, normal force,
//!     then the tangential force on i (3 `f64`).
//!
//! A record is written whole with one `write` call of a buffer; a reader meeting a record
//! that runs past the end of the file (a run killed while writing) reports it.

use std::path::Path;

use glam::{DQuat, DVec3};
use mercury_cg::{SnapContact, SnapParticle, Snapshot};
use mercury_core::{Dimension, Partner};

use crate::IoError;

/// The file's first 8 bytes.
pub const MAGIC: &[u8; 8] = b"MERCBIN\n";
/// The layout version this code writes and reads.
pub const VERSION: u32 = 1;
/// The byte-order mark, written little-endian.
pub const BYTE_ORDER_MARK: u32 = 0x0102_0304;
/// A record's tag (`R E C 1` on disk).
pub const RECORD_TAG: u32 = u32::from_le_bytes(*b"REC1");
/// Bytes of a record before its particles.
pub const RECORD_HEADER_BYTES: usize = 96;
/// Bytes per particle.
pub const PARTICLE_BYTES: usize = 144;
/// Bytes per contact.
pub const CONTACT_BYTES: usize = 112;

/// The file header.
pub fn file_header() -> [u8; 16] {
    let mut h = [0u8; 16];
    h[..8].copy_from_slice(MAGIC);
    h[8..12].copy_from_slice(&VERSION.to_le_bytes());
    h[12..16].copy_from_slice(&BYTE_ORDER_MARK.to_le_bytes());
    h
}

fn put_f64(b: &mut Vec<u8>, x: f64) {
    b.extend_from_slice(&x.to_le_bytes());
}

fn put_vec(b: &mut Vec<u8>, v: DVec3) {
    put_f64(b, v.x);
    put_f64(b, v.y);
    put_f64(b, v.z);
}

/// Appends one record.
pub fn write_record(b: &mut Vec<u8>, s: &Snapshot) {
    let start = b.len();
    let mut flags = 0u32;
    if s.dimension == Dimension::Two {
        flags |= 1;
    }
    if s.particle_dimension == Dimension::Two {
        flags |= 2;
    }
    for a in 0..3 {
        if s.periodic[a] {
            flags |= 4 << a;
        }
    }
    let len = RECORD_HEADER_BYTES + PARTICLE_BYTES * s.particles.len() + CONTACT_BYTES * s.contacts.len();
    b.reserve(len);
    b.extend_from_slice(&RECORD_TAG.to_le_bytes());
    b.extend_from_slice(&flags.to_le_bytes());
    b.extend_from_slice(&(len as u64).to_le_bytes());
    put_f64(b, s.time);
    b.extend_from_slice(&s.step.to_le_bytes());
    put_vec(b, s.domain_min);
    put_vec(b, s.domain_max);
    b.extend_from_slice(&(s.particles.len() as u64).to_le_bytes());
    b.extend_from_slice(&(s.contacts.len() as u64).to_le_bytes());
    for p in &s.particles {
        b.extend_from_slice(&p.id.to_le_bytes());
        b.extend_from_slice(&p.species.to_le_bytes());
        b.extend_from_slice(&u32::from(p.fixed).to_le_bytes());
        put_vec(b, p.position);
        put_vec(b, p.velocity);
        put_vec(b, p.angular_velocity);
        let q = p.orientation;
        for x in [q.w, q.x, q.y, q.z] {
            put_f64(b, x);
        }
        put_f64(b, p.radius);
        put_f64(b, p.mass);
        put_f64(b, p.xi);
    }
    for c in &s.contacts {
        let (kind, j) = match c.partner {
            Partner::Particle(j) => (0u32, j),
            Partner::Wall(w) => (1u32, w),
        };
        b.extend_from_slice(&c.i.to_le_bytes());
        b.extend_from_slice(&kind.to_le_bytes());
        b.extend_from_slice(&j.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes());
        put_vec(b, c.contact_point);
        put_vec(b, c.normal);
        put_f64(b, c.overlap);
        put_f64(b, c.tangential_overlap);
        put_f64(b, c.normal_force);
        put_vec(b, c.tangential_force);
    }
    debug_assert_eq!(b.len() - start, len);
}

/// A cursor over the bytes of a file that names the file and the offset in its errors.
struct Reader<'a> {
    path: &'a Path,
    b: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> IoError {
        IoError::Format {
            path: self.path.to_path_buf(),
            line: 0,
            field: format!("{field} (byte offset {})", self.pos),
            message: message.into(),
        }
    }
    fn take(&mut self, n: usize, field: &str) -> Result<&[u8], IoError> {
        if self.b.len() - self.pos < n {
            return Err(
                self.err(field, format!("the file ends {} bytes into a {n}-byte value", self.b.len() - self.pos))
            );
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u32(&mut self, f: &str) -> Result<u32, IoError> {
        Ok(u32::from_le_bytes(self.take(4, f)?.try_into().unwrap_or([0; 4])))
    }
    fn u64(&mut self, f: &str) -> Result<u64, IoError> {
        Ok(u64::from_le_bytes(self.take(8, f)?.try_into().unwrap_or([0; 8])))
    }
    fn f64(&mut self, f: &str) -> Result<f64, IoError> {
        Ok(f64::from_le_bytes(self.take(8, f)?.try_into().unwrap_or([0; 8])))
    }
    fn vec(&mut self, f: &str) -> Result<DVec3, IoError> {
        Ok(DVec3::new(self.f64(f)?, self.f64(f)?, self.f64(f)?))
    }
}

/// Reads every record of a binary file.
pub fn read_binary(path: &Path) -> Result<Vec<Snapshot>, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os("cannot read", path, e))?;
    parse_binary(path, &bytes)
}

/// Parses the bytes of a binary file.
pub fn parse_binary(path: &Path, bytes: &[u8]) -> Result<Vec<Snapshot>, IoError> {
    let mut r = Reader { path, b: bytes, pos: 0 };
    let magic = r.take(8, "magic")?;
    if magic != MAGIC {
        return Err(r.err("magic", "not a mercury binary file (expected the bytes 'MERCBIN\\n' at its start)"));
    }
    let version = r.u32("version")?;
    if version != VERSION {
        return Err(r.err("version", format!("expected version {VERSION}, found {version}")));
    }
    let bom = r.u32("byte-order mark")?;
    if bom != BYTE_ORDER_MARK {
        return Err(r.err(
            "byte-order mark",
            format!(
                "expected 0x01020304 (little-endian), found {bom:#010x}: the file is not little-endian or is damaged"
            ),
        ));
    }
    let mut out = Vec::new();
    while r.pos < bytes.len() {
        let start = r.pos;
        let tag = r.u32("record tag")?;
        if tag != RECORD_TAG {
            return Err(r.err("record tag", format!("expected 'REC1', found {tag:#010x}")));
        }
        let flags = r.u32("record flags")?;
        let len = r.u64("record length")?;
        if len > (bytes.len() - start) as u64 {
            return Err(r.err(
                "record length",
                format!(
                    "record {} claims {len} bytes, but only {} remain: the file is truncated (the run stopped while writing it)",
                    out.len() + 1,
                    bytes.len() - start
                ),
            ));
        }
        let time = r.f64("time")?;
        let step = r.u64("step")?;
        let domain_min = r.vec("domain min")?;
        let domain_max = r.vec("domain max")?;
        let n = r.u64("particle count")?;
        let m = r.u64("contact count")?;
        let expect = (RECORD_HEADER_BYTES as u128)
            + (PARTICLE_BYTES as u128) * u128::from(n)
            + (CONTACT_BYTES as u128) * u128::from(m);
        if expect != u128::from(len) {
            return Err(
                r.err("record length", format!("{len} bytes for {n} particles and {m} contacts, expected {expect}"))
            );
        }
        let mut particles = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let id = r.u64("id")?;
            let species = r.u32("species")?;
            let pflags = r.u32("particle flags")?;
            let position = r.vec("position")?;
            let velocity = r.vec("velocity")?;
            let angular_velocity = r.vec("angular velocity")?;
            let (w, x, y, z) =
                (r.f64("orientation")?, r.f64("orientation")?, r.f64("orientation")?, r.f64("orientation")?);
            let radius = r.f64("radius")?;
            let mass = r.f64("mass")?;
            let xi = r.f64("xi")?;
            if !(radius.is_finite() && radius > 0.0) {
                return Err(r.err("radius", format!("expected a finite radius > 0, found {radius}")));
            }
            if !(mass.is_finite() && mass >= 0.0) {
                return Err(r.err("mass", format!("expected a finite mass >= 0, found {mass}")));
            }
            particles.push(SnapParticle {
                id,
                species,
                fixed: pflags & 1 != 0,
                position,
                velocity,
                angular_velocity,
                orientation: DQuat::from_xyzw(x, y, z, w),
                radius,
                mass,
                xi,
            });
        }
        let mut contacts = Vec::with_capacity(m as usize);
        for _ in 0..m {
            let i = r.u32("contact i")?;
            let kind = r.u32("contact kind")?;
            let j = r.u32("contact partner")?;
            let _ = r.u32("padding")?;
            if u64::from(i) >= n || (kind == 0 && u64::from(j) >= n) {
                return Err(r.err("contact", format!("particle index {} out of range (the record has {n})", i.max(j))));
            }
            let partner = match kind {
                0 => Partner::Particle(j),
                1 => Partner::Wall(j),
                k => return Err(r.err("contact kind", format!("expected 0 (particle) or 1 (wall), found {k}"))),
            };
            contacts.push(SnapContact {
                i,
                partner,
                contact_point: r.vec("contact point")?,
                normal: r.vec("normal")?,
                overlap: r.f64("overlap")?,
                tangential_overlap: r.f64("tangential overlap")?,
                normal_force: r.f64("normal force")?,
                tangential_force: r.vec("tangential force")?,
            });
        }
        let dim = |bit: u32| if flags & bit != 0 { Dimension::Two } else { Dimension::Three };
        out.push(Snapshot {
            time,
            step,
            dimension: dim(1),
            particle_dimension: dim(2),
            domain_min,
            domain_max,
            periodic: [flags & 4 != 0, flags & 8 != 0, flags & 16 != 0],
            particles,
            contacts,
        });
    }
    Ok(out)
}

/// Writes snapshots as a binary file (replacing it, atomically).
pub fn write_binary(path: &Path, snapshots: &[Snapshot]) -> Result<(), IoError> {
    let mut b = file_header().to_vec();
    for s in snapshots {
        write_record(&mut b, s);
    }
    crate::write_atomic(path, &b)
}

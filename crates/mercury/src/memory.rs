//! The memory guard: a run's estimated memory ([`Simulation::memory_estimate`]) against what
//! the machine has, before the particles are allocated.
//!
//! What the machine has is the smallest of `MemAvailable` in `/proc/meminfo` and the room
//! left under the process's cgroup limit (v2 `memory.max` minus `memory.current`, or v1
//! `memory.limit_in_bytes` minus `memory.usage_in_bytes`); the environment variable
//! `MERCURY_MEMORY_LIMIT` (bytes, or with a suffix `K`, `M`, `G`, `T`: powers of 1024)
//! replaces it (for tests, or to keep a run within a share of a shared machine).

use std::path::Path;

use mercury_core::{MemoryEstimate, Simulation};

/// The environment variable that sets the memory a run may use.
pub const LIMIT_VARIABLE: &str = "MERCURY_MEMORY_LIMIT";

/// Memory the machine can give a run, and where the figure comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Available {
    /// Bytes.
    pub bytes: u64,
    /// Where it was read (`MemAvailable in /proc/meminfo`, the cgroup file, the variable).
    pub source: String,
}

/// Parses `123`, `512M`, `2G`, `1.5T` (suffixes: powers of 1024; a trailing `B` or `iB` is
/// allowed).
pub fn parse_bytes(s: &str) -> Option<u64> {
    let t = s.trim();
    let t = t.strip_suffix("iB").or_else(|| t.strip_suffix('B')).unwrap_or(t);
    let (num, scale) = match t.chars().last()? {
        'K' | 'k' => (&t[..t.len() - 1], 1u64 << 10),
        'M' | 'm' => (&t[..t.len() - 1], 1 << 20),
        'G' | 'g' => (&t[..t.len() - 1], 1 << 30),
        'T' | 't' => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    let x: f64 = num.trim().parse().ok()?;
    (x.is_finite() && x >= 0.0).then_some((x * scale as f64) as u64)
}

fn read_u64(path: &Path) -> Option<u64> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// `MemAvailable` of a `/proc/meminfo` text, in bytes.
pub fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut w = line.split_whitespace().skip(1);
    let n: u64 = w.next()?.parse().ok()?;
    match w.next() {
        Some("kB") | None => n.checked_mul(1024),
        _ => None,
    }
}

/// The room left under the cgroup limit of this process (v2, then v1), if there is one.
fn cgroup_room() -> Option<(u64, String)> {
    let v2 = Path::new("/sys/fs/cgroup");
    // v2: the process's own group (from /proc/self/cgroup `0::/path`), else the root's files.
    let own = std::fs::read_to_string("/proc/self/cgroup")
        .ok()
        .and_then(|s| s.lines().find_map(|l| l.strip_prefix("0::").map(|p| p.trim_start_matches('/').to_string())));
    for dir in own.iter().map(|p| v2.join(p)).chain([v2.to_path_buf()]) {
        let max = dir.join("memory.max");
        if let Ok(text) = std::fs::read_to_string(&max) {
            let text = text.trim();
            if text == "max" {
                return None;
            }
            let limit: u64 = text.parse().ok()?;
            let used = read_u64(&dir.join("memory.current")).unwrap_or(0);
            return Some((limit.saturating_sub(used), max.display().to_string()));
        }
    }
    let v1 = Path::new("/sys/fs/cgroup/memory");
    let limit = read_u64(&v1.join("memory.limit_in_bytes"))?;
    // v1 reports "no limit" as a huge number (a page-rounded i64::MAX).
    if limit >= 1 << 60 {
        return None;
    }
    let used = read_u64(&v1.join("memory.usage_in_bytes")).unwrap_or(0);
    Some((limit.saturating_sub(used), v1.join("memory.limit_in_bytes").display().to_string()))
}

/// What the machine can give a run now (`None`: nothing could be read, no guard).
pub fn available() -> Option<Available> {
    if let Ok(v) = std::env::var(LIMIT_VARIABLE) {
        return parse_bytes(&v).map(|bytes| Available { bytes, source: format!("{LIMIT_VARIABLE}={v}") });
    }
    let mem = std::fs::read_to_string("/proc/meminfo").ok().as_deref().and_then(mem_available);
    let mut best = mem.map(|bytes| Available { bytes, source: "MemAvailable in /proc/meminfo".into() });
    if let Some((room, file)) = cgroup_room()
        && best.as_ref().is_none_or(|b| room < b.bytes)
    {
        best = Some(Available { bytes: room, source: format!("the cgroup limit {file}, less its usage") });
    }
    best
}

/// `1.23 GB` (powers of 1000, three significant digits).
pub fn human_bytes(b: u64) -> String {
    let x = b as f64;
    for (unit, scale) in [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if x >= scale {
            return format!("{:.3} {unit}", x / scale);
        }
    }
    format!("{b} B")
}

/// Refuses `estimate` when it exceeds `available` (`None`: nothing known, accepted): the
/// message gives the estimate, its parts and what the machine has. `what` names the run
/// (`free_cooling`, `scene.toml`), `advice` how to make it smaller.
pub fn check(what: &str, estimate: &MemoryEstimate, available: Option<&Available>, advice: &str) -> Result<(), String> {
    let Some(a) = available else { return Ok(()) };
    if estimate.total() <= a.bytes {
        return Ok(());
    }
    Err(format!(
        "{what}: {} particles need about {} of memory ({} for the particles, {} for the neighbour list and \
         contacts), more than the {} this machine has ({}): refused before allocating them; {advice}",
        estimate.particles,
        human_bytes(estimate.total()),
        human_bytes(estimate.particle_bytes),
        human_bytes(estimate.contact_bytes),
        human_bytes(a.bytes),
        a.source
    ))
}

/// [`check`] for the particles `sim` will hold ([`Simulation::planned_particles`]) against
/// [`available`].
pub fn guard(what: &str, sim: &Simulation, advice: &str) -> Result<(), String> {
    let n = sim.planned_particles();
    if n == 0 {
        return Ok(());
    }
    check(what, &sim.memory_estimate(n), available().as_ref(), advice)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_meminfo_parse() {
        assert_eq!(parse_bytes("1024"), Some(1024));
        assert_eq!(parse_bytes("2K"), Some(2048));
        assert_eq!(parse_bytes("1.5G"), Some(3 << 29));
        assert_eq!(parse_bytes("100MiB"), Some(100 << 20));
        assert_eq!(parse_bytes("lots"), None);
        assert_eq!(parse_bytes("-1G"), None);
        let meminfo = "MemTotal:       24554340 kB\nMemFree:        21000000 kB\nMemAvailable:   23000000 kB\n";
        assert_eq!(mem_available(meminfo), Some(23_000_000 * 1024));
        assert_eq!(mem_available("MemTotal: 1 kB\n"), None);
        assert_eq!(human_bytes(31_400_000_000), "31.400 GB");
        assert_eq!(human_bytes(999), "999 B");
    }

    #[test]
    fn too_large_an_estimate_is_refused_with_both_figures() {
        let mut sim = Simulation::new("m");
        sim.add_species(mercury_contact::Species::linear(1.0, 1.0, 0.0).unwrap());
        let e = sim.memory_estimate(100_000_000);
        let small = Available { bytes: 1 << 30, source: "test".into() };
        let msg = check("free_cooling", &e, Some(&small), "lower --particles").unwrap_err();
        assert!(msg.starts_with("free_cooling: 100000000 particles need about "), "{msg}");
        assert!(msg.contains("more than the 1.074 GB this machine has (test)"), "{msg}");
        assert!(msg.ends_with("lower --particles"), "{msg}");
        let big = Available { bytes: u64::MAX, source: "test".into() };
        assert!(check("x", &e, Some(&big), "").is_ok());
        assert!(check("x", &e, None, "").is_ok());
    }
}

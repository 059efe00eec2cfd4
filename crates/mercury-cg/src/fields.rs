//! The coarse-grained fields at the grid points, raw (as sums over particles and contacts,
//! MercuryCG's `StandardFields`) and derived (velocity, kinetic stress, temperature).

use glam::DVec3;
use mercury_core::Dimension;

use crate::{Grid, KernelKind};

/// Number of raw components per point.
pub const NRAW: usize = 35;

/// Offsets of the raw components.
pub(crate) mod raw {
    pub const VOLUME_FRACTION: usize = 0;
    pub const DENSITY: usize = 1;
    pub const MOMENTUM: usize = 2;
    pub const MOMENTUM_FLUX: usize = 5;
    pub const CONTACT_STRESS: usize = 11;
    pub const INTERACTION_FORCE: usize = 20;
    pub const PARTICLE_SIZE: usize = 23;
    pub const FABRIC: usize = 29;
}

/// The raw fields at one point.
pub type Raw = [f64; NRAW];

/// A symmetric tensor as its six components `xx xy xz yy yz zz` (MercuryCG's
/// `MatrixSymmetric3D` order).
pub type Sym = [f64; 6];

/// A full tensor as `xx xy xz yx yy yz zx zy zz` (MercuryCG's `Matrix3D` order).
pub type Full = [f64; 9];

/// Index pairs of the symmetric components.
pub const SYM_PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// One group of output columns: a name and its number of components.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// MercuryCG's field name (or mercury's, for the fields MercuryCG lacks).
    pub name: &'static str,
    /// Number of components.
    pub components: usize,
}

/// The output columns after the coordinates, in order: MercuryCG's `StandardFields` first
/// (same names, order and component order), then mercury's derived fields.
pub const COLUMNS: [Column; 12] = [
    Column { name: "VolumeFraction", components: 1 },
    Column { name: "Density", components: 1 },
    Column { name: "Momentum", components: 3 },
    Column { name: "MomentumFlux", components: 6 },
    Column { name: "ContactStress", components: 9 },
    Column { name: "InteractionForce", components: 3 },
    Column { name: "ParticleSize", components: 6 },
    Column { name: "Fabric", components: 6 },
    Column { name: "Velocity", components: 3 },
    Column { name: "KineticStress", components: 6 },
    Column { name: "Stress", components: 9 },
    Column { name: "Temperature", components: 1 },
];

/// Number of values per point after the coordinates.
pub const NVALUES: usize = 54;

/// The settings a field was computed with (written into file headers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldInfo {
    /// The grid.
    pub grid: Grid,
    /// The kernel.
    pub kernel: KernelKind,
    /// Its width.
    pub width: f64,
    /// Its cut-off.
    pub cutoff: f64,
    /// The system dimension of the snapshots.
    pub dimension: Dimension,
}

/// Coarse-grained fields on a grid: time averages of the raw sums over `samples` snapshots
/// taken between `time_min` and `time_max`.
#[derive(Debug, Clone, PartialEq)]
pub struct CgFields {
    /// Settings.
    pub info: FieldInfo,
    /// Number of snapshots averaged.
    pub samples: usize,
    /// Time of the first snapshot.
    pub time_min: f64,
    /// Time of the last snapshot.
    pub time_max: f64,
    /// Raw sums per point (already divided by `samples`).
    pub raw: Vec<Raw>,
}

fn sym_from(r: &Raw, at: usize) -> Sym {
    let mut s = [0.0; 6];
    s.copy_from_slice(&r[at..at + 6]);
    s
}

impl CgFields {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.raw.len()
    }

    /// True without points.
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    /// Position of point `k`.
    pub fn point(&self, k: usize) -> DVec3 {
        self.info.grid.point(k)
    }

    /// Volume (area in 2D) fraction `sum V_i phi`.
    pub fn volume_fraction(&self, k: usize) -> f64 {
        self.raw[k][raw::VOLUME_FRACTION]
    }

    /// Mass density `sum m_i phi`.
    pub fn density(&self, k: usize) -> f64 {
        self.raw[k][raw::DENSITY]
    }

    /// Momentum density `sum m_i v_i phi`.
    pub fn momentum(&self, k: usize) -> DVec3 {
        let r = &self.raw[k];
        DVec3::new(r[raw::MOMENTUM], r[raw::MOMENTUM + 1], r[raw::MOMENTUM + 2])
    }

    /// Velocity `momentum / density` (zero where the density is zero).
    pub fn velocity(&self, k: usize) -> DVec3 {
        let rho = self.density(k);
        if rho > 0.0 { self.momentum(k) / rho } else { DVec3::ZERO }
    }

    /// Momentum flux `sum m_i v_i v_i phi`.
    pub fn momentum_flux(&self, k: usize) -> Sym {
        sym_from(&self.raw[k], raw::MOMENTUM_FLUX)
    }

    /// Kinetic stress `sum m_i v'_i v'_i phi = momentum flux - rho V V` (with the velocity of
    /// the time-averaged fields).
    pub fn kinetic_stress(&self, k: usize) -> Sym {
        let mut s = self.momentum_flux(k);
        let rho = self.density(k);
        if rho > 0.0 {
            let p = self.momentum(k);
            for (c, &(a, b)) in SYM_PAIRS.iter().enumerate() {
                s[c] -= p[a] * p[b] / rho;
            }
        }
        s
    }

    /// Contact stress `sum f_ij (x) r_ij psi_ij + sum f_ik (x) b_ik psi_ik` (compressive
    /// positive; wall and boundary contacts along the branch from the contact point).
    pub fn contact_stress(&self, k: usize) -> Full {
        let mut s = [0.0; 9];
        s.copy_from_slice(&self.raw[k][raw::CONTACT_STRESS..raw::CONTACT_STRESS + 9]);
        s
    }

    /// Total stress: contact + kinetic.
    pub fn stress(&self, k: usize) -> Full {
        let mut s = self.contact_stress(k);
        let kin = self.kinetic_stress(k);
        for (c, &(a, b)) in SYM_PAIRS.iter().enumerate() {
            s[3 * a + b] += kin[c];
            if a != b {
                s[3 * b + a] += kin[c];
            }
        }
        s
    }

    /// Boundary interaction force density `sum f_ik phi(r - c_ik)` (Weinhart et al. 2012):
    /// the force walls (and boundary particles) exert, per unit volume.
    pub fn interaction_force(&self, k: usize) -> DVec3 {
        let r = &self.raw[k];
        let at = raw::INTERACTION_FORCE;
        DVec3::new(r[at], r[at + 1], r[at + 2])
    }

    /// Particle size moments `sum r_i^m phi`, m = 0..5 (m = 0: the number density).
    pub fn particle_size(&self, k: usize) -> [f64; 6] {
        sym_from(&self.raw[k], raw::PARTICLE_SIZE)
    }

    /// Fabric density `sum n n phi(r - c)` over particle pairs (each pair once).
    pub fn fabric(&self, k: usize) -> Sym {
        sym_from(&self.raw[k], raw::FABRIC)
    }

    /// Granular temperature `tr(kinetic stress) / (D rho)` (D = 2 in a 2D system, 3
    /// otherwise; zero where the density is zero).
    pub fn temperature(&self, k: usize) -> f64 {
        let rho = self.density(k);
        if rho <= 0.0 {
            return 0.0;
        }
        let s = self.kinetic_stress(k);
        let d = match self.info.dimension {
            Dimension::Two => 2.0,
            Dimension::Three => 3.0,
        };
        (s[0] + s[3] + s[5]) / (d * rho)
    }

    /// Every value of point `k`, in the order of [`COLUMNS`] ([`NVALUES`] numbers).
    pub fn values(&self, k: usize) -> Vec<f64> {
        let mut v = Vec::with_capacity(NVALUES);
        v.extend_from_slice(&self.raw[k][..raw::FABRIC + 6]);
        v.extend_from_slice(&self.velocity(k).to_array());
        v.extend_from_slice(&self.kinetic_stress(k));
        v.extend_from_slice(&self.stress(k));
        v.push(self.temperature(k));
        v
    }

    /// The column names with their components, for headers: `Momentum` becomes
    /// `MomentumX MomentumY MomentumZ`, a symmetric tensor `...XX ...XY ...XZ ...YY ...YZ
    /// ...ZZ`, a full tensor its nine components, `ParticleSize` `ParticleSize0 .. 5`.
    pub fn component_names() -> Vec<String> {
        const V: [&str; 3] = ["X", "Y", "Z"];
        const S: [&str; 6] = ["XX", "XY", "XZ", "YY", "YZ", "ZZ"];
        const F: [&str; 9] = ["XX", "XY", "XZ", "YX", "YY", "YZ", "ZX", "ZY", "ZZ"];
        let mut out = Vec::with_capacity(NVALUES);
        for c in COLUMNS {
            match (c.name, c.components) {
                ("ParticleSize", _) => (0..6).for_each(|m| out.push(format!("ParticleSize{m}"))),
                (n, 1) => out.push(n.to_string()),
                (n, 3) => V.iter().for_each(|s| out.push(format!("{n}{s}"))),
                (n, 6) => S.iter().for_each(|s| out.push(format!("{n}{s}"))),
                (n, _) => F.iter().for_each(|s| out.push(format!("{n}{s}"))),
            }
        }
        out
    }
}

//! State files: the handover of a prepared packing to every code.
//!
//! A state file is CSV with a commented header. It holds every particle
//! exactly (floats in shortest round-trip decimal form), the case it came
//! from (the fully resolved TOML, each line prefixed by `#| `), and a SHA-256
//! of the particle rows, checked on reading.
//!
//! ```text
//! # wetcell state v1
//! # case = paper
//! # time_s = 0.61
//! # particles = 12503
//! # sha256 = 3f2a...  (of the column header and every row, each ending in \n)
//! #| name = "paper"
//! #| ...
//! id,group,motion,omega_z_rad_s,radius_m,density_kg_m3,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s
//! 0,mobile,free,0.0,0.0011,2000.0,...
//! ```
//! `group`: `mobile`, `inner` (wall particles at rest: inner cylinder and
//! bottom inside the split radius), `outer` (wall particles that rotate:
//! outer cylinder and bottom outside the split radius) or `other`.
//! `motion`: `free`, `fixed` or `prescribed` (rotation `omega_z_rad_s` about z
//! plus a translation; for prescribed particles the velocity columns hold
//! that translation velocity).

use anyhow::{bail, Context, Result};
use sha2::{Digest, Sha256};
use std::io::{BufRead, Write};
use std::path::Path;
use wetcell_engine::{DVec3, Motion, ParticleInit, Particles};

/// The column header.
pub const HEADER: &str = "id,group,motion,omega_z_rad_s,radius_m,density_kg_m3,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s";

/// The role of a particle in a shear cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Group {
    /// Integrated from its forces.
    Mobile,
    /// Wall particle at rest (inner cylinder, bottom inside R_s).
    Inner,
    /// Wall particle that rotates (outer cylinder, bottom outside R_s).
    Outer,
    /// Anything else.
    Other,
}

impl Group {
    /// Name in files.
    pub fn name(self) -> &'static str {
        match self {
            Group::Mobile => "mobile",
            Group::Inner => "inner",
            Group::Outer => "outer",
            Group::Other => "other",
        }
    }

    fn parse(s: &str) -> Option<Group> {
        Some(match s {
            "mobile" => Group::Mobile,
            "inner" => Group::Inner,
            "outer" => Group::Outer,
            "other" => Group::Other,
            _ => return None,
        })
    }
}

/// A state: particles with their groups, the time, the case.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Case name.
    pub case_name: String,
    /// The resolved case TOML it came from.
    pub case_toml: String,
    /// Simulated time, s.
    pub time: f64,
    /// Particles.
    pub particles: Vec<ParticleInit>,
    /// Group of each particle.
    pub groups: Vec<Group>,
}

impl State {
    /// From engine particles.
    pub fn from_particles(
        case_name: &str,
        case_toml: &str,
        time: f64,
        p: &Particles,
        groups: &[Group],
    ) -> State {
        State {
            case_name: case_name.to_string(),
            case_toml: case_toml.to_string(),
            time,
            particles: (0..p.len()).map(|i| p.init(i)).collect(),
            groups: groups.to_vec(),
        }
    }

    /// SHA-256 of the column header and rows, as hex.
    pub fn hash(&self) -> String {
        let mut h = Sha256::new();
        h.update(HEADER.as_bytes());
        h.update(b"\n");
        for (p, g) in self.particles.iter().zip(&self.groups) {
            h.update(row(p, *g).as_bytes());
            h.update(b"\n");
        }
        format!("{:x}", h.finalize())
    }
}

fn row(p: &ParticleInit, g: Group) -> String {
    let (motion, wz, v) = match p.motion {
        Motion::Free => ("free", 0.0, p.velocity),
        Motion::Fixed => ("fixed", 0.0, DVec3::ZERO),
        Motion::Prescribed { velocity, omega_z } => ("prescribed", omega_z, velocity),
    };
    let (x, s) = (p.position, p.spin);
    format!(
        "{},{},{motion},{wz:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
        p.id,
        g.name(),
        p.radius,
        p.density,
        x.x,
        x.y,
        x.z,
        v.x,
        v.y,
        v.z,
        s.x,
        s.y,
        s.z
    )
}

/// Write a state file (to a temporary name, then renamed:
/// [`AtomicFile`](crate::files::output::AtomicFile)).
pub fn write(path: &Path, state: &State) -> Result<()> {
    let mut w = crate::files::output::AtomicFile::create(path)?;
    writeln!(w, "# wetcell state v1")?;
    writeln!(w, "# case = {}", state.case_name)?;
    writeln!(w, "# time_s = {:?}", state.time)?;
    writeln!(w, "# particles = {}", state.particles.len())?;
    writeln!(w, "# sha256 = {}", state.hash())?;
    for line in state.case_toml.lines() {
        writeln!(w, "#| {line}")?;
    }
    writeln!(w, "{HEADER}")?;
    for (p, g) in state.particles.iter().zip(&state.groups) {
        writeln!(w, "{}", row(p, *g))?;
    }
    w.commit()
}

/// Read a state file, checking its particle count and hash.
pub fn read(path: &Path) -> Result<State> {
    let f = std::fs::File::open(path)
        .with_context(|| format!("cannot open state file {}", path.display()))?;
    let mut st = State {
        case_name: String::new(),
        case_toml: String::new(),
        time: 0.0,
        particles: Vec::new(),
        groups: Vec::new(),
    };
    let mut count: Option<usize> = None;
    let mut hash: Option<String> = None;
    let mut header_seen = false;
    let mut first = true;
    let mut ids: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    for (k, line) in std::io::BufReader::new(f).lines().enumerate() {
        let n = k + 1;
        let at = || format!("{}:{n}", path.display());
        let line = line.with_context(|| format!("{}: cannot read line", at()))?;
        if first {
            if line != "# wetcell state v1" {
                bail!(
                    "{}: not a wetcell state file (expected `# wetcell state v1`)",
                    at()
                );
            }
            first = false;
            continue;
        }
        if let Some(t) = line.strip_prefix("#| ") {
            st.case_toml.push_str(t);
            st.case_toml.push('\n');
            continue;
        }
        if line == "#|" {
            st.case_toml.push('\n');
            continue;
        }
        if let Some(c) = line.strip_prefix("# case = ") {
            st.case_name = c.to_string();
            continue;
        }
        if let Some(t) = line.strip_prefix("# time_s = ") {
            st.time = t
                .parse()
                .with_context(|| format!("{}: time_s `{t}` is not a number", at()))?;
            continue;
        }
        if let Some(t) = line.strip_prefix("# particles = ") {
            count = Some(
                t.parse()
                    .with_context(|| format!("{}: particles `{t}` is not an integer", at()))?,
            );
            continue;
        }
        if let Some(t) = line.strip_prefix("# sha256 = ") {
            hash = Some(t.to_string());
            continue;
        }
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        if !header_seen {
            if line != HEADER {
                bail!("{}: expected the column header `{HEADER}`", at());
            }
            header_seen = true;
            continue;
        }
        let cols: Vec<&str> = line.split(',').collect();
        if cols.len() != 15 {
            bail!("{}: expected 15 columns, found {}", at(), cols.len());
        }
        let num = |c: usize| -> Result<f64> {
            let v = cols[c].parse::<f64>().with_context(|| {
                format!(
                    "{}: column `{}` (`{}`) is not a number",
                    at(),
                    HEADER.split(',').nth(c).unwrap(),
                    cols[c]
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{}: column `{}` is {}, expected a finite number",
                    at(),
                    HEADER.split(',').nth(c).unwrap(),
                    cols[c]
                );
            }
            Ok(v)
        };
        let id: u64 = cols[0]
            .parse()
            .with_context(|| format!("{}: id `{}` is not an integer", at(), cols[0]))?;
        let group = Group::parse(cols[1]).with_context(|| {
            format!(
                "{}: group `{}` is not one of mobile, inner, outer, other",
                at(),
                cols[1]
            )
        })?;
        let wz = num(3)?;
        let position = DVec3::new(num(6)?, num(7)?, num(8)?);
        let velocity = DVec3::new(num(9)?, num(10)?, num(11)?);
        let motion = match cols[2] {
            "free" => Motion::Free,
            "fixed" => Motion::Fixed,
            "prescribed" => Motion::Prescribed {
                velocity,
                omega_z: wz,
            },
            m => bail!(
                "{}: motion `{m}` is not one of free, fixed, prescribed",
                at()
            ),
        };
        let (radius, density) = (num(4)?, num(5)?);
        for (name, v) in [("radius_m", radius), ("density_kg_m3", density)] {
            if v <= 0.0 {
                bail!(
                    "{}: column `{name}` is {v}, expected a positive number",
                    at()
                );
            }
        }
        if let Some(first) = ids.insert(id, n) {
            bail!("{}: id {id} is used twice (first on line {first})", at());
        }
        st.particles.push(ParticleInit {
            id,
            radius,
            density,
            position,
            velocity,
            spin: DVec3::new(num(12)?, num(13)?, num(14)?),
            motion,
        });
        st.groups.push(group);
    }
    if !header_seen {
        bail!(
            "{}: no column header: not a complete wetcell state file",
            path.display()
        );
    }
    if let Some(c) = count {
        if c != st.particles.len() {
            bail!(
                "{}: header says {c} particles, the file has {} (truncated?)",
                path.display(),
                st.particles.len()
            );
        }
    }
    match hash {
        Some(h) => {
            let got = st.hash();
            if got != h {
                bail!("{}: content hash {got} differs from the recorded {h}: the file was changed or damaged", path.display());
            }
        }
        None => bail!(
            "{}: no `# sha256 = ` line, so its rows cannot be checked; wetcell writes one into every state file (prepare it again, or write it with wetcell::files::state::write)",
            path.display()
        ),
    }
    Ok(st)
}

//! Case files: the TOML description of a simulation, its validation, and its
//! fully resolved form.
//!
//! Units are SI throughout (m, kg, s, N, Pa); the three exceptions carry their
//! unit explicitly: angles in degrees (fields named `*_deg`), the bridge
//! volume as a string with its unit (`"14 nl"`, `"1.4e-11 m^3"`) and the time
//! step as a string with its unit (`"1.35e-5 s"` or `"0.02 t_c"`).
//!
//! Every error names the file, the line and column, the field and what was
//! expected; validation reports all problems of a file at once.

mod limits;
pub mod profiles;
pub mod settings;

use crate::units::{self, fmt_num, Step};
use serde::{Deserialize, Serialize};
use std::fmt::{self, Write as _};
use std::path::Path;

/// A case file as written (before resolution).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Short name of the case.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Geometry and boundaries.
    pub geometry: Geometry,
    /// Particle properties.
    pub particles: ParticleSpec,
    /// Contact laws.
    pub contact: ContactSpec,
    /// Time integration.
    pub time: TimeSpec,
    /// Output intervals.
    #[serde(default)]
    pub output: OutputSpec,
    /// Run settings.
    #[serde(default)]
    pub run: RunSpec,
}

/// Geometry of the case.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Geometry {
    /// Free space, optionally with angular periodicity about z.
    Free {
        /// Sector angle of an angular periodic boundary about the z axis, degrees
        /// (must divide 360); absent for none.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sector_angle_deg: Option<f64>,
    },
    /// One flat wall.
    Plane {
        /// A point on the wall, m.
        point: [f64; 3],
        /// Normal pointing into the domain (normalised on load).
        normal: [f64; 3],
    },
    /// A box periodic in x over [0, lx) and in y over [0, ly), with a flat floor at z = 0.
    PeriodicBox {
        /// Period in x, m.
        lx: f64,
        /// Period in y, m.
        ly: f64,
        /// Height of the region particles are inserted into, m.
        height: f64,
    },
    /// The split-bottom shear cell (paper, section 2).
    ShearCell(ShearCell),
}

/// Split-bottom shear cell dimensions (paper, section 2; PARAMETERS.md).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShearCell {
    /// Inner (fixed) cylinder radius R_i, m.
    pub inner_radius: f64,
    /// Outer (rotating) cylinder radius R_o, m.
    pub outer_radius: f64,
    /// Split radius R_s of the bottom plate, m: r > R_s rotates.
    pub split_radius: f64,
    /// Rotation frequency f_rot of the outer part, 1/s.
    pub rotation_frequency: f64,
    /// Simulated sector, degrees (must divide 360; 360 is the full cell).
    pub sector_angle_deg: f64,
    /// Target filling height H after settling, m.
    pub fill_height: f64,
    /// Thickness of the wall particle layer, m.
    pub wall_thickness: f64,
    /// Height of the layer whose solid volume is inserted, m.
    pub insert_layer_height: f64,
    /// Packing fraction of the inserted layer.
    pub insert_packing_fraction: f64,
}

/// Particle properties.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Density, kg/m^3.
    pub density: f64,
    /// Size distribution.
    pub size: SizeDistribution,
    /// Number of mobile particles to insert (geometries that do not fix it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    /// Explicit particles (with `size.kind = "explicit"`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub list: Vec<ExplicitParticle>,
}

/// Size distribution of the particles.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SizeDistribution {
    /// Diameters uniform (by number) in [d_min, d_max].
    Uniform {
        /// Smallest diameter, m.
        d_min: f64,
        /// Largest diameter, m.
        d_max: f64,
    },
    /// Discrete diameters with number fractions.
    Bins {
        /// Diameters, m.
        diameters: Vec<f64>,
        /// Number fractions (normalised to sum 1).
        fractions: Vec<f64>,
    },
    /// The particles of `particles.list`.
    Explicit,
}

/// How an explicit particle moves.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum MotionSpec {
    /// Integrated from its forces.
    #[default]
    Free,
    /// Never moves.
    Fixed,
    /// Moves with its given velocity plus a rotation `omega_z` about z.
    Prescribed,
}

/// One explicit particle.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExplicitParticle {
    /// Id.
    pub id: u64,
    /// Diameter, m.
    pub diameter: f64,
    /// Position, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    #[serde(default)]
    pub spin: [f64; 3],
    /// Motion.
    #[serde(default)]
    pub motion: MotionSpec,
    /// Prescribed rotation rate about z, rad/s (`motion = "prescribed"`).
    #[serde(default)]
    pub omega_z: f64,
}

/// Contact laws.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Normal spring-dashpot.
    pub normal: NormalSpec,
    /// Tangential spring-dashpot with Coulomb limit.
    pub tangential: TangentialSpec,
    /// Liquid bridge law.
    #[serde(default)]
    pub bridge: BridgeSpec,
}

/// Normal law `f_n = k delta + gamma_0 d(delta)/dt`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NormalSpec {
    /// k, N/m.
    pub stiffness: f64,
    /// gamma_0, kg/s.
    pub damping: f64,
    /// Clip the normal force at zero (YADE's convention).
    #[serde(default)]
    pub clip_at_zero: bool,
}

/// Tangential law.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TangentialSpec {
    /// k_t, N/m.
    pub stiffness: f64,
    /// gamma_t, kg/s.
    pub damping: f64,
    /// mu_p.
    pub friction: f64,
    /// What the Coulomb limit bounds: `total` (spring plus dashpot,
    /// MercuryDPM, the default) or `spring` (the spring only, the dashpot
    /// added while sticking: LIGGGHTS and YADE).
    #[serde(default)]
    pub coulomb_limit: CoulombLimitSpec,
    /// Which normal force sets the limit: `repulsive` (`max(f_n, 0)`, the
    /// default: MercuryDPM, LIGGGHTS, YADE) or `magnitude` (`|f_n|`, so a
    /// contact pulled by its dashpot keeps friction: LAMMPS).
    #[serde(default)]
    pub normal_in_limit: NormalInLimitSpec,
    /// The lever arm of the relative tangential velocity at a contact:
    /// `contact_point` (r - delta/2, the default: MercuryDPM, LIGGGHTS,
    /// YADE) or `radius` (the full radii: LAMMPS' pair granular and wall).
    #[serde(default)]
    pub velocity_lever: LeverSpec,
    /// The lever arm of a wall contact's torque on the particle:
    /// `contact_point` (the default) or `radius` (LAMMPS' fix wall/gran).
    #[serde(default)]
    pub wall_torque_lever: LeverSpec,
}

/// A lever arm from a particle's centre.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LeverSpec {
    /// The contact point, r - delta/2.
    #[default]
    ContactPoint,
    /// The full radius r (LAMMPS 2021).
    Radius,
}

impl LeverSpec {
    fn engine(self) -> wetcell_engine::Lever {
        match self {
            LeverSpec::ContactPoint => wetcell_engine::Lever::ContactPoint,
            LeverSpec::Radius => wetcell_engine::Lever::Radius,
        }
    }
}

/// Which normal force sets the Coulomb limit.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum NormalInLimitSpec {
    /// `max(f_n, 0)`.
    #[default]
    Repulsive,
    /// `|f_n|` (LAMMPS 2021's pair granular).
    Magnitude,
}

/// What the Coulomb limit of the tangential force bounds.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CoulombLimitSpec {
    /// Spring plus dashpot (MercuryDPM, the paper's code).
    #[default]
    Total,
    /// The spring only; the dashpot is added while sticking and dropped
    /// while sliding (LIGGGHTS 3.8.0, YADE 2023.02a).
    Spring,
}

/// Effective radius convention of the bridge.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RadiusConvention {
    /// 2 r_i r_j / (r_i + r_j), the paper's eq. 3.
    #[default]
    Harmonic,
    /// r_i r_j / (r_i + r_j), MercuryDPM's 2015 kernel.
    Reduced,
}

/// Liquid bridge law.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
#[serde(tag = "law", rename_all = "snake_case")]
pub enum BridgeSpec {
    /// Dry.
    #[default]
    None,
    /// Willett (paper eqs. 2 to 4).
    Willett {
        /// gamma, N/m.
        surface_tension: f64,
        /// theta, degrees, in [0, 90).
        contact_angle_deg: f64,
        /// V_b with its unit, e.g. "14 nl".
        volume: String,
        /// Effective radius convention.
        #[serde(default)]
        radius: RadiusConvention,
    },
    /// LIGGGHTS' easo capillary law (for cross-code parity; see
    /// `wetcell_engine::EasoLaw`).
    Easo {
        /// gamma, N/m.
        surface_tension: f64,
        /// theta, degrees, in [0, 90).
        contact_angle_deg: f64,
        /// V_b with its unit, e.g. "20 nl".
        volume: String,
    },
    /// YADE's Willett_analytic law (for cross-code parity; see
    /// `wetcell_engine::WillettYadeLaw`).
    WillettYade {
        /// gamma, N/m.
        surface_tension: f64,
        /// theta, degrees, in [0, 90).
        contact_angle_deg: f64,
        /// V_b with its unit, e.g. "20 nl".
        volume: String,
    },
}

impl BridgeSpec {
    /// The volume text of a liquid law, to change it.
    fn volume_mut(&mut self) -> Option<&mut String> {
        match self {
            BridgeSpec::None => None,
            BridgeSpec::Willett { volume, .. }
            | BridgeSpec::Easo { volume, .. }
            | BridgeSpec::WillettYade { volume, .. } => Some(volume),
        }
    }

    /// Surface tension, contact angle (degrees) and volume text of a liquid law.
    pub fn liquid(&self) -> Option<(f64, f64, &str)> {
        match self {
            BridgeSpec::None => None,
            BridgeSpec::Willett {
                surface_tension,
                contact_angle_deg,
                volume,
                ..
            }
            | BridgeSpec::Easo {
                surface_tension,
                contact_angle_deg,
                volume,
            }
            | BridgeSpec::WillettYade {
                surface_tension,
                contact_angle_deg,
                volume,
            } => Some((*surface_tension, *contact_angle_deg, volume.as_str())),
        }
    }
}

/// Time integration.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Time step with its unit: "1.35e-5 s" or "0.02 t_c".
    pub step: String,
    /// Diameter of the particle pair whose contact time t_c is meant, m
    /// (default: the number-mean diameter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tc_diameter: Option<f64>,
    /// Simulated duration, s.
    pub duration: f64,
    /// Allow a time step above t_c/10 of the smallest pair.
    #[serde(default)]
    pub allow_large_step: bool,
}

/// Output intervals.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Interval of the time series (torque, counts), s.
    #[serde(default = "default_interval")]
    pub interval: f64,
    /// Interval of particle and contact snapshots, s.
    #[serde(default = "default_snapshot_interval")]
    pub snapshot_interval: f64,
}

fn default_interval() -> f64 {
    0.01
}
fn default_snapshot_interval() -> f64 {
    1.0
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            interval: default_interval(),
            snapshot_interval: default_snapshot_interval(),
        }
    }
}

/// Run settings.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Random seed of every random choice (packings, size draws).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Gravitational acceleration, m/s^2.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// Verlet skin, m (default: 0.1 of the smallest diameter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin: Option<f64>,
}

fn default_seed() -> u64 {
    1
}
fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            seed: default_seed(),
            gravity: default_gravity(),
            skin: None,
        }
    }
}

// Tagged tables (`kind = ...`, `law = ...`) are read by hand rather than by
// serde's internally tagged enums, which buffer their content and lose the
// name and line of a wrongly typed field. The variant's fields are read with
// their own path, which travels to `parse` inside the error message between
// two FIELD_MARKs.
const FIELD_MARK: char = '\u{1}';

fn variant_fields<T: serde::de::DeserializeOwned, E: serde::de::Error>(
    t: toml::Table,
) -> Result<T, E> {
    serde_path_to_error::deserialize(toml::Value::Table(t)).map_err(|e| {
        let path = e.path().to_string();
        E::custom(format!(
            "{FIELD_MARK}{path}{FIELD_MARK}{}",
            e.into_inner().message()
        ))
    })
}

fn take_tag<E: serde::de::Error>(
    t: &mut toml::Table,
    tag: &str,
    variants: &'static [&'static str],
) -> Result<String, E> {
    match t.remove(tag) {
        Some(toml::Value::String(s)) if variants.contains(&s.as_str()) => Ok(s),
        Some(toml::Value::String(s)) => Err(E::custom(format!(
            "{FIELD_MARK}{tag}{FIELD_MARK}unknown variant `{s}`, expected one of {}",
            variants
                .iter()
                .map(|v| format!("`{v}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ))),
        Some(v) => Err(E::custom(format!(
            "{FIELD_MARK}{tag}{FIELD_MARK}invalid type: {}, expected a string",
            v.type_str()
        ))),
        None => Err(E::custom(format!("missing field `{tag}`"))),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FreeFields {
    #[serde(default)]
    sector_angle_deg: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlaneFields {
    point: [f64; 3],
    normal: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxFields {
    lx: f64,
    ly: f64,
    height: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

impl<'de> Deserialize<'de> for Geometry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut t = toml::Table::deserialize(d)?;
        let kind = take_tag(
            &mut t,
            "kind",
            &["free", "plane", "periodic_box", "shear_cell"],
        )?;
        Ok(match kind.as_str() {
            "free" => {
                let f: FreeFields = variant_fields(t)?;
                Geometry::Free {
                    sector_angle_deg: f.sector_angle_deg,
                }
            }
            "plane" => {
                let f: PlaneFields = variant_fields(t)?;
                Geometry::Plane {
                    point: f.point,
                    normal: f.normal,
                }
            }
            "periodic_box" => {
                let f: BoxFields = variant_fields(t)?;
                Geometry::PeriodicBox {
                    lx: f.lx,
                    ly: f.ly,
                    height: f.height,
                }
            }
            _ => Geometry::ShearCell(variant_fields(t)?),
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UniformFields {
    d_min: f64,
    d_max: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BinsFields {
    diameters: Vec<f64>,
    fractions: Vec<f64>,
}

impl<'de> Deserialize<'de> for SizeDistribution {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut t = toml::Table::deserialize(d)?;
        let kind = take_tag(&mut t, "kind", &["uniform", "bins", "explicit"])?;
        Ok(match kind.as_str() {
            "uniform" => {
                let f: UniformFields = variant_fields(t)?;
                SizeDistribution::Uniform {
                    d_min: f.d_min,
                    d_max: f.d_max,
                }
            }
            "bins" => {
                let f: BinsFields = variant_fields(t)?;
                SizeDistribution::Bins {
                    diameters: f.diameters,
                    fractions: f.fractions,
                }
            }
            _ => {
                let _: Empty = variant_fields(t)?;
                SizeDistribution::Explicit
            }
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WillettFields {
    surface_tension: f64,
    contact_angle_deg: f64,
    volume: String,
    #[serde(default)]
    radius: RadiusConvention,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EasoFields {
    surface_tension: f64,
    contact_angle_deg: f64,
    volume: String,
}

impl<'de> Deserialize<'de> for BridgeSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut t = toml::Table::deserialize(d)?;
        let law = take_tag(&mut t, "law", &["none", "willett", "easo", "willett_yade"])?;
        Ok(match law.as_str() {
            "none" => {
                let _: Empty = variant_fields(t)?;
                BridgeSpec::None
            }
            "easo" => {
                let f: EasoFields = variant_fields(t)?;
                BridgeSpec::Easo {
                    surface_tension: f.surface_tension,
                    contact_angle_deg: f.contact_angle_deg,
                    volume: f.volume,
                }
            }
            "willett_yade" => {
                let f: EasoFields = variant_fields(t)?;
                BridgeSpec::WillettYade {
                    surface_tension: f.surface_tension,
                    contact_angle_deg: f.contact_angle_deg,
                    volume: f.volume,
                }
            }
            _ => {
                let f: WillettFields = variant_fields(t)?;
                BridgeSpec::Willett {
                    surface_tension: f.surface_tension,
                    contact_angle_deg: f.contact_angle_deg,
                    volume: f.volume,
                    radius: f.radius,
                }
            }
        })
    }
}

/// One problem found in a case file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// File name (or `profile NAME`).
    pub file: String,
    /// Line, 1-based (0 if unknown).
    pub line: usize,
    /// Column, 1-based (0 if unknown).
    pub column: usize,
    /// Dotted field path, e.g. `contact.normal.stiffness`.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            // Not from a file's text (a CLI flag, a case built in code).
            write!(f, "{}: ", self.file)?;
        } else {
            write!(f, "{}:{}:{}: ", self.file, self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, "field `{}`: ", self.field)?;
        }
        write!(f, "{}", self.message)
    }
}

/// A case file that could not be read or is invalid.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("cannot read case file {file}: {source}")]
    Io {
        /// Path.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// One or more problems in the file.
    #[error("{}", .0.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Diagnostic>),
}

impl CaseError {
    /// The diagnostics (empty for I/O errors).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            CaseError::Invalid(d) => d,
            CaseError::Io { .. } => &[],
        }
    }
}

/// A validated case with every derived quantity resolved to SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// The case as written.
    pub spec: CaseFile,
    /// Where it came from (file path or `profile NAME`).
    pub origin: String,
    /// Time step, s.
    pub dt: f64,
    /// Contact time t_c of the reference pair (diameter `tc_diameter`), s.
    pub t_c: f64,
    /// Diameter of the t_c reference pair, m.
    pub tc_diameter: f64,
    /// Contact time of the smallest pair, s.
    pub t_c_min: f64,
    /// Bridge volume, m^3 (0 when dry).
    pub bridge_volume: f64,
    /// Smallest diameter, m.
    pub d_min: f64,
    /// Largest diameter, m.
    pub d_max: f64,
    /// Number-mean diameter, m.
    pub d_mean: f64,
    /// Verlet skin, m.
    pub skin: f64,
}

/// A path segment into the TOML document.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => {
                let _ = write!(s, "[{i}]");
            }
        }
    }
    s
}

/// Locates fields of the source text for diagnostics.
struct Locator<'a> {
    file: &'a str,
    text: &'a str,
    doc: Option<toml_edit::ImDocument<&'a str>>,
}

impl<'a> Locator<'a> {
    fn new(file: &'a str, text: &'a str) -> Self {
        Locator {
            file,
            text,
            doc: toml_edit::ImDocument::parse(text).ok(),
        }
    }

    fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rfind('\n').map(|p| offset - p).unwrap_or(offset + 1);
        (line, col)
    }

    /// Span of the deepest existing item along `path`: the value itself when
    /// the whole path exists, else the key of the deepest table found.
    fn span(&self, path: &[Seg]) -> Option<std::ops::Range<usize>> {
        let doc = self.doc.as_ref()?;
        walk(doc.as_item(), path, None)
    }

    fn diag(&self, path: &[Seg], message: impl Into<String>) -> Diagnostic {
        let (line, column) = self
            .span(path)
            .map(|s| self.line_col(s.start))
            .unwrap_or((0, 0));
        Diagnostic {
            file: self.file.to_string(),
            line,
            column,
            field: path_string(path),
            message: message.into(),
        }
    }
}

fn walk(
    item: &toml_edit::Item,
    path: &[Seg],
    best: Option<std::ops::Range<usize>>,
) -> Option<std::ops::Range<usize>> {
    let Some((seg, rest)) = path.split_first() else {
        return item.span().filter(|_| item.is_value()).or(best);
    };
    match seg {
        Seg::Key(k) => {
            let Some((key, it)) = item.as_table_like().and_then(|t| t.get_key_value(k)) else {
                return best;
            };
            walk(it, rest, key.span().or(best))
        }
        Seg::Index(i) => match item {
            toml_edit::Item::ArrayOfTables(a) => match a.get(*i) {
                Some(t) => walk(&toml_edit::Item::Table(t.clone()), rest, t.span().or(best)),
                None => best,
            },
            toml_edit::Item::Value(toml_edit::Value::Array(a)) => match a.get(*i) {
                Some(v) => walk(&toml_edit::Item::Value(v.clone()), rest, v.span().or(best)),
                None => best,
            },
            _ => best,
        },
    }
}

/// Parse and validate a case file from disk.
pub fn load_file(path: &Path) -> Result<Case, CaseError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
        file: file.clone(),
        source,
    })?;
    parse(&file, &text)
}

/// Parse and validate case text; `file` names it in diagnostics.
pub fn parse(file: &str, text: &str) -> Result<Case, CaseError> {
    if let Err(e) = toml_edit::ImDocument::parse(text) {
        let loc = Locator::new(file, text);
        let (line, column) = e.span().map(|s| loc.line_col(s.start)).unwrap_or((0, 0));
        return Err(CaseError::Invalid(vec![Diagnostic {
            file: file.to_string(),
            line,
            column,
            field: String::new(),
            message: format!("invalid TOML: {}", e.message().trim().replace('\n', " ")),
        }]));
    }
    let loc = Locator::new(file, text);
    let de = toml::Deserializer::new(text);
    let spec: CaseFile =
        match serde_path_to_error::deserialize(de) {
            Ok(s) => s,
            Err(e) => {
                let path: Vec<Seg> = e
                    .path()
                    .iter()
                    .filter_map(|s| match s {
                        serde_path_to_error::Segment::Map { key } => Some(Seg::Key(key.clone())),
                        serde_path_to_error::Segment::Seq { index } => Some(Seg::Index(*index)),
                        _ => None,
                    })
                    .collect();
                let mut path = path;
                let inner = e.into_inner();
                let mut message = inner.message().trim().to_string();
                let mut span = inner.span();
                // A field of a tagged table: its own path came in the message.
                if let Some(rest) = message.strip_prefix(FIELD_MARK) {
                    if let Some((sub, msg)) = rest.split_once(FIELD_MARK) {
                        path.extend(sub.split('.').filter(|s| !s.is_empty() && *s != "?").map(
                            |s| {
                                s.parse::<usize>()
                                    .map(Seg::Index)
                                    .unwrap_or_else(|_| Seg::Key(s.to_string()))
                            },
                        ));
                        message = msg.to_string();
                        span = loc.span(&path);
                    }
                }
                let (line, column) = match span {
                    Some(s) => loc.line_col(s.start),
                    None => loc
                        .span(&path)
                        .map(|s| loc.line_col(s.start))
                        .unwrap_or((0, 0)),
                };
                return Err(CaseError::Invalid(vec![Diagnostic {
                    file: file.to_string(),
                    line,
                    column,
                    field: path_string(&path),
                    message: explain_serde(&message),
                }]));
            }
        };
    validate(spec, &loc)
}

/// Make serde's messages name what a case file expects.
fn explain_serde(msg: &str) -> String {
    msg.replace("expected f64", "expected a number")
        .replace("expected u64", "expected a non-negative integer")
}

fn key(k: &str) -> Seg {
    Seg::Key(k.to_string())
}

fn p(parts: &[&str]) -> Vec<Seg> {
    parts.iter().map(|s| key(s)).collect()
}

fn validate(spec: CaseFile, loc: &Locator) -> Result<Case, CaseError> {
    let mut errs: Vec<Diagnostic> = Vec::new();
    let positive = |errs: &mut Vec<Diagnostic>, path: Vec<Seg>, v: f64, what: &str| {
        if !(v.is_finite() && v > 0.0) {
            errs.push(loc.diag(
                &path,
                format!("{what} must be a positive number, got {}", fmt_num(v)),
            ));
        }
    };
    let non_negative = |errs: &mut Vec<Diagnostic>, path: Vec<Seg>, v: f64, what: &str| {
        if !(v.is_finite() && v >= 0.0) {
            errs.push(loc.diag(
                &path,
                format!("{what} must be zero or positive, got {}", fmt_num(v)),
            ));
        }
    };
    if !wetcell_adapters::quote::is_safe_name(&spec.name) {
        errs.push(loc.diag(
            &[key("name")],
            format!(
                "name {:?} must be 1 to 64 ASCII letters, digits, spaces and `_ - . +`, not starting with `.` or `-` (it becomes file names and a comment of other codes' inputs)",
                spec.name
            ),
        ));
    }
    let check_sector = |errs: &mut Vec<Diagnostic>, path: Vec<Seg>, deg: f64| {
        let n = 360.0 / deg;
        if !(deg.is_finite() && deg > 0.0 && deg <= 360.0 && (n - n.round()).abs() < 1e-9) {
            errs.push(loc.diag(
                &path,
                format!(
                    "sector angle must divide 360 degrees (360/n for a whole n), got {}",
                    fmt_num(deg)
                ),
            ));
        }
    };

    // Geometry.
    match &spec.geometry {
        Geometry::Free { sector_angle_deg } => {
            if let Some(a) = sector_angle_deg {
                check_sector(&mut errs, p(&["geometry", "sector_angle_deg"]), *a);
            }
        }
        Geometry::Plane { normal, point } => {
            let n = normal.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(n.is_finite() && n > 0.0) {
                errs.push(loc.diag(
                    &p(&["geometry", "normal"]),
                    "plane normal must be a non-zero vector",
                ));
            }
            if !point.iter().all(|x| x.is_finite()) {
                errs.push(loc.diag(&p(&["geometry", "point"]), "plane point must be finite"));
            }
        }
        Geometry::PeriodicBox { lx, ly, height } => {
            positive(&mut errs, p(&["geometry", "lx"]), *lx, "period lx");
            positive(&mut errs, p(&["geometry", "ly"]), *ly, "period ly");
            positive(
                &mut errs,
                p(&["geometry", "height"]),
                *height,
                "insertion height",
            );
        }
        Geometry::ShearCell(c) => {
            let g = |f: &str| p(&["geometry", f]);
            positive(&mut errs, g("inner_radius"), c.inner_radius, "inner radius");
            positive(&mut errs, g("outer_radius"), c.outer_radius, "outer radius");
            positive(&mut errs, g("split_radius"), c.split_radius, "split radius");
            non_negative(
                &mut errs,
                g("rotation_frequency"),
                c.rotation_frequency,
                "rotation frequency",
            );
            check_sector(&mut errs, g("sector_angle_deg"), c.sector_angle_deg);
            positive(&mut errs, g("fill_height"), c.fill_height, "filling height");
            positive(
                &mut errs,
                g("wall_thickness"),
                c.wall_thickness,
                "wall thickness",
            );
            positive(
                &mut errs,
                g("insert_layer_height"),
                c.insert_layer_height,
                "insertion layer height",
            );
            if !(c.insert_packing_fraction > 0.0 && c.insert_packing_fraction < 0.75) {
                errs.push(loc.diag(
                    &g("insert_packing_fraction"),
                    format!(
                        "packing fraction must lie in (0, 0.75), got {}",
                        fmt_num(c.insert_packing_fraction)
                    ),
                ));
            }
            if !(c.inner_radius < c.split_radius && c.split_radius < c.outer_radius) {
                errs.push(loc.diag(
                    &g("split_radius"),
                    format!(
                        "radii must satisfy inner < split < outer, got {} < {} < {}",
                        fmt_num(c.inner_radius),
                        fmt_num(c.split_radius),
                        fmt_num(c.outer_radius)
                    ),
                ));
            }
        }
    }

    // Particles.
    let ps = &spec.particles;
    positive(
        &mut errs,
        p(&["particles", "density"]),
        ps.density,
        "density",
    );
    let mut diameters: Vec<(f64, f64)> = Vec::new(); // (diameter, weight)
    match &ps.size {
        SizeDistribution::Uniform { d_min, d_max } => {
            positive(
                &mut errs,
                p(&["particles", "size", "d_min"]),
                *d_min,
                "d_min",
            );
            positive(
                &mut errs,
                p(&["particles", "size", "d_max"]),
                *d_max,
                "d_max",
            );
            if d_min > d_max {
                errs.push(loc.diag(
                    &p(&["particles", "size", "d_min"]),
                    format!(
                        "d_min must not exceed d_max, got d_min = {} > d_max = {}",
                        fmt_num(*d_min),
                        fmt_num(*d_max)
                    ),
                ));
            }
            diameters.push((*d_min, 0.5));
            diameters.push((*d_max, 0.5));
        }
        SizeDistribution::Bins {
            diameters: d,
            fractions,
        } => {
            if d.is_empty() {
                errs.push(loc.diag(
                    &p(&["particles", "size", "diameters"]),
                    "at least one diameter is needed",
                ));
            }
            if d.len() != fractions.len() {
                errs.push(loc.diag(
                    &p(&["particles", "size", "fractions"]),
                    format!(
                        "one fraction per diameter expected: {} diameters, {} fractions",
                        d.len(),
                        fractions.len()
                    ),
                ));
            }
            for (k, v) in d.iter().enumerate() {
                let mut path = p(&["particles", "size", "diameters"]);
                path.push(Seg::Index(k));
                positive(&mut errs, path, *v, "diameter");
            }
            for (k, v) in fractions.iter().enumerate() {
                let mut path = p(&["particles", "size", "fractions"]);
                path.push(Seg::Index(k));
                positive(&mut errs, path, *v, "number fraction");
            }
            let total: f64 = fractions.iter().sum();
            for (dd, f) in d.iter().zip(fractions) {
                diameters.push((*dd, f / total));
            }
        }
        SizeDistribution::Explicit => {
            if ps.list.is_empty() {
                errs.push(loc.diag(
                    &p(&["particles", "list"]),
                    "size kind \"explicit\" needs at least one [[particles.list]] entry",
                ));
            }
            let mut seen = std::collections::BTreeMap::new();
            for (k, e) in ps.list.iter().enumerate() {
                let f = |name: &str| vec![key("particles"), key("list"), Seg::Index(k), key(name)];
                positive(&mut errs, f("diameter"), e.diameter, "diameter");
                if let Some(prev) = seen.insert(e.id, k) {
                    errs.push(loc.diag(
                        &f("id"),
                        format!("id {} is used twice (entries {prev} and {k})", e.id),
                    ));
                }
                for (name, v) in [
                    ("position", e.position),
                    ("velocity", e.velocity),
                    ("spin", e.spin),
                ] {
                    if !v.iter().all(|x| x.is_finite()) {
                        errs.push(loc.diag(&f(name), format!("{name} must be finite")));
                    }
                }
                if e.omega_z != 0.0 && e.motion != MotionSpec::Prescribed {
                    errs.push(loc.diag(&f("omega_z"), "omega_z needs motion = \"prescribed\""));
                }
                diameters.push((e.diameter, 1.0 / ps.list.len() as f64));
            }
        }
    }
    if !matches!(ps.size, SizeDistribution::Explicit) && !ps.list.is_empty() {
        errs.push(loc.diag(
            &p(&["particles", "list"]),
            "explicit particles given, but particles.size.kind is not \"explicit\"",
        ));
    }
    if let Some(0) = ps.count {
        errs.push(loc.diag(&p(&["particles", "count"]), "count must be at least 1"));
    }

    // Contact laws.
    let c = &spec.contact;
    positive(
        &mut errs,
        p(&["contact", "normal", "stiffness"]),
        c.normal.stiffness,
        "normal stiffness",
    );
    non_negative(
        &mut errs,
        p(&["contact", "normal", "damping"]),
        c.normal.damping,
        "normal damping",
    );
    non_negative(
        &mut errs,
        p(&["contact", "tangential", "stiffness"]),
        c.tangential.stiffness,
        "tangential stiffness",
    );
    non_negative(
        &mut errs,
        p(&["contact", "tangential", "damping"]),
        c.tangential.damping,
        "tangential damping",
    );
    non_negative(
        &mut errs,
        p(&["contact", "tangential", "friction"]),
        c.tangential.friction,
        "friction coefficient",
    );
    let mut bridge_volume = 0.0;
    if let Some((surface_tension, contact_angle_deg, volume)) = c.bridge.liquid() {
        let (surface_tension, contact_angle_deg) = (&surface_tension, &contact_angle_deg);
        positive(
            &mut errs,
            p(&["contact", "bridge", "surface_tension"]),
            *surface_tension,
            "surface tension",
        );
        if !(*contact_angle_deg >= 0.0 && *contact_angle_deg < 90.0) {
            errs.push(loc.diag(
                &p(&["contact", "bridge", "contact_angle_deg"]),
                format!(
                    "contact angle must lie in [0, 90) degrees, got {}",
                    fmt_num(*contact_angle_deg)
                ),
            ));
        }
        match units::parse_volume(volume) {
            Ok(v) if v >= 0.0 && v.is_finite() => bridge_volume = v,
            Ok(v) => errs.push(loc.diag(
                &p(&["contact", "bridge", "volume"]),
                format!(
                    "bridge volume must be zero or positive, got {} m^3",
                    fmt_num(v)
                ),
            )),
            Err(m) => errs.push(loc.diag(&p(&["contact", "bridge", "volume"]), m)),
        }
    }

    // Time.
    let t = &spec.time;
    non_negative(&mut errs, p(&["time", "duration"]), t.duration, "duration");
    let (d_min, d_max, d_mean) = if diameters.is_empty() {
        (f64::NAN, f64::NAN, f64::NAN)
    } else {
        let lo = diameters.iter().map(|d| d.0).fold(f64::INFINITY, f64::min);
        let hi = diameters.iter().map(|d| d.0).fold(0.0, f64::max);
        let mean = diameters.iter().map(|d| d.0 * d.1).sum::<f64>();
        (lo, hi, mean)
    };
    if let Some(d) = t.tc_diameter {
        positive(
            &mut errs,
            p(&["time", "tc_diameter"]),
            d,
            "t_c reference diameter",
        );
    }
    let tc_diameter = t.tc_diameter.unwrap_or(d_mean);
    let pair_tc = |d: f64| -> f64 {
        let m = ps.density * std::f64::consts::PI / 6.0 * d.powi(3);
        let law = wetcell_engine::NormalLaw {
            stiffness: c.normal.stiffness,
            damping: c.normal.damping,
            clip_at_zero: false,
        };
        law.contact_time(0.5 * m).unwrap_or(f64::NAN)
    };
    let t_c = pair_tc(tc_diameter);
    let t_c_min = pair_tc(d_min);
    let mut dt = f64::NAN;
    match units::parse_step(&t.step) {
        Ok(Step::Seconds(s)) => dt = s,
        Ok(Step::OfContactTime(f)) => dt = f * t_c,
        Err(m) => errs.push(loc.diag(&p(&["time", "step"]), m)),
    }
    if errs.is_empty() {
        if !(dt.is_finite() && dt > 0.0) {
            errs.push(loc.diag(
                &p(&["time", "step"]),
                format!("time step must be positive, got {} s", fmt_num(dt)),
            ));
        } else if !t.allow_large_step && dt > t_c_min / 10.0 {
            errs.push(loc.diag(
                &p(&["time", "step"]),
                format!(
                    "time step {} s is above t_c/10 = {} s of the smallest pair (d = {} m); \
                     use a smaller step or set time.allow_large_step = true",
                    fmt_num(dt),
                    fmt_num(t_c_min / 10.0),
                    fmt_num(d_min)
                ),
            ));
        }
    }

    // Output and run.
    positive(
        &mut errs,
        p(&["output", "interval"]),
        spec.output.interval,
        "output interval",
    );
    positive(
        &mut errs,
        p(&["output", "snapshot_interval"]),
        spec.output.snapshot_interval,
        "snapshot interval",
    );
    if !spec.run.gravity.iter().all(|x| x.is_finite()) {
        errs.push(loc.diag(&p(&["run", "gravity"]), "gravity must be finite"));
    }
    if let Some(s) = spec.run.skin {
        positive(&mut errs, p(&["run", "skin"]), s, "skin");
    }
    if !errs.is_empty() {
        return Err(CaseError::Invalid(errs));
    }
    let skin = spec.run.skin.unwrap_or(0.1 * d_min);
    let case = Case {
        origin: loc.file.to_string(),
        dt,
        t_c,
        tc_diameter,
        t_c_min,
        bridge_volume,
        d_min,
        d_max,
        d_mean,
        skin,
        spec,
    };
    let errs = limits::check(&case, loc);
    if !errs.is_empty() {
        return Err(CaseError::Invalid(errs));
    }
    Ok(case)
}

impl Case {
    /// The engine's contact laws of this case.
    pub fn laws(&self) -> wetcell_engine::ContactLaws {
        let c = &self.spec.contact;
        wetcell_engine::ContactLaws {
            normal: wetcell_engine::NormalLaw {
                stiffness: c.normal.stiffness,
                damping: c.normal.damping,
                clip_at_zero: c.normal.clip_at_zero,
            },
            tangential: wetcell_engine::TangentialLaw {
                stiffness: c.tangential.stiffness,
                damping: c.tangential.damping,
                friction: c.tangential.friction,
                limit: match c.tangential.coulomb_limit {
                    CoulombLimitSpec::Total => wetcell_engine::CoulombLimit::Total,
                    CoulombLimitSpec::Spring => wetcell_engine::CoulombLimit::Spring,
                },
                normal_in_limit: match c.tangential.normal_in_limit {
                    NormalInLimitSpec::Repulsive => wetcell_engine::NormalInLimit::Repulsive,
                    NormalInLimitSpec::Magnitude => wetcell_engine::NormalInLimit::Magnitude,
                },
                velocity_lever: c.tangential.velocity_lever.engine(),
                wall_torque_lever: c.tangential.wall_torque_lever.engine(),
            },
            bridge: match &c.bridge {
                BridgeSpec::None => wetcell_engine::BridgeLaw::None,
                BridgeSpec::Willett {
                    surface_tension,
                    contact_angle_deg,
                    radius,
                    ..
                } => wetcell_engine::BridgeLaw::Willett(wetcell_engine::WillettLaw {
                    surface_tension: *surface_tension,
                    contact_angle: contact_angle_deg.to_radians(),
                    volume: self.bridge_volume,
                    radius: match radius {
                        RadiusConvention::Harmonic => wetcell_engine::BridgeRadius::Harmonic,
                        RadiusConvention::Reduced => wetcell_engine::BridgeRadius::Reduced,
                    },
                }),
                BridgeSpec::Easo {
                    surface_tension,
                    contact_angle_deg,
                    ..
                } => wetcell_engine::BridgeLaw::Easo(wetcell_engine::EasoLaw {
                    surface_tension: *surface_tension,
                    contact_angle: contact_angle_deg.to_radians(),
                    volume: self.bridge_volume,
                }),
                BridgeSpec::WillettYade {
                    surface_tension,
                    contact_angle_deg,
                    ..
                } => wetcell_engine::BridgeLaw::WillettYade(wetcell_engine::WillettYadeLaw {
                    surface_tension: *surface_tension,
                    contact_angle: contact_angle_deg.to_radians(),
                    volume: self.bridge_volume,
                    min_radius: 0.5 * self.d_min,
                }),
            },
        }
    }

    /// Number of steps of the run's duration.
    pub fn steps(&self) -> u64 {
        (self.spec.time.duration / self.dt).round() as u64
    }

    /// The fully resolved case as TOML, every value with its unit in a comment.
    /// Parsing this text gives back the same case.
    pub fn to_toml(&self) -> String {
        let s = &self.spec;
        let mut w = TomlWriter::default();
        w.comment(&format!(
            "wetcell case, fully resolved from {}",
            self.origin
        ));
        w.comment("SI units: m, kg, s, N; angles in degrees; volume and step carry their unit.");
        w.kv("name", &toml_str(&s.name), "");
        w.kv("description", &toml_str(&s.description), "");
        w.table("geometry");
        match &s.geometry {
            Geometry::Free { sector_angle_deg } => {
                w.kv("kind", "\"free\"", "free space");
                if let Some(a) = sector_angle_deg {
                    w.kv(
                        "sector_angle_deg",
                        &fmt_num(*a),
                        "deg, angular periodicity about z",
                    );
                }
            }
            Geometry::Plane { point, normal } => {
                w.kv("kind", "\"plane\"", "one flat wall");
                w.kv("point", &vec3(point), "m");
                w.kv("normal", &vec3(normal), "unit vector into the domain");
            }
            Geometry::PeriodicBox { lx, ly, height } => {
                w.kv(
                    "kind",
                    "\"periodic_box\"",
                    "periodic in x and y, floor at z = 0",
                );
                w.kv("lx", &fmt_num(*lx), "m");
                w.kv("ly", &fmt_num(*ly), "m");
                w.kv("height", &fmt_num(*height), "m, insertion region");
            }
            Geometry::ShearCell(c) => {
                w.kv("kind", "\"shear_cell\"", "split-bottom shear cell");
                w.kv("inner_radius", &fmt_num(c.inner_radius), "m, R_i (fixed)");
                w.kv(
                    "outer_radius",
                    &fmt_num(c.outer_radius),
                    "m, R_o (rotating)",
                );
                w.kv("split_radius", &fmt_num(c.split_radius), "m, R_s");
                w.kv(
                    "rotation_frequency",
                    &fmt_num(c.rotation_frequency),
                    "1/s, f_rot",
                );
                w.kv("sector_angle_deg", &fmt_num(c.sector_angle_deg), "deg");
                w.kv("fill_height", &fmt_num(c.fill_height), "m, H");
                w.kv(
                    "wall_thickness",
                    &fmt_num(c.wall_thickness),
                    "m, wall particle layer",
                );
                w.kv("insert_layer_height", &fmt_num(c.insert_layer_height), "m");
                w.kv(
                    "insert_packing_fraction",
                    &fmt_num(c.insert_packing_fraction),
                    "-",
                );
            }
        }
        w.table("particles");
        w.kv("density", &fmt_num(s.particles.density), "kg/m^3");
        if let Some(n) = s.particles.count {
            w.kv("count", &n.to_string(), "mobile particles");
        }
        w.table("particles.size");
        match &s.particles.size {
            SizeDistribution::Uniform { d_min, d_max } => {
                w.kv("kind", "\"uniform\"", "uniform in diameter (by number)");
                w.kv("d_min", &fmt_num(*d_min), "m");
                w.kv("d_max", &fmt_num(*d_max), "m");
            }
            SizeDistribution::Bins {
                diameters,
                fractions,
            } => {
                w.kv("kind", "\"bins\"", "");
                w.kv("diameters", &list(diameters), "m");
                w.kv("fractions", &list(fractions), "number fractions");
            }
            SizeDistribution::Explicit => w.kv("kind", "\"explicit\"", "see [[particles.list]]"),
        }
        for e in &s.particles.list {
            w.array_table("particles.list");
            w.kv("id", &e.id.to_string(), "");
            w.kv("diameter", &fmt_num(e.diameter), "m");
            w.kv("position", &vec3(&e.position), "m");
            w.kv("velocity", &vec3(&e.velocity), "m/s");
            w.kv("spin", &vec3(&e.spin), "rad/s");
            let m = match e.motion {
                MotionSpec::Free => "\"free\"",
                MotionSpec::Fixed => "\"fixed\"",
                MotionSpec::Prescribed => "\"prescribed\"",
            };
            w.kv("motion", m, "");
            if e.motion == MotionSpec::Prescribed {
                w.kv("omega_z", &fmt_num(e.omega_z), "rad/s");
            }
        }
        let c = &s.contact;
        w.table("contact.normal");
        w.kv("stiffness", &fmt_num(c.normal.stiffness), "N/m, k");
        w.kv("damping", &fmt_num(c.normal.damping), "kg/s, gamma_0");
        w.kv("clip_at_zero", &c.normal.clip_at_zero.to_string(), "");
        w.table("contact.tangential");
        w.kv("stiffness", &fmt_num(c.tangential.stiffness), "N/m, k_t");
        w.kv("damping", &fmt_num(c.tangential.damping), "kg/s, gamma_t");
        w.kv("friction", &fmt_num(c.tangential.friction), "-, mu_p");
        w.kv(
            "coulomb_limit",
            match c.tangential.coulomb_limit {
                CoulombLimitSpec::Total => "\"total\"",
                CoulombLimitSpec::Spring => "\"spring\"",
            },
            "what mu_p bounds: total (MercuryDPM) or spring (LIGGGHTS, YADE)",
        );
        // Written only when not the default, so that the TOML (and the run
        // keys hashed from it) of every case without it stays as it was.
        if c.tangential.normal_in_limit == NormalInLimitSpec::Magnitude {
            w.kv(
                "normal_in_limit",
                "\"magnitude\"",
                "the limit from |f_n| (LAMMPS), not max(f_n, 0)",
            );
        }
        if c.tangential.velocity_lever == LeverSpec::Radius {
            w.kv(
                "velocity_lever",
                "\"radius\"",
                "relative tangential velocity with the full radii (LAMMPS), not r - delta/2",
            );
        }
        if c.tangential.wall_torque_lever == LeverSpec::Radius {
            w.kv(
                "wall_torque_lever",
                "\"radius\"",
                "wall torque with the full radius (LAMMPS' fix wall/gran), not r - delta/2",
            );
        }
        w.table("contact.bridge");
        match &c.bridge {
            BridgeSpec::None => w.kv("law", "\"none\"", "dry"),
            BridgeSpec::Easo {
                surface_tension,
                contact_angle_deg,
                ..
            }
            | BridgeSpec::WillettYade {
                surface_tension,
                contact_angle_deg,
                ..
            } => {
                if matches!(c.bridge, BridgeSpec::Easo { .. }) {
                    w.kv(
                        "law",
                        "\"easo\"",
                        "LIGGGHTS' easo capillary law (cross-code parity)",
                    );
                } else {
                    w.kv(
                        "law",
                        "\"willett_yade\"",
                        "YADE's Willett_analytic law (cross-code parity)",
                    );
                }
                w.kv("surface_tension", &fmt_num(*surface_tension), "N/m, gamma");
                w.kv(
                    "contact_angle_deg",
                    &fmt_num(*contact_angle_deg),
                    "deg, theta",
                );
                w.kv(
                    "volume",
                    &toml_str(&format!("{} m^3", fmt_num(self.bridge_volume))),
                    &format!("V_b = {}", units::format_volume_nl(self.bridge_volume)),
                );
            }
            BridgeSpec::Willett {
                surface_tension,
                contact_angle_deg,
                radius,
                ..
            } => {
                w.kv("law", "\"willett\"", "paper eqs. 2-4");
                w.kv("surface_tension", &fmt_num(*surface_tension), "N/m, gamma");
                w.kv(
                    "contact_angle_deg",
                    &fmt_num(*contact_angle_deg),
                    "deg, theta",
                );
                w.kv(
                    "volume",
                    &toml_str(&format!("{} m^3", fmt_num(self.bridge_volume))),
                    &format!(
                        "V_b = {}; rupture distance S_c = {} m",
                        units::format_volume_nl(self.bridge_volume),
                        fmt_num(self.laws().bridge.rupture_distance())
                    ),
                );
                let r = match radius {
                    RadiusConvention::Harmonic => "\"harmonic\"",
                    RadiusConvention::Reduced => "\"reduced\"",
                };
                w.kv(
                    "radius",
                    r,
                    "harmonic = 2 r_i r_j/(r_i+r_j) (eq. 3); reduced = r_i r_j/(r_i+r_j)",
                );
            }
        }
        w.table("time");
        w.kv(
            "step",
            &toml_str(&format!("{} s", fmt_num(self.dt))),
            &format!("= {} t_c", fmt_num(self.dt / self.t_c)),
        );
        w.kv(
            "tc_diameter",
            &fmt_num(self.tc_diameter),
            &format!("m; t_c = {} s", fmt_num(self.t_c)),
        );
        w.kv(
            "duration",
            &fmt_num(s.time.duration),
            &format!("s; {} steps", self.steps()),
        );
        w.kv(
            "allow_large_step",
            &s.time.allow_large_step.to_string(),
            &format!("t_c of the smallest pair = {} s", fmt_num(self.t_c_min)),
        );
        w.table("output");
        w.kv("interval", &fmt_num(s.output.interval), "s, time series");
        w.kv(
            "snapshot_interval",
            &fmt_num(s.output.snapshot_interval),
            "s, snapshots",
        );
        w.table("run");
        w.kv("seed", &s.run.seed.to_string(), "");
        w.kv("gravity", &vec3(&s.run.gravity), "m/s^2");
        w.kv("skin", &fmt_num(self.skin), "m, Verlet skin");
        w.finish()
    }
}

#[derive(Default)]
struct TomlWriter {
    out: String,
}

impl TomlWriter {
    fn comment(&mut self, c: &str) {
        let _ = writeln!(self.out, "# {c}");
    }
    fn table(&mut self, name: &str) {
        let _ = writeln!(self.out, "\n[{name}]");
    }
    fn array_table(&mut self, name: &str) {
        let _ = writeln!(self.out, "\n[[{name}]]");
    }
    fn kv(&mut self, k: &str, v: &str, comment: &str) {
        if comment.is_empty() {
            let _ = writeln!(self.out, "{k} = {v}");
        } else {
            let _ = writeln!(self.out, "{k} = {v}  # {comment}");
        }
    }
    fn finish(self) -> String {
        self.out
    }
}

fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn vec3(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", fmt_num(v[0]), fmt_num(v[1]), fmt_num(v[2]))
}

fn list(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ")
    )
}

impl Case {
    /// The case with a run's own bridge volume (m^3) and duration (s), as
    /// given by CLI flags, checked as the case file's fields are: a flag
    /// goes through the same checks as the field it overrides. `flags` names
    /// the flags in the errors (e.g. `--vb 14nl`).
    pub fn with_run(
        &self,
        volume_m3: f64,
        duration_s: f64,
        flags: &str,
    ) -> Result<Case, CaseError> {
        let mut spec = self.spec.clone();
        match spec.contact.bridge.volume_mut() {
            Some(v) => *v = format!("{} m^3", fmt_num(volume_m3)),
            None if volume_m3 != 0.0 => {
                return Err(CaseError::Invalid(vec![Diagnostic {
                    file: flags.to_string(),
                    line: 0,
                    column: 0,
                    field: "contact.bridge.law".into(),
                    message: format!(
                        "case `{}` is dry (law = \"none\"): a bridge volume of {} m^3 needs a liquid bridge law",
                        self.spec.name,
                        fmt_num(volume_m3)
                    ),
                }]))
            }
            None => {}
        }
        spec.time.duration = duration_s;
        match Case::from_spec(&spec, flags) {
            Ok(mut c) => {
                c.origin = self.origin.clone();
                Ok(c)
            }
            // The lines are those of a text made here, not of a file.
            Err(CaseError::Invalid(mut d)) => {
                for x in &mut d {
                    x.line = 0;
                    x.column = 0;
                }
                Err(CaseError::Invalid(d))
            }
            Err(e) => Err(e),
        }
    }

    /// Validate a case built in code (it goes through the same TOML path as a
    /// file, so its diagnostics are the same).
    pub fn from_spec(spec: &CaseFile, origin: &str) -> Result<Case, CaseError> {
        let text = toml::to_string(spec).map_err(|e| {
            CaseError::Invalid(vec![Diagnostic {
                file: origin.to_string(),
                line: 0,
                column: 0,
                field: String::new(),
                message: format!("cannot write the case as TOML: {e}"),
            }])
        })?;
        parse(origin, &text)
    }
}

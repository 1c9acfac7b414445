//! The case file's schema: the TOML tables as written, before validation,
//! with the tagged tables (`kind = ...`) read so that an error names the
//! field inside them.

use serde::{Deserialize, Serialize};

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
    pub(super) fn engine(self) -> wetcell_engine::Lever {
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
    pub(super) fn volume_mut(&mut self) -> Option<&mut String> {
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
pub(super) const FIELD_MARK: char = '\u{1}';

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

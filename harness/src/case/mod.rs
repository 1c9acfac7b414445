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
//!
//! | file | stage |
//! |---|---|
//! | `schema.rs` | the tables as written (serde), tagged tables read field by field |
//! | `mod.rs` | `parse`: TOML, then the schema, then `validate`; the resolved `Case` |
//! | `validate.rs` | every field checked, derived quantities resolved to SI |
//! | `limits.rs` | physical plausibility: values that parse yet describe no run this harness can do |
//! | `diagnostic.rs` | `Diagnostic` and `CaseError`; locating a field in the text |
//! | `toml_out.rs` | the resolved case written back as TOML with its units (`wetcell case show`) |
//! | `settings.rs`, `profiles.rs` | `--set field=value`; the built-in profiles |

mod diagnostic;
mod limits;
pub mod profiles;
mod schema;
pub mod settings;
mod toml_out;
mod validate;

use diagnostic::{explain_serde, key, p, path_string, Locator, Seg};
pub use diagnostic::{CaseError, Diagnostic};
use schema::FIELD_MARK;
pub use schema::*;
use validate::validate;

use crate::units::{self, fmt_num};
use std::path::Path;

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

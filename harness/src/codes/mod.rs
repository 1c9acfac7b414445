//! The codes wetcell runs and the laws each of them runs: a code is chosen
//! by name here and nowhere else.
//!
//! Every external code runs the contact laws it can express exactly; where
//! those differ from a profile's laws, the native engine runs the code's
//! laws beside the profile's, so that each external run has a native twin
//! with the very same laws ([`plan`]):
//!
//! - LIGGGHTS runs the profile's laws (the cross-code profiles are written
//!   for it: `coulomb_limit = "spring"`, easo bridges);
//! - YADE clips the normal force at zero and has only its own Willett law
//!   ([`Laws::Yade`]);
//! - LAMMPS bounds spring plus dashpot by the Coulomb limit, the limit taken
//!   from the magnitude of the total normal force ([`Laws::Lammps`]).

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
pub mod native;

use std::fmt;
use wetcell_adapters::{Code, Job};
use wetcell_engine::{BridgeLaw, CoulombLimit, Lever, NormalInLimit};

/// A code wetcell can run (on the command line a `clap::ValueEnum`: an
/// unknown name is refused with the list of known ones, naming the flag).
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    clap::ValueEnum,
    Serialize,
    Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum CodeName {
    /// The embedded engine.
    Native,
    /// LIGGGHTS 3.8.0.
    Liggghts,
    /// YADE 2023.02a.
    Yade,
    /// LAMMPS (Debian's 29 Sep 2021, GRANULAR package).
    Lammps,
}

impl CodeName {
    /// Every code, native first.
    pub const ALL: [CodeName; 4] = [
        CodeName::Native,
        CodeName::Liggghts,
        CodeName::Yade,
        CodeName::Lammps,
    ];

    /// The name used on the command line, in run records and directories.
    pub fn as_str(self) -> &'static str {
        match self {
            CodeName::Native => "native",
            CodeName::Liggghts => "liggghts",
            CodeName::Yade => "yade",
            CodeName::Lammps => "lammps",
        }
    }

    /// The code of a name; an unknown name is an error naming `what` (the
    /// flag or field) and the names accepted.
    pub fn parse(name: &str, what: &str) -> Result<CodeName> {
        match CodeName::ALL.iter().find(|c| c.as_str() == name.trim()) {
            Some(&c) => Ok(c),
            None => bail!("{what} {name}: expected {}", names_or()),
        }
    }

    /// Whether it is an external program (not the embedded engine).
    pub fn is_external(self) -> bool {
        self != CodeName::Native
    }

    /// Whether the code has an angular periodic boundary (runs a sector cell).
    pub fn has_angular_periodicity(self) -> bool {
        self == CodeName::Native
    }

    /// The code behind the common trait, `width` wide: threads of the
    /// native engine and of YADE, MPI ranks of LIGGGHTS and LAMMPS.
    pub fn open(self, width: usize) -> Box<dyn Code> {
        let width = width.max(1);
        match self {
            CodeName::Native => Box::new(crate::codes::native::Native { threads: width }),
            CodeName::Liggghts => Box::new(wetcell_adapters::liggghts::Liggghts {
                ranks: width,
                ..Default::default()
            }),
            CodeName::Yade => Box::new(wetcell_adapters::yade::Yade {
                threads: width,
                ..Default::default()
            }),
            CodeName::Lammps => Box::new(wetcell_adapters::lammps::Lammps {
                ranks: width,
                ..Default::default()
            }),
        }
    }

    /// The unit of [`CodeName::open`]'s width: `thread` or `rank`.
    pub fn width_unit(self) -> &'static str {
        match self {
            CodeName::Liggghts | CodeName::Lammps => "rank",
            CodeName::Native | CodeName::Yade => "thread",
        }
    }

    /// The width of a run with `threads` native threads: external codes run
    /// one process of one thread in runs and sweeps.
    pub fn run_width(self, threads: usize) -> usize {
        if self.is_external() {
            1
        } else {
            threads
        }
    }

    /// The laws this code runs.
    pub fn own_laws(self) -> Laws {
        match self {
            CodeName::Native | CodeName::Liggghts => Laws::Profile,
            CodeName::Yade => Laws::Yade,
            CodeName::Lammps => Laws::Lammps,
        }
    }
}

impl fmt::Display for CodeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One code or `all` of them: a list flag that takes `all` (`micro --code`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CodeOrAll {
    /// One code.
    One(CodeName),
    /// Every code ([`CodeName::ALL`]); the missing ones are skipped.
    All,
}

impl clap::ValueEnum for CodeOrAll {
    fn value_variants<'a>() -> &'a [Self] {
        &[
            CodeOrAll::One(CodeName::Native),
            CodeOrAll::One(CodeName::Liggghts),
            CodeOrAll::One(CodeName::Yade),
            CodeOrAll::One(CodeName::Lammps),
            CodeOrAll::All,
        ]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        match self {
            CodeOrAll::One(c) => c.to_possible_value(),
            CodeOrAll::All => Some(
                clap::builder::PossibleValue::new("all")
                    .help("every code; the missing ones are skipped with the reason"),
            ),
        }
    }
}

impl CodeOrAll {
    /// The codes of a list, each once in the order given (`all` in place of
    /// every code), and whether `all` was among them.
    pub fn expand(list: &[CodeOrAll]) -> (Vec<CodeName>, bool) {
        let mut out = Vec::new();
        let mut all = false;
        for c in list {
            let add: &[CodeName] = match c {
                CodeOrAll::One(c) => std::slice::from_ref(c),
                CodeOrAll::All => {
                    all = true;
                    &CodeName::ALL
                }
            };
            for &c in add {
                if !out.contains(&c) {
                    out.push(c);
                }
            }
        }
        (out, all)
    }
}

fn names_or() -> String {
    let names: Vec<&str> = CodeName::ALL.iter().map(|c| c.as_str()).collect();
    format!(
        "{} or {} (or `all`)",
        names[..names.len() - 1].join(", "),
        names[names.len() - 1]
    )
}

/// The contact laws a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Laws {
    /// The case's own laws.
    Profile,
    /// YADE's: the normal force clipped at zero, YADE's Willett bridge.
    Yade,
    /// LAMMPS': spring plus dashpot bounded by mu |f_n| (see [`lammps_parity`]).
    Lammps,
}

impl Laws {
    /// The name in run records (`profile`, `yade`, `lammps`).
    pub fn as_str(self) -> &'static str {
        match self {
            Laws::Profile => "profile",
            Laws::Yade => "yade",
            Laws::Lammps => "lammps",
        }
    }

    /// The laws of a run record's name.
    pub fn parse(name: &str, what: &str) -> Result<Laws> {
        match name {
            "profile" => Ok(Laws::Profile),
            "yade" => Ok(Laws::Yade),
            "lammps" => Ok(Laws::Lammps),
            other => bail!("{what} `{other}`: expected profile, yade or lammps"),
        }
    }

    /// The job with these laws.
    pub fn apply(self, job: &Job) -> Job {
        match self {
            Laws::Profile => job.clone(),
            Laws::Yade => yade_parity(job),
            Laws::Lammps => lammps_parity(job),
        }
    }

    /// The tag of a run directory of `code` with these laws (empty for a
    /// code's own laws): `-yadelaws`, `-lammpslaws`.
    pub fn dir_tag(self, code: CodeName) -> &'static str {
        if code.own_laws() == self {
            return "";
        }
        match self {
            Laws::Profile => "",
            Laws::Yade => "-yadelaws",
            Laws::Lammps => "-lammpslaws",
        }
    }

    /// Explanation for run tables.
    pub fn legend() -> &'static str {
        "laws: `profile` = the case's laws, as LIGGGHTS runs them; `yade` = the normal force clipped at zero and YADE's Willett_analytic bridge, as YADE runs them; `lammps` = spring plus dashpot bounded by mu |f_n|, as LAMMPS' pair granular runs them"
    }
}

impl fmt::Display for Laws {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The runs of a cross-code comparison: every code with its own laws, and
/// the native engine also with every other code's laws that differ from
/// the profile's, so that each external run has a native twin.
pub fn plan(codes: &[CodeName]) -> Vec<(CodeName, Laws)> {
    let mut out = Vec::new();
    for &c in codes {
        out.push((c, c.own_laws()));
        if c == CodeName::Native {
            for &other in codes {
                let l = other.own_laws();
                if l != Laws::Profile && !out.contains(&(c, l)) {
                    out.push((c, l));
                }
            }
        }
    }
    out
}

/// The job with YADE's laws, for a native/YADE comparison: YADE clips the
/// normal force at zero and has, of the liquid bridges, only its
/// Willett_analytic law (`law = "willett_yade"`), so the normal law is
/// clipped and an easo or Willett bridge becomes YADE's law with the same
/// surface tension, contact angle and volume. Everything else is unchanged.
pub fn yade_parity(job: &Job) -> Job {
    let mut j = job.clone();
    let laws = &mut j.config.laws;
    laws.normal.clip_at_zero = true;
    let min_radius = job
        .particles
        .iter()
        .map(|p| p.radius)
        .fold(f64::INFINITY, f64::min);
    let yade = |surface_tension, contact_angle, volume| {
        BridgeLaw::WillettYade(wetcell_engine::WillettYadeLaw {
            surface_tension,
            contact_angle,
            volume,
            min_radius,
        })
    };
    laws.bridge = match laws.bridge {
        BridgeLaw::Easo(e) => yade(e.surface_tension, e.contact_angle, e.volume),
        BridgeLaw::Willett(w) => yade(w.surface_tension, w.contact_angle, w.volume),
        b => b,
    };
    j.name = format!("{} (yade laws)", job.name);
    j
}

/// The job with LAMMPS' laws (`pair_style granular`, `hooke` with `damping
/// velocity`, `linear_history` or `linear_nohistory`): the Coulomb limit
/// bounds spring plus dashpot ([`CoulombLimit::Total`]) and is taken from
/// the magnitude of the total normal force ([`NormalInLimit::Magnitude`]),
/// so that a contact pulled by its dashpot at the end of an impact still
/// has friction; the relative tangential velocity takes the full radii
/// and a wall contact's torque the full radius ([`Lever::Radius`]), where
/// a pair's torque stays about the contact point
/// (`adapters/lammps/RESEARCH.md`, section 3). Everything else (a dry job;
/// LAMMPS has no capillary law) is unchanged.
pub fn lammps_parity(job: &Job) -> Job {
    let mut j = job.clone();
    let t = &mut j.config.laws.tangential;
    t.limit = CoulombLimit::Total;
    t.normal_in_limit = NormalInLimit::Magnitude;
    t.velocity_lever = Lever::Radius;
    t.wall_torque_lever = Lever::Radius;
    j.name = format!("{} (lammps laws)", job.name);
    j
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back_and_unknown_names_are_refused_with_the_list() {
        for c in CodeName::ALL {
            assert_eq!(CodeName::parse(c.as_str(), "--code").unwrap(), c);
        }
        let e = CodeName::parse("ligghts", "--code")
            .unwrap_err()
            .to_string();
        assert!(e.contains("--code ligghts") && e.contains("lammps"), "{e}");
        use clap::ValueEnum;
        let list = |t: &str| {
            let v: Vec<CodeOrAll> = t
                .split(',')
                .map(|n| CodeOrAll::from_str(n, false).unwrap())
                .collect();
            CodeOrAll::expand(&v)
        };
        assert_eq!(list("all"), (CodeName::ALL.to_vec(), true));
        assert_eq!(
            list("yade,native,yade"),
            (vec![CodeName::Yade, CodeName::Native], false)
        );
        assert_eq!(list("lammps,all").0[0], CodeName::Lammps);
        assert!(CodeOrAll::from_str("ligghts", false).is_err());
        // The serde names are the command-line names (run records, bench JSON).
        for c in CodeName::ALL {
            assert_eq!(serde_json::to_string(&c).unwrap(), format!("\"{c}\""));
        }
        for l in [Laws::Profile, Laws::Yade, Laws::Lammps] {
            assert_eq!(Laws::parse(l.as_str(), "laws").unwrap(), l);
        }
        assert!(Laws::parse("liggghts", "laws").is_err());
    }

    #[test]
    fn native_twins_every_external_codes_laws() {
        use CodeName::*;
        assert_eq!(
            plan(&[Native, Liggghts, Yade, Lammps]),
            vec![
                (Native, Laws::Profile),
                (Native, Laws::Yade),
                (Native, Laws::Lammps),
                (Liggghts, Laws::Profile),
                (Yade, Laws::Yade),
                (Lammps, Laws::Lammps),
            ]
        );
        assert_eq!(plan(&[Liggghts, Native]).len(), 2);
        assert_eq!(plan(&[Lammps]), vec![(Lammps, Laws::Lammps)]);
        assert_eq!(Laws::Lammps.dir_tag(Native), "-lammpslaws");
        assert_eq!(Laws::Lammps.dir_tag(Lammps), "");
    }
}

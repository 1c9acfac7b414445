//! The fully resolved case written back as TOML, every value with its unit
//! in a comment (`wetcell case show`); parsing it gives the same case.

use super::*;
use crate::units::fmt_num;
use std::fmt::Write as _;

impl Case {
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

//! A case file checked field by field and resolved to SI: every problem of
//! the file at once, each naming its field and what was expected.

use super::diagnostic::{key, p, CaseError, Diagnostic, Locator, Seg};
use super::*;
use crate::units::{self, fmt_num, Step};

pub(super) fn validate(spec: CaseFile, loc: &Locator) -> Result<Case, CaseError> {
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

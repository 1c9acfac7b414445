//! Physical plausibility of a case, checked after the syntax and the signs:
//! values that parse and are positive, yet describe no granular simulation
//! this harness can run (a bridge larger than the particles, a step count
//! that never ends, a sector narrower than the interaction range, a bed
//! that sinks into its floor under its own weight). Each limit is stated
//! with its reason in the message, next to the field it concerns.
//!
//! The limits are generous: every built-in profile and every good corpus
//! case lies well inside them (tests/cases/good, `case_corpus.rs`), and the
//! bad corpus holds one case beyond each.

use super::{key, p, Case, Diagnostic, Geometry, Locator, Seg};
use crate::units::fmt_num;

/// Largest |g|, m/s^2 (100 g: beyond any laboratory shear cell).
pub const MAX_GRAVITY: f64 = 1000.0;
/// Largest surface tension, N/m (mercury: 0.49 N/m; water 0.072 N/m).
pub const MAX_SURFACE_TENSION: f64 = 1.0;
/// Smallest time step as a fraction of the smallest pair's contact time
/// (the paper uses 0.02 t_c; 1e-5 t_c changes no result and costs 2,000
/// times its steps).
pub const MIN_STEP_OF_TC: f64 = 1e-5;
/// Most steps of one run (at 1e7 particle-steps/s a 10,000-particle cell
/// needs 1e4 s per 1e7 steps: 1e10 steps is more than a year).
pub const MAX_STEPS: f64 = 1e10;
/// Most rows of one time series.
pub const MAX_ROWS: f64 = 1e8;
/// Largest overlap under the bed's own weight, as a fraction of the
/// smallest diameter (the paper's cell: 0.8 %; beyond 10 % the linear
/// spring is no model of the contact).
pub const MAX_WEIGHT_OVERLAP: f64 = 0.1;
/// Largest displacement of the rotating wall per step, as a fraction of
/// the smallest diameter (the paper: 6e-5).
pub const MAX_WALL_STEP: f64 = 0.01;

/// Every plausibility problem of `case` (empty: plausible).
pub(super) fn check(case: &Case, loc: &Locator) -> Vec<Diagnostic> {
    let mut errs = Vec::new();
    let s = &case.spec;
    let mut bad = |path: Vec<Seg>, msg: String| errs.push(loc.diag(&path, msg));
    let grav = s.run.gravity;
    let g_abs = grav[0].hypot(grav[1]).hypot(grav[2]);
    if g_abs > MAX_GRAVITY {
        bad(
            p(&["run", "gravity"]),
            format!(
                "gravity of {} m/s^2 is implausible: expected at most {} m/s^2",
                fmt_num(g_abs),
                fmt_num(MAX_GRAVITY)
            ),
        );
    }
    let c = &s.contact;
    let k_pi6 = std::f64::consts::PI / 6.0;
    let m_min = s.particles.density * k_pi6 * case.d_min.powi(3);
    if let Some((gamma, _, _)) = c.bridge.liquid() {
        if gamma > MAX_SURFACE_TENSION {
            bad(
                p(&["contact", "bridge", "surface_tension"]),
                format!(
                    "surface tension {} N/m is implausible: expected at most {} N/m (mercury 0.49, water 0.072)",
                    fmt_num(gamma),
                    fmt_num(MAX_SURFACE_TENSION)
                ),
            );
        }
        let v_min = k_pi6 * case.d_min.powi(3);
        if case.bridge_volume > v_min {
            bad(
                p(&["contact", "bridge", "volume"]),
                format!(
                    "bridge volume {} nl is larger than the smallest particle ({} nl, d = {} m): a pendular bridge holds a small fraction of a particle's volume",
                    fmt_num(case.bridge_volume * 1e12),
                    fmt_num(v_min * 1e12),
                    fmt_num(case.d_min)
                ),
            );
        }
    }
    // The smallest pair must not be overdamped (else it has no contact time
    // and the step cannot be set from it).
    let critical = 2.0 * (c.normal.stiffness * 0.5 * m_min).sqrt();
    if c.normal.damping >= critical {
        bad(
            p(&["contact", "normal", "damping"]),
            format!(
                "normal damping {} kg/s overdamps the smallest pair (d = {} m, critical 2 sqrt(k m/2) = {} kg/s): expected less",
                fmt_num(c.normal.damping),
                fmt_num(case.d_min),
                fmt_num(critical)
            ),
        );
    } else if case.dt < MIN_STEP_OF_TC * case.t_c_min {
        bad(
            p(&["time", "step"]),
            format!(
                "time step {} s is {} t_c of the smallest pair: expected at least {} t_c = {} s",
                fmt_num(case.dt),
                fmt_num(case.dt / case.t_c_min),
                fmt_num(MIN_STEP_OF_TC),
                fmt_num(MIN_STEP_OF_TC * case.t_c_min)
            ),
        );
    }
    let t = &s.time;
    let steps = t.duration / case.dt;
    if steps > MAX_STEPS {
        bad(
            p(&["time", "duration"]),
            format!(
                "{} s at a step of {} s is {:.3e} steps: expected at most {:.0e} (a shorter duration or a larger step)",
                fmt_num(t.duration),
                fmt_num(case.dt),
                steps,
                MAX_STEPS
            ),
        );
    }
    for (field, v) in [
        ("interval", s.output.interval),
        ("snapshot_interval", s.output.snapshot_interval),
    ] {
        if v < case.dt {
            bad(
                p(&["output", field]),
                format!(
                    "output {field} {} s is shorter than the time step {} s: expected at least one step",
                    fmt_num(v),
                    fmt_num(case.dt)
                ),
            );
        } else if t.duration / v > MAX_ROWS {
            bad(
                p(&["output", field]),
                format!(
                    "output {field} {} s gives {:.3e} outputs in {} s: expected at most {:.0e}",
                    fmt_num(v),
                    t.duration / v,
                    fmt_num(t.duration),
                    MAX_ROWS
                ),
            );
        }
    }
    if case.skin > case.d_max {
        bad(
            p(&["run", "skin"]),
            format!(
                "Verlet skin {} m is larger than the largest particle ({} m): expected a fraction of a diameter",
                fmt_num(case.skin),
                fmt_num(case.d_max)
            ),
        );
    }
    if let Geometry::ShearCell(cell) = &s.geometry {
        let g = |f: &str| vec![key("geometry"), key(f)];
        if grav[2] >= 0.0 || grav[0].hypot(grav[1]) > 1e-9 * g_abs {
            bad(
                p(&["run", "gravity"]),
                format!(
                    "a shear cell is filled and sheared under gravity along -z: expected [0, 0, g_z] with g_z < 0, got [{}, {}, {}]",
                    fmt_num(grav[0]),
                    fmt_num(grav[1]),
                    fmt_num(grav[2])
                ),
            );
        }
        for (field, v, what, need) in [
            (
                "wall_thickness",
                cell.wall_thickness,
                "a wall layer",
                case.d_min,
            ),
            ("fill_height", cell.fill_height, "the fill", case.d_max),
            (
                "insert_layer_height",
                cell.insert_layer_height,
                "the insertion layer",
                case.d_max,
            ),
        ] {
            if v < need {
                bad(
                    g(field),
                    format!(
                        "{what} of {} m is thinner than one particle: expected at least {} m",
                        fmt_num(v),
                        fmt_num(need)
                    ),
                );
            }
        }
        let r_wall = cell.inner_radius - cell.wall_thickness;
        if r_wall <= 0.0 {
            bad(
                g("inner_radius"),
                format!(
                    "inner radius {} m leaves no room for its wall layer of {} m: expected more than the wall thickness",
                    fmt_num(cell.inner_radius),
                    fmt_num(cell.wall_thickness)
                ),
            );
        } else if cell.sector_angle_deg < 360.0 {
            // The innermost centre: a wall particle of the smallest size
            // against the backing cylinder at R_i - t (the engine needs the
            // sector's chord at every particle wider than this range).
            let r_wall = r_wall + 0.5 * case.d_min;
            let range = case.d_max + case.laws().bridge.rupture_distance() + case.skin;
            let chord = 2.0 * r_wall * (0.5 * cell.sector_angle_deg.to_radians()).sin();
            if chord < range {
                bad(
                    g("sector_angle_deg"),
                    format!(
                        "a sector of {} degrees is {} m wide at the innermost wall particle (r = R_i - t + d_min/2 = {} m), narrower than the interaction range d_max + rupture distance + skin = {} m: expected a wider sector or a larger inner radius",
                        fmt_num(cell.sector_angle_deg),
                        fmt_num(chord),
                        fmt_num(r_wall),
                        fmt_num(range)
                    ),
                );
            }
        }
        let wall_step = 2.0
            * std::f64::consts::PI
            * cell.rotation_frequency
            * (cell.outer_radius + cell.wall_thickness)
            * case.dt;
        if wall_step > MAX_WALL_STEP * case.d_min {
            bad(
                g("rotation_frequency"),
                format!(
                    "at {} 1/s the rotating wall moves {} m per step, {} of the smallest diameter: expected at most {}",
                    fmt_num(cell.rotation_frequency),
                    fmt_num(wall_step),
                    fmt_num(wall_step / case.d_min),
                    fmt_num(MAX_WALL_STEP)
                ),
            );
        }
        // A column of the bed on one particle: its weight over the normal
        // stiffness is the overlap at the floor.
        let m_mean = s.particles.density * k_pi6 * case.d_mean.powi(3);
        let layers = (cell.fill_height / case.d_mean).max(1.0);
        let overlap = layers * m_mean * g_abs / c.normal.stiffness;
        if overlap > MAX_WEIGHT_OVERLAP * case.d_min {
            bad(
                p(&["contact", "normal", "stiffness"]),
                format!(
                    "normal stiffness {} N/m is too soft for the bed's weight: {} layers of {} kg under {} m/s^2 overlap by {} m, {} of the smallest diameter; expected at most {}",
                    fmt_num(c.normal.stiffness),
                    fmt_num(layers.round()),
                    fmt_num(m_mean),
                    fmt_num(g_abs),
                    fmt_num(overlap),
                    fmt_num(overlap / case.d_min),
                    fmt_num(MAX_WEIGHT_OVERLAP)
                ),
            );
        }
    }
    errs
}

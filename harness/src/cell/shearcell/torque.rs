//! The paper's eq. 8: the torques of the wall particles on the material,
//! the material's angular momentum (their balance is a test), and a run's
//! mean torque with its error, estimated one way everywhere.

use crate::analysis::plateau::{self, Check, Criteria};
use crate::files::state::Group;
use crate::stats;

use wetcell_engine::Simulation;

/// Torques about z exerted on the material by the outer (rotating) and inner
/// (static) wall particles, N m: for each group, `-sum_j (x_j x F_j + T_j)_z`
/// over its particles j, which equals the sum over their contacts of
/// (contact point x force on the mobile particle)_z, the paper's eq. 8.
pub fn wall_torques(sim: &Simulation, groups: &[Group]) -> (f64, f64) {
    let p = &sim.particles;
    let (mut to, mut ti) = (0.0, 0.0);
    for (i, g) in groups.iter().enumerate().take(p.len()) {
        let t = -(p.pos[i].cross(p.force[i]).z + p.torque[i].z);
        match g {
            Group::Outer => to += t,
            Group::Inner => ti += t,
            _ => {}
        }
    }
    (to, ti)
}

/// Angular momentum about z of the mobile particles, kg m^2/s.
pub fn mobile_angular_momentum(sim: &Simulation, groups: &[Group]) -> f64 {
    let p = &sim.particles;
    let mut l = 0.0;
    for (i, g) in groups.iter().enumerate().take(p.len()) {
        if *g == Group::Mobile {
            let inertia = 0.4 * p.mass[i] * p.radius[i] * p.radius[i];
            l += p.mass[i] * p.pos[i].cross(p.vel[i]).z + inertia * p.spin[i].z;
        }
    }
    l
}

/// The torque mean of a run and its error, the same way everywhere (the
/// run's summary, the store, the report): the steady window by MSER-5 and
/// the larger of the block and autocorrelation standard errors
/// ([`plateau::check`]). A series too short for MSER (fewer than 20 rows)
/// falls back to its second half with the block SE.
#[derive(Clone, Copy, Debug)]
pub struct TorqueEstimate {
    /// Mean, N m.
    pub mean: f64,
    /// Standard error, N m.
    pub se: f64,
    /// Samples in the window.
    pub samples: usize,
    /// Window start and end, s.
    pub window: (f64, f64),
}

impl TorqueEstimate {
    /// The estimate for a series `x(t)`.
    pub fn of(t: &[f64], x: &[f64]) -> TorqueEstimate {
        Self::from_check(
            plateau::check(t, x, &Criteria::default()).ok().as_ref(),
            t,
            x,
        )
    }

    /// The estimate from a plateau check of `x(t)` already made (its mean,
    /// SE and window do not depend on the thresholds), or, without one, the
    /// second-half fallback.
    pub fn from_check(check: Option<&Check>, t: &[f64], x: &[f64]) -> TorqueEstimate {
        if let Some(c) = check {
            return TorqueEstimate {
                mean: c.mean,
                se: c.se,
                samples: c.n_samples,
                window: (c.window_start, c.window_end),
            };
        }
        let half = t.last().copied().unwrap_or(0.0) * 0.5;
        let w: Vec<(f64, f64)> = t
            .iter()
            .zip(x)
            .filter(|(ti, _)| **ti > half)
            .map(|(a, b)| (*a, *b))
            .collect();
        let xs: Vec<f64> = w.iter().map(|p| p.1).collect();
        TorqueEstimate {
            mean: if xs.is_empty() {
                f64::NAN
            } else {
                stats::mean(&xs)
            },
            se: stats::block_standard_error(&xs),
            samples: xs.len(),
            window: (
                w.first().map(|p| p.0).unwrap_or(f64::NAN),
                w.last().map(|p| p.0).unwrap_or(f64::NAN),
            ),
        }
    }
}

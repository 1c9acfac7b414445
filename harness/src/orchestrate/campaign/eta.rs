//! The campaign's estimate of the wall time left (its progress line).
//!
//! Each run's remaining shear is priced at that run's own measured speed
//! (a dry run is cheaper per simulated second than a wet one: 136 and 194
//! CPU s in seed 10's branches), a run that has not measured one at the
//! median of those that have. A single-threaded run's speed is its CPU
//! rate: the wall rate of its latest turn also counts the time other work
//! on the cores took from it, and a campaign resumed on free cores would
//! otherwise inherit that (seed 10 resumed in session 24 with a dry turn
//! of 543 wall s per simulated s against 136 CPU s, and printed an ETA of
//! 3.8 h for what took about 1.2 h). The estimate at the wall rates is
//! given beside it when the two differ.

use crate::cell::shearcell::SteadyRecord;

/// A run's measured speed in its latest invocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Speed {
    /// Wall seconds per simulated second.
    pub wall: f64,
    /// CPU seconds of its threads per simulated second, if measured.
    pub cpu: Option<f64>,
    /// Its threads.
    pub threads: usize,
}

impl Speed {
    pub(crate) fn of(r: &SteadyRecord) -> Speed {
        Speed {
            wall: r.wall_per_sim_s,
            cpu: r.cpu_per_sim_s,
            threads: r.threads,
        }
    }

    /// Wall seconds per simulated second on a core of its own: the CPU
    /// rate of a single-threaded run (never above its wall rate), the wall
    /// rate otherwise (a pool's threads also wait on each other, which its
    /// CPU time does not show).
    fn own_core(&self) -> f64 {
        match self.cpu {
            Some(c) if self.threads <= 1 && c.is_finite() && c > 0.0 => c.min(self.wall),
            _ => self.wall,
        }
    }
}

/// The median of `v` (NaN-free, not empty): the mean of the middle two for
/// an even count.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Wall seconds left: `left[0]` (s of shear) is the pre-shear, run alone
/// first, the rest share `cores`; each priced at its own speed (`speeds`,
/// one per entry of `left`), or at the median of the measured ones. The
/// first value prices them on cores of their own ([`Speed::own_core`]),
/// the second at the wall rates measured. None before any run measured its
/// speed.
pub(crate) fn eta_s(left: &[f64], speeds: &[Option<Speed>], cores: usize) -> Option<(f64, f64)> {
    assert_eq!(left.len(), speeds.len(), "one speed per run");
    let measured: Vec<Speed> = speeds
        .iter()
        .flatten()
        .copied()
        .filter(|s| s.wall.is_finite() && s.wall > 0.0)
        .collect();
    if measured.is_empty() {
        return None;
    }
    let fill_own = median(measured.iter().map(Speed::own_core).collect());
    let fill_wall = median(measured.iter().map(|s| s.wall).collect());
    let price = |rate: &dyn Fn(&Speed) -> f64, fill: f64| {
        let cost = |i: usize| {
            let r = speeds[i]
                .filter(|s| s.wall.is_finite() && s.wall > 0.0)
                .map_or(fill, |s| rate(&s));
            left[i] * r
        };
        let pre = if left.is_empty() { 0.0 } else { cost(0) };
        let rest: f64 = (1..left.len()).map(cost).sum();
        pre + rest / cores.max(1) as f64
    };
    Some((
        price(&Speed::own_core, fill_own),
        price(&|s| s.wall, fill_wall),
    ))
}

/// How many of a campaign's runs go at once on `cores` with `threads`
/// each (the local workers give a native run as many cores as it has
/// threads): what the branches' time is shared out over.
pub fn runs_at_once(cores: usize, threads: usize) -> usize {
    (cores.max(1) / threads.max(1)).max(1)
}

/// The progress line's ETA words.
pub(crate) fn words(eta: Option<(f64, f64)>) -> String {
    match eta {
        None => "unknown until a run has measured its speed".into(),
        Some((own, wall)) if wall > 1.2 * own => format!(
            "{:.1} h on cores of their own ({:.1} h at the wall speed of the runs' latest turns, which other work on the cores slowed)",
            own / 3600.0,
            wall / 3600.0
        ),
        Some((own, _)) => format!("{:.1} h", own / 3600.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn speed(wall: f64, cpu: f64) -> Option<Speed> {
        Some(Speed {
            wall,
            cpu: Some(cpu),
            threads: 1,
        })
    }

    /// Seed 10 as session 24 resumed it: the pre-shear done, its dry
    /// branch's latest turn slowed to 543 wall s per simulated s by other
    /// work (136 CPU s), its wet one at 209 wall s (194 CPU s), 11.4 s of
    /// shear left each, one core. Until then the ETA took the upper of the
    /// two rates as their "median" for both: 22.8 x 543 s, 3.4 h. Each at
    /// its own CPU rate: 11.4 x (136 + 194) s = 1.05 h; at the wall rates
    /// 11.4 x (543 + 209) s = 2.38 h, given beside it.
    #[test]
    fn the_campaign_eta_is_not_set_by_a_turn_that_other_work_slowed() {
        let left = [0.0, 11.4, 11.4];
        let speeds = [None, speed(543.0, 136.0), speed(209.0, 194.0)];
        let (own, wall) = eta_s(&left, &speeds, 1).unwrap();
        assert!((own - 11.4 * (136.0 + 194.0)).abs() < 1e-9, "{own}");
        assert!((wall - 11.4 * (543.0 + 209.0)).abs() < 1e-9, "{wall}");
        let w = words(Some((own, wall)));
        assert!(
            w.starts_with("1.0 h on cores of their own (2.4 h at the wall speed"),
            "{w}"
        );
        // Two cores share the branches; the pre-shear runs alone.
        let (own2, _) = eta_s(
            &[2.0, 11.4, 11.4],
            &[speed(100.0, 90.0), speeds[1], speeds[2]],
            2,
        )
        .unwrap();
        assert!(
            (own2 - (2.0 * 90.0 + 11.4 * (136.0 + 194.0) / 2.0)).abs() < 1e-9,
            "{own2}"
        );
    }

    /// `--cores 2 --threads 2` runs one branch at a time (seed 14 in
    /// session 24): its ETA must not halve the branches' time as two runs
    /// at once would.
    #[test]
    fn a_campaign_of_two_threaded_runs_on_two_cores_runs_one_at_a_time() {
        assert_eq!(runs_at_once(2, 2), 1);
        assert_eq!(runs_at_once(2, 1), 2);
        assert_eq!(runs_at_once(4, 2), 2);
        assert_eq!(runs_at_once(3, 2), 1);
        assert_eq!(runs_at_once(0, 0), 1);
        let two_threads = Some(Speed {
            wall: 120.0,
            cpu: Some(200.0),
            threads: 2,
        });
        let (own, _) = eta_s(
            &[0.0, 5.0, 5.0],
            &[None, two_threads, two_threads],
            runs_at_once(2, 2),
        )
        .unwrap();
        assert_eq!(own, 1200.0);
    }

    /// A run without a speed of its own is priced at the median of the
    /// others' (the mean of the middle two for an even count); a
    /// multi-threaded run at its wall rate, since its CPU time counts every
    /// thread; nothing measured: no estimate.
    #[test]
    fn runs_without_a_speed_take_the_median_and_pools_their_wall_rate() {
        let speeds = [speed(300.0, 100.0), speed(200.0, 200.0), None];
        let (own, wall) = eta_s(&[0.0, 0.0, 10.0], &speeds, 1).unwrap();
        assert!((own - 10.0 * 150.0).abs() < 1e-9, "{own}");
        assert!((wall - 10.0 * 250.0).abs() < 1e-9, "{wall}");
        let pool = Some(Speed {
            wall: 120.0,
            cpu: Some(230.0),
            threads: 2,
        });
        let (own, wall) = eta_s(&[0.0, 10.0], &[None, pool], 1).unwrap();
        assert_eq!((own, wall), (1200.0, 1200.0));
        assert_eq!(words(Some((own, wall))), "0.3 h");
        assert_eq!(eta_s(&[1.0, 2.0], &[None, None], 2), None);
        assert!(words(None).starts_with("unknown"));
    }
}

//! Wall time of each stage of a step, and the stages the criterion benches run alone.

use std::time::Duration;

/// Wall-clock time spent in each stage, accumulated over steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    /// First half kick and drift.
    pub integrate_first: Duration,
    /// Wrapping and neighbour list rebuilds.
    pub neighbours: Duration,
    /// Pair forces.
    pub pair_forces: Duration,
    /// Plane wall forces.
    pub wall_forces: Duration,
    /// Second half kick and stability check.
    pub integrate_second: Duration,
    /// Number of neighbour list builds.
    pub rebuilds: u64,
}

impl StageTimings {
    /// Stage names and durations, in step order.
    pub fn stages(&self) -> [(&'static str, Duration); 5] {
        [
            ("integrate_first", self.integrate_first),
            ("neighbours", self.neighbours),
            ("pair_forces", self.pair_forces),
            ("wall_forces", self.wall_forces),
            ("integrate_second", self.integrate_second),
        ]
    }

    /// Sum of all stages.
    pub fn total(&self) -> Duration {
        self.stages().iter().map(|s| s.1).sum()
    }

    /// Seconds spent in each stage since `before`, in step order.
    pub fn seconds_since(&self, before: &StageTimings) -> Vec<(String, f64)> {
        before
            .stages()
            .iter()
            .zip(self.stages().iter())
            .map(|(b, a)| (a.0.to_string(), (a.1 - b.1).as_secs_f64()))
            .collect()
    }

    /// Share of each stage in the time spent since `before`, divided by
    /// `wall` seconds (the stages' own total when `wall` is `None`).
    pub fn shares_since(&self, before: &StageTimings, wall: Option<f64>) -> Vec<(String, f64)> {
        let span = wall
            .unwrap_or_else(|| (self.total() - before.total()).as_secs_f64())
            .max(1e-12);
        before
            .stages()
            .iter()
            .zip(self.stages().iter())
            .map(|(b, a)| (a.0.to_string(), (a.1 - b.1).as_secs_f64() / span))
            .collect()
    }
}

/// A stage of the step, for [`super::Simulation::kernel`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// First half kick and drift.
    IntegrateFirst,
    /// Wrapping and a neighbour-list rebuild (history merged).
    Neighbours,
    /// Pair and wall forces.
    Forces,
    /// Second half kick and stability check.
    IntegrateSecond,
}

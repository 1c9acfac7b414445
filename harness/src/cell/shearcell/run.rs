//! A shear run in its run directory (`ShearRun`): the state checked against
//! its case, resumed from the directory's checkpoint, run in turns until
//! steady or for its duration, with its time series, snapshots, checkpoints
//! and summary written as it goes.

use crate::analysis::plateau::{self, Check, Criteria};
use crate::case::Case;
use crate::files::checkpoint;
use crate::files::output;
use crate::files::snapshot;
use crate::files::state::{self, Group, State};
use crate::files::timeseries;
use anyhow::{bail, Context, Result};
use serde::Serialize;

use super::*;
use std::path::{Path, PathBuf};
use std::time::Instant;
use wetcell_engine::{Config, DVec3, Simulation};

/// A shear run writing into a run directory; continues from the directory's
/// checkpoint when there is one.
pub struct ShearRun {
    /// The case (from the state file).
    pub case: Case,
    /// The state's groups.
    pub groups: Vec<Group>,
    /// Options.
    pub opts: ShearOptions,
    /// Run directory.
    pub dir: PathBuf,
    /// The simulation.
    pub sim: Simulation,
    /// The run's identity ([`run_identity`]).
    pub run_id: String,
    /// The time series so far (`timeseries.csv` is rewritten from it, under
    /// a temporary name and renamed, at every checkpoint).
    ts_text: String,
}

/// What `run.json` holds: the options and the run's identity.
#[derive(Serialize, serde::Deserialize)]
struct RunFile {
    #[serde(flatten)]
    opts: ShearOptions,
    #[serde(default)]
    run_id: String,
    /// SHA-256 of the case embedded in its `state.csv` (the run identity
    /// holds the rows' hash, this the case and so the laws; absent in runs
    /// of before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    case_sha256: Option<String>,
}

/// Whether a run of `variant` may start from a state or checkpoint of
/// `base`: the same geometry, particles, time step, output intervals and
/// run settings; only the contact laws (and the description) may differ.
pub fn check_branchable(base: &Case, variant: &Case) -> Result<()> {
    let (b, v) = (&base.spec, &variant.spec);
    let mut diff = Vec::new();
    if b.geometry != v.geometry {
        diff.push("the geometry".to_string());
    }
    if b.particles != v.particles {
        diff.push("the particles".to_string());
    }
    if base.dt != variant.dt {
        diff.push(format!(
            "the time step ({:.6e} s to {:.6e} s; it follows the normal stiffness)",
            base.dt, variant.dt
        ));
    }
    if b.output != v.output {
        diff.push("the output intervals".to_string());
    }
    // The skin as resolved (a written case names it, a profile may not).
    if b.run.seed != v.run.seed || b.run.gravity != v.run.gravity || base.skin != variant.skin {
        diff.push("the run settings (seed, gravity, skin)".to_string());
    }
    if diff.is_empty() {
        return Ok(());
    }
    bail!(
        "the changed case changes {}: a run started from a state or checkpoint of another case may change its contact laws only (a change of these needs its own preparation: a case file, or `campaign --set`)",
        diff.join(", ")
    )
}

/// The case a state file embeds, checked against its particles.
pub fn read_case(st: &State, path: &Path) -> Result<Case> {
    let case = crate::case::parse(
        &format!("{} (embedded case)", path.display()),
        &st.case_toml,
    )
    .with_context(|| format!("{}: the embedded case is invalid", path.display()))?;
    check_state(st, &case, path)?;
    Ok(case)
}

/// Largest overlap of two particles in a state, as a fraction of the
/// smaller radius (the prepared paper state: 11 %, between a mobile and a
/// wall particle; two particles at one position: 200 %).
pub const MAX_STATE_OVERLAP: f64 = 0.5;

/// A state's particles against its case's cell: every group the torque
/// needs present, radii inside the case's size distribution, positions
/// inside the cell (within one diameter of its wall layers) and no two
/// particles overlapping by more than [`MAX_STATE_OVERLAP`] of the smaller
/// radius. Errors name the file, the particle's id and its data row.
pub fn check_state(st: &State, case: &Case, path: &Path) -> Result<()> {
    let cell = Cell::of(case)?;
    let c = &cell.spec;
    for (g, what) in [
        (Group::Mobile, "mobile"),
        (Group::Inner, "inner (fixed wall)"),
        (Group::Outer, "outer (rotating wall)"),
    ] {
        if !st.groups.contains(&g) {
            bail!(
                "{}: no {what} particle: a shear cell's state needs mobile, inner and outer particles (the torque is that of the wall groups on the mobile ones)",
                path.display()
            );
        }
    }
    let (r_lo, r_hi) = (0.5 * case.d_min, 0.5 * case.d_max);
    let t = c.wall_thickness;
    let (rho_lo, rho_hi) = (
        c.inner_radius - t - case.d_max,
        c.outer_radius + t + case.d_max,
    );
    let (z_lo, z_hi) = (-t - case.d_max, 2.0 * c.fill_height + 2.0 * case.d_max);
    for (k, p) in st.particles.iter().enumerate() {
        let at = || {
            format!(
                "{}: particle id {} (data row {})",
                path.display(),
                p.id,
                k + 1
            )
        };
        if p.radius < r_lo * (1.0 - 1e-9) || p.radius > r_hi * (1.0 + 1e-9) {
            bail!(
                "{}: radius_m {} lies outside the case's size distribution [{}, {}] m",
                at(),
                crate::units::fmt_num(p.radius),
                crate::units::fmt_num(r_lo),
                crate::units::fmt_num(r_hi)
            );
        }
        let x = p.position;
        let rho = x.x.hypot(x.y);
        if !(rho_lo..=rho_hi).contains(&rho) || !(z_lo..=z_hi).contains(&x.z) {
            bail!(
                "{}: position [{}, {}, {}] m (r = {} m) lies outside the cell: expected {} <= r <= {} m and {} <= z <= {} m",
                at(),
                crate::units::fmt_num(x.x),
                crate::units::fmt_num(x.y),
                crate::units::fmt_num(x.z),
                crate::units::fmt_num(rho),
                crate::units::fmt_num(rho_lo),
                crate::units::fmt_num(rho_hi),
                crate::units::fmt_num(z_lo),
                crate::units::fmt_num(z_hi)
            );
        }
    }
    // Overlaps: a grid of cells one largest diameter wide.
    let h = case.d_max;
    let cell_of = |x: DVec3| {
        (
            (x.x / h).floor() as i64,
            (x.y / h).floor() as i64,
            (x.z / h).floor() as i64,
        )
    };
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    for (k, p) in st.particles.iter().enumerate() {
        grid.entry(cell_of(p.position)).or_default().push(k);
    }
    for (i, p) in st.particles.iter().enumerate() {
        let (a, b, cc) = cell_of(p.position);
        for da in -1..=1 {
            for db in -1..=1 {
                for dc in -1..=1 {
                    let Some(v) = grid.get(&(a + da, b + db, cc + dc)) else {
                        continue;
                    };
                    for &j in v.iter().filter(|&&j| j > i) {
                        let q = &st.particles[j];
                        let d = (p.position - q.position).length();
                        let overlap = (p.radius + q.radius - d) / p.radius.min(q.radius);
                        if overlap > MAX_STATE_OVERLAP {
                            bail!(
                                "{}: particles id {} (data row {}) and id {} (data row {}) overlap by {:.3} of the smaller radius (centres {} m apart): expected at most {MAX_STATE_OVERLAP}",
                                path.display(),
                                p.id,
                                i + 1,
                                q.id,
                                j + 1,
                                overlap,
                                crate::units::fmt_num(d)
                            );
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

fn sha256_hex(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Refuse a run directory that holds another run (or any files): a new run
/// never overwrites one.
fn fresh_dir(dir: &Path) -> Result<()> {
    if dir.join("checkpoint.bin").exists() {
        bail!(
            "{} already holds a run (checkpoint.bin): continue it with --resume {}",
            dir.display(),
            dir.display()
        );
    }
    if dir.exists() {
        let mut it =
            std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
        if let Some(e) = it.next() {
            bail!(
                "{} is not empty (it holds {}): a new run needs a new or empty directory; continue a run with --resume",
                dir.display(),
                e?.file_name().to_string_lossy()
            );
        }
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))
}

impl ShearRun {
    fn fresh(
        case: Case,
        groups: Vec<Group>,
        opts: ShearOptions,
        dir: &Path,
        sim: Simulation,
        run_id: String,
    ) -> ShearRun {
        ShearRun {
            case,
            groups,
            opts,
            dir: dir.to_path_buf(),
            sim,
            run_id,
            ts_text: format!("{TIMESERIES_HEADER}\n"),
        }
    }

    /// Start a new run in `dir` (created; a directory that holds anything is
    /// refused: use [`ShearRun::resume`] to continue a run).
    pub fn start(state_path: &Path, opts: ShearOptions, dir: &Path) -> Result<ShearRun> {
        opts.validate()?;
        let st = state::read(state_path)?;
        let case = read_case(&st, state_path)?;
        opts.check_with(&case)?;
        laws_with_volume(&case, opts.volume_m3)?;
        fresh_dir(dir)?;
        let run_id = run_identity(&st.hash(), opts.volume_m3, None);
        let mut opts = opts;
        opts.start_step = 0;
        opts.parent = None;
        state::write(&dir.join("state.csv"), &st)?;
        write_run_file(dir, &opts, &run_id, &st)?;
        let sim = shear_simulation(&case, &st, opts.volume_m3, opts.threads)?;
        let mut run = ShearRun::fresh(case, st.groups, opts, dir, sim, run_id);
        run.append_row()?;
        run.write_timeseries()?;
        Ok(run)
    }

    /// Branch a new run in `dir` from a checkpoint of the run in `parent`:
    /// its final checkpoint, or with `at` (s) the kept checkpoint of that
    /// time (`checkpoints/`, written by runs with `keep_checkpoints`). The
    /// bridges are switched on as the paper does: with a volume other than
    /// the parent's every bridge flag is cleared, so the pairs in contact
    /// get a bridge at the first force evaluation and the others on their
    /// next contact; with the parent's own volume nothing changes and the
    /// branch continues the parent bit for bit. The time axis continues the
    /// parent's; `opts.duration_s` is the simulated time this run adds.
    pub fn branch(
        parent: &Path,
        at: Option<f64>,
        opts: ShearOptions,
        dir: &Path,
    ) -> Result<ShearRun> {
        let at = at.map_or(BranchPoint::End, BranchPoint::Time);
        Self::branch_with(parent, at, None, opts, dir)
    }

    /// [`ShearRun::branch`], the branch running `laws_of` (the parent's case
    /// with other contact laws, [`check_branchable`]) instead of the
    /// parent's case: a setting switched on at the branch point, as the
    /// authors' driver switches the normal damping after filling.
    pub fn branch_with(
        parent: &Path,
        at: BranchPoint,
        laws_of: Option<&Case>,
        opts: ShearOptions,
        dir: &Path,
    ) -> Result<ShearRun> {
        opts.validate()?;
        let pstate = parent.join("state.csv");
        let mut st = state::read(&pstate)?;
        let mut case = read_case(&st, &pstate)?;
        if let Some(v) = laws_of {
            check_branchable(&case, v)
                .with_context(|| format!("branching from {}", parent.display()))?;
            case = v.clone();
            st.case_toml = v.to_toml();
        }
        opts.check_with(&case)?;
        laws_with_volume(&case, opts.volume_m3)?;
        let pfile = read_run_file(parent)?;
        let prun_id = if pfile.run_id.is_empty() {
            run_identity(&st.hash(), pfile.opts.volume_m3, pfile.opts.parent.as_ref())
        } else {
            pfile.run_id.clone()
        };
        let step = match at {
            BranchPoint::End => None,
            BranchPoint::Step(s) => Some(s),
            BranchPoint::Time(t) => {
                if !t.is_finite() || t < 0.0 {
                    bail!("--at {t}: expected a time in s at or after 0");
                }
                Some((t / case.dt).round() as u64)
            }
        };
        let cp_path =
            match step {
                None => parent.join("checkpoint.bin"),
                Some(step) => {
                    let t = step as f64 * case.dt;
                    let kept = parent.join("checkpoints").join(checkpoint_name(step));
                    if kept.exists() {
                        kept
                    } else {
                        let last = checkpoint::read(&parent.join("checkpoint.bin"))
                            .ok()
                            .map(|c| c.step);
                        if last == Some(step) {
                            parent.join("checkpoint.bin")
                        } else {
                            let avail = kept_checkpoint_times(parent, case.dt);
                            let what = match at {
                                BranchPoint::Time(t) => format!("--at {t}"),
                                _ => format!("the branch point {t} s"),
                            };
                            bail!(
                                "{what}: {} has no checkpoint at {:.6} s (step {step}); it has: {}",
                                parent.display(),
                                step as f64 * case.dt,
                                if avail.is_empty() && last.is_none() {
                                    "none".to_string()
                                } else {
                                    avail
                                        .iter()
                                        .map(|t| format!("{t} s"))
                                        .chain(last.map(|s| {
                                            format!("{} s (the last)", s as f64 * case.dt)
                                        }))
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                }
                            )
                        }
                    }
                }
            };
        let (mut cp, owner) = checkpoint::read_owned(&cp_path)?;
        if let Some(o) = owner.filter(|o| o.run_id != prun_id) {
            bail!(
                "{}: a checkpoint of run {}, but {} is run {prun_id}: not its checkpoint",
                cp_path.display(),
                o.run_id,
                parent.display()
            );
        }
        if cp.particles.len() != st.particles.len() {
            bail!(
                "{}: a checkpoint of {} particles, but the run's state has {}",
                cp_path.display(),
                cp.particles.len(),
                st.particles.len()
            );
        }
        if opts.volume_m3 != pfile.opts.volume_m3 {
            switch_on_bridges(&mut cp);
        }
        fresh_dir(dir)?;
        let parent_ref = Parent {
            dir: parent.display().to_string(),
            run_id: prun_id,
            volume_nl: pfile.opts.volume_m3 * 1e12,
            time_s: cp.step as f64 * case.dt,
            step: cp.step,
            case_sha256: laws_of.map(|_| {
                use sha2::{Digest, Sha256};
                format!("{:x}", Sha256::digest(st.case_toml.as_bytes()))
            }),
        };
        let run_id = run_identity(&st.hash(), opts.volume_m3, Some(&parent_ref));
        let mut opts = opts;
        opts.start_step = cp.step;
        opts.parent = Some(parent_ref);
        state::write(&dir.join("state.csv"), &st)?;
        write_run_file(dir, &opts, &run_id, &st)?;
        let cfg = run_config(&case, &opts)?;
        let first = cp.clone();
        let sim = Simulation::restore(cfg, cp)?;
        let mut run = ShearRun::fresh(case, st.groups, opts, dir, sim, run_id);
        // Rows lie on the output grid of the whole time axis: the branch
        // point gets one only when it lies on that grid.
        let every = ((run.case.spec.output.interval / run.case.dt).round() as u64).max(1);
        if run.opts.start_step.is_multiple_of(every) {
            run.append_row()?;
        }
        run.write_timeseries()?;
        // The branch point is the new run's first checkpoint: a kill before
        // its next one resumes from here.
        checkpoint::write(&dir.join("checkpoint.bin"), &first, &run.owner())?;
        Ok(run)
    }

    /// Continue the run in `dir` from its checkpoint (the time series is cut
    /// back to the checkpoint's time). `threads` overrides the recorded count
    /// (the results do not depend on it); `duration` replaces the run's
    /// simulated time (counted from its start).
    pub fn resume(dir: &Path, threads: Option<usize>, duration: Option<f64>) -> Result<ShearRun> {
        Self::resume_with(dir, threads, duration, None)
    }

    /// [`ShearRun::resume`], optionally switching the run to stop when
    /// steady by `until` (its duration is then the longest it may run).
    pub fn resume_with(
        dir: &Path,
        threads: Option<usize>,
        duration: Option<f64>,
        until: Option<Criteria>,
    ) -> Result<ShearRun> {
        let st = state::read(&dir.join("state.csv"))?;
        let case = read_case(&st, &dir.join("state.csv"))?;
        let rf = read_run_file(dir)?;
        let mut opts = rf.opts;
        if let Some(t) = threads {
            opts.threads = t;
        }
        if let Some(d) = duration {
            opts.duration_s = d;
        }
        if until.is_some() {
            opts.until_steady = until;
        }
        opts.check_with(&case)
            .with_context(|| format!("{}", dir.join("run.json").display()))?;
        let own_id = run_identity(&st.hash(), opts.volume_m3, opts.parent.as_ref());
        let run_id = if rf.run_id.is_empty() {
            own_id
        } else if rf.run_id != own_id {
            bail!(
                "{}: its state (with the embedded case and laws), volume and parent give the run identity {own_id}, but {} records {}: not this run's state",
                dir.join("state.csv").display(),
                dir.join("run.json").display(),
                rf.run_id
            );
        } else {
            rf.run_id
        };
        if let Some(want) = rf
            .case_sha256
            .as_ref()
            .filter(|w| **w != sha256_hex(&st.case_toml))
        {
            bail!(
                "{}: its embedded case (SHA-256 {}) is not the one {} records ({want}): not this run's state",
                dir.join("state.csv").display(),
                sha256_hex(&st.case_toml),
                dir.join("run.json").display()
            );
        }
        let (cp, owner) = checkpoint::read_owned(&dir.join("checkpoint.bin"))?;
        if let Some(o) = &owner {
            if o.run_id != run_id {
                bail!(
                    "{}: a checkpoint of run {}, but {} is run {run_id}: not this run's checkpoint",
                    dir.join("checkpoint.bin").display(),
                    o.run_id,
                    dir.display()
                );
            }
        }
        if cp.particles.len() != st.particles.len() {
            bail!(
                "{}: a checkpoint of {} particles, but {} holds {}: not this run's checkpoint",
                dir.join("checkpoint.bin").display(),
                cp.particles.len(),
                dir.join("state.csv").display(),
                st.particles.len()
            );
        }
        if cp.step < opts.start_step {
            bail!(
                "{}: checkpoint at step {} is before the run's start (step {}): not this run's checkpoint",
                dir.join("checkpoint.bin").display(),
                cp.step,
                opts.start_step
            );
        }
        let cfg = run_config(&case, &opts)?;
        let sim = Simulation::restore(cfg, cp)?;
        // Cut the time series back to the checkpoint.
        let ts = dir.join("timeseries.csv");
        let text = std::fs::read_to_string(&ts)
            .with_context(|| format!("cannot read {}", ts.display()))?;
        let t_cp = sim.time();
        let mut kept = String::new();
        let columns = TIMESERIES_HEADER.split(',').count();
        for (k, line) in text.lines().enumerate() {
            if k == 0 {
                if line != TIMESERIES_HEADER {
                    bail!(
                        "{}:1: expected the header `{TIMESERIES_HEADER}`",
                        ts.display()
                    );
                }
                kept.push_str(line);
                kept.push('\n');
                continue;
            }
            if line.split(',').count() != columns {
                // A row cut short by a crash (older runs appended rows).
                break;
            }
            let t: f64 = line
                .split(',')
                .next()
                .and_then(|s| s.parse().ok())
                .with_context(|| {
                    format!("{}:{}: no time in the first column", ts.display(), k + 1)
                })?;
            if t <= t_cp * (1.0 + 1e-12) {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        if let Some(o) = &owner {
            if sha256_hex(&kept) != o.series_sha256 {
                bail!(
                    "{}: its rows up to t = {} s are not those the run had written when {} was taken: not this run's time series",
                    ts.display(),
                    t_cp,
                    dir.join("checkpoint.bin").display()
                );
            }
        }
        output::write_atomic(&ts, kept.as_bytes())?;
        write_run_file(dir, &opts, &run_id, &st)?;
        Ok(ShearRun {
            case,
            groups: st.groups,
            opts,
            dir: dir.to_path_buf(),
            sim,
            run_id,
            ts_text: kept,
        })
    }

    /// The owner recorded in this run's checkpoints: its identity and the
    /// hash of its time series so far (rows are written before a checkpoint
    /// is taken, so these are the rows a resume keeps).
    fn owner(&self) -> checkpoint::Owner {
        checkpoint::Owner {
            run_id: self.run_id.clone(),
            series_sha256: sha256_hex(&self.ts_text),
        }
    }

    /// Rewrite `timeseries.csv` from the rows so far (temporary name, rename).
    fn write_timeseries(&self) -> Result<()> {
        output::write_atomic(&self.dir.join("timeseries.csv"), self.ts_text.as_bytes())
    }

    fn append_row(&mut self) -> Result<()> {
        let (to, ti) = wall_torques(&self.sim, &self.groups);
        let cell = Cell::of(&self.case)?;
        let full = (2.0 * std::f64::consts::PI / cell.sector) * (to - ti);
        let (contacts, bridges) = self.sim.contact_counts();
        let ke = self.sim.particles.kinetic_energy();
        let l = mobile_angular_momentum(&self.sim, &self.groups);
        timeseries::push_row(
            &mut self.ts_text,
            &timeseries::Row {
                t: self.sim.time(),
                torque_outer: to,
                torque_inner: ti,
                torque_full: full,
                counts: Some((contacts, bridges)),
                kinetic: Some(ke),
                angular_momentum: l,
            },
        );
        Ok(())
    }

    fn snapshot(&self, k: u64) -> Result<()> {
        let d = self.dir.join("snapshots");
        std::fs::create_dir_all(&d)?;
        let (pr, cr) = snapshot::rows_of_sim(&self.sim, &self.groups);
        snapshot::write(&self.dir, k, &pr, &cr)?;
        output::particles_vtu(
            &d.join(format!("particles_{k:05}.vtu")),
            &self.sim,
            &self.groups,
        )
    }

    /// The last step of the run: its start plus its duration.
    pub fn total_steps(&self) -> u64 {
        self.opts.start_step + (self.opts.duration_s / self.case.dt).round() as u64
    }

    /// The run's own torque series (from its start) and the plateau check
    /// on it.
    fn check(&self, c: &Criteria) -> Option<Check> {
        let (t, x) = self.own_torque().ok()?;
        plateau::check(&t, &x, c).ok()
    }

    fn own_torque(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        let ts = read_timeseries(&self.dir.join("timeseries.csv"))?;
        Ok((ts.t, ts.torque_full))
    }

    /// Run to the end (or until `stop_at_step`, or, with `until_steady`,
    /// until the torque is steady and precise), writing the time series at
    /// the case's output interval, snapshots at the snapshot interval, a
    /// checkpoint at every snapshot interval, every `checkpoint_wall_s` of
    /// wall time and at the end. `progress(done, total)` is called at each
    /// output with the steps of this run (from its start).
    pub fn run(
        &mut self,
        stop_at_step: Option<u64>,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<ShearSummary> {
        Ok(self.run_turn(stop_at_step, None, progress)?.ended())
    }

    /// [`ShearRun::run`] for one turn of about `turn_s` seconds of shear
    /// when given: the run pauses at the next step of the turn grid
    /// ([`turn_grid`], [`turn_end`]) after where it stands, with its time series and
    /// checkpoint written and its steady-state check done there as on
    /// every interval, and no summary (it has not ended). Resumed, it goes
    /// on bit for bit: the grid step is one where an uninterrupted run
    /// checkpoints and checks too, so turns change no result.
    pub fn run_turn(
        &mut self,
        stop_at_step: Option<u64>,
        turn_s: Option<f64>,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<Turn> {
        let start = Instant::now();
        let cpu0 = self.sim.cpu_seconds();
        let step0 = self.sim.step_count();
        let timings0 = self.sim.timings();
        let dt = self.case.dt;
        let every = ((self.case.spec.output.interval / dt).round() as u64).max(1);
        let snap_every = snapshot_steps(&self.case);
        let total = self.total_steps();
        let first = self.opts.start_step;
        let end = stop_at_step.map(|s| s.min(total)).unwrap_or(total);
        // The turn's last step: the next on the turn grid, whatever step
        // the run resumed from.
        let pause = turn_s.map(|t| turn_end(self.sim.step_count(), turn_grid(&self.case, Some(t))));
        let turn_stop = pause.map_or(end, |p| p.min(end));
        let cp_wall = std::time::Duration::from_secs_f64(self.opts.checkpoint_wall_s);
        let mut last_cp = Instant::now();
        let mut output_s = 0.0;
        let mut stopped = "duration reached".to_string();
        // Its goal is met: precise, or at the stop time of its paired rule.
        let mut done = false;
        let mut last_check: Option<Check> = None;
        // A resumed run may be steady already: checked where it stands only
        // on the snapshot grid, where the run uninterrupted checks too (a
        // checkpoint between two intervals is where a kill left it, and
        // stopping there would make the result depend on when that was).
        if let Some(c) = self
            .opts
            .until_steady
            .filter(|_| self.sim.step_count().is_multiple_of(snap_every))
        {
            if let Some(k) = self.check(&c) {
                if k.done {
                    done = true;
                    stopped = stop_reason(&k);
                    last_check = Some(k);
                }
            }
        }
        while !done && self.sim.step_count() < turn_stop {
            let s = self.sim.step_count();
            let next_out = ((s / every) + 1) * every;
            // Snapshot steps need not lie on the output grid.
            let next_snap = ((s / snap_every) + 1) * snap_every;
            let next = next_out.min(next_snap).min(turn_stop);
            let is_snap = self.opts.snapshots && next.is_multiple_of(snap_every);
            if is_snap {
                self.sim.run(next - s - 1)?;
                self.sim.set_recording(true);
                self.sim.step()?;
            } else {
                self.sim.run(next - s)?;
            }
            let t_out = Instant::now();
            if next.is_multiple_of(every) {
                self.append_row()?;
            }
            if is_snap {
                self.snapshot(next / snap_every)?;
                self.sim.set_recording(false);
            }
            let on_grid = next.is_multiple_of(snap_every);
            if on_grid || next == end || last_cp.elapsed() >= cp_wall {
                // The time series first: a checkpoint never runs ahead of it.
                self.write_timeseries()?;
                let cp = self.sim.checkpoint();
                let owner = self.owner();
                checkpoint::write(&self.dir.join("checkpoint.bin"), &cp, &owner)?;
                if on_grid && self.opts.keep_checkpoints {
                    let d = self.dir.join("checkpoints");
                    std::fs::create_dir_all(&d)
                        .with_context(|| format!("cannot create {}", d.display()))?;
                    checkpoint::write(&d.join(checkpoint_name(next)), &cp, &owner)?;
                }
                last_cp = Instant::now();
            }
            if on_grid || next == end {
                let c = self.opts.until_steady.unwrap_or_default();
                if let Some(k) = self.check(&c) {
                    let sim_s = (self.sim.step_count() - step0) as f64 * dt;
                    let rec = SteadyRecord {
                        start_s: first as f64 * dt,
                        simulated_s: self.sim.time(),
                        wall_per_sim_s: start.elapsed().as_secs_f64() / sim_s.max(1e-12),
                        cpu_per_sim_s: cpu0
                            .zip(self.sim.cpu_seconds())
                            .map(|(a, b)| (b - a) / sim_s.max(1e-12)),
                        threads: self.opts.threads,
                        check: k.clone(),
                    };
                    output::write_atomic(
                        &self.dir.join(STEADY_FILE),
                        serde_json::to_string_pretty(&rec)?.as_bytes(),
                    )?;
                    if self.opts.until_steady.is_some() && k.done {
                        done = true;
                        stopped = stop_reason(&k);
                        if next != end {
                            // Make sure the final state is the checkpoint.
                            self.write_timeseries()?;
                            checkpoint::write(
                                &self.dir.join("checkpoint.bin"),
                                &self.sim.checkpoint(),
                                &self.owner(),
                            )?;
                        }
                    }
                    last_check = Some(k);
                }
            }
            output_s += t_out.elapsed().as_secs_f64();
            progress(self.sim.step_count() - first, total - first);
        }
        if !done && self.sim.step_count() < end {
            // The turn is over (its last step is on the grid: the time
            // series and the checkpoint are written).
            return Ok(Turn::Paused {
                at_s: self.sim.time(),
            });
        }
        if self.opts.until_steady.is_some() && !done {
            stopped = match &last_check {
                Some(k) if k.steady => {
                    format!("steady, not precise: {}", k.reasons.join("; "))
                }
                Some(k) => format!("not steady: {}", k.reasons.join("; ")),
                None => "not steady: too few samples for a check".into(),
            };
        }
        let wall = start.elapsed().as_secs_f64();
        let mut summary = self.summary(wall, self.sim.step_count() - step0, timings0)?;
        summary.stages_s = self
            .sim
            .timings()
            .seconds_since(&timings0)
            .into_iter()
            .chain([("output".to_string(), output_s)])
            .collect();
        summary.stopped = stopped;
        if last_check.is_some() {
            summary.steady = last_check;
        }
        output::write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        Ok(Turn::Ended(Box::new(summary)))
    }

    fn summary(
        &self,
        wall: f64,
        steps: u64,
        t0: wetcell_engine::StageTimings,
    ) -> Result<ShearSummary> {
        let ts = read_timeseries(&self.dir.join("timeseries.csv"))?;
        let crit = self.opts.until_steady.unwrap_or_default();
        let check = plateau::check(&ts.t, &ts.torque_full, &crit).ok();
        let est = TorqueEstimate::from_check(check.as_ref(), &ts.t, &ts.torque_full);
        let idx: Vec<usize> = (0..ts.t.len())
            .filter(|&k| ts.t[k] >= est.window.0 - 1e-12)
            .collect();
        let stages = self.sim.timings().shares_since(&t0, None);
        let count = |g: Group| self.groups.iter().filter(|&&x| x == g).count();
        Ok(ShearSummary {
            code: native_name(),
            code_version: native_version(),
            laws: Some(crate::codes::Laws::Profile.as_str().to_string()),
            case: self.case.spec.name.clone(),
            volume_nl: self.opts.volume_m3 * 1e12,
            rupture_distance_m: laws_with_volume(&self.case, self.opts.volume_m3)?
                .bridge
                .rupture_distance(),
            simulated_s: self.sim.time(),
            steps: self.sim.step_count(),
            wall_s: wall,
            steps_per_s: steps as f64 / wall.max(1e-12),
            particles: [
                count(Group::Mobile),
                count(Group::Inner),
                count(Group::Outer),
            ],
            torque_mean_nm: est.mean,
            torque_se_nm: est.se,
            samples: est.samples,
            contacts_mean: if idx.is_empty() {
                f64::NAN
            } else {
                idx.iter().map(|&k| ts.contacts[k]).sum::<f64>() / idx.len() as f64
            },
            bridges_mean: if idx.is_empty() {
                f64::NAN
            } else {
                idx.iter().map(|&k| ts.bridges[k]).sum::<f64>() / idx.len() as f64
            },
            stages,
            stages_s: Default::default(),
            cell: Some(CellInfo::of(&self.case)?),
            run_id: self.run_id.clone(),
            parent: self.opts.parent.clone(),
            window_s: Some(est.window).filter(|w| w.0.is_finite() && w.1.is_finite()),
            steady: check,
            stopped: String::new(),
        })
    }
}

/// Why a run whose check is done ([`Check::done`]) stopped.
fn stop_reason(k: &Check) -> String {
    if k.precise {
        "steady and precise".into()
    } else {
        "steady, its paired differences precise".into()
    }
}

/// File name of the kept checkpoint of `step`.
pub fn checkpoint_name(step: u64) -> String {
    format!("step-{step:012}.bin")
}

/// Times (s) of the checkpoints kept in `dir/checkpoints/`.
pub fn kept_checkpoint_times(dir: &Path, dt: f64) -> Vec<f64> {
    let mut v: Vec<f64> = std::fs::read_dir(dir.join("checkpoints"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_prefix("step-")?
                .strip_suffix(".bin")?
                .parse::<u64>()
                .ok()
        })
        .map(|s| s as f64 * dt)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// Clear every bridge flag of a checkpoint (pairs and walls): the pairs in
/// contact get a bridge at the next force evaluation, the others only on
/// their next contact. Springs, positions and velocities are untouched.
pub fn switch_on_bridges(cp: &mut wetcell_engine::Checkpoint) {
    let b = wetcell_engine::neighbour::BRIDGE;
    for f in cp.list.flags.iter_mut() {
        *f &= !b;
    }
    for f in cp.wall_flags.iter_mut() {
        *f &= !b;
    }
}

/// The engine configuration of a run: the case's cell with the run's volume
/// and threads.
fn run_config(case: &Case, opts: &ShearOptions) -> Result<Config> {
    let cell = Cell::of(case)?;
    Ok(shear_config(
        case,
        &cell,
        laws_with_volume(case, opts.volume_m3)?,
        opts.threads,
    ))
}

fn write_run_file(dir: &Path, opts: &ShearOptions, run_id: &str, st: &State) -> Result<()> {
    let rf = RunFile {
        opts: opts.clone(),
        run_id: run_id.to_string(),
        case_sha256: Some(sha256_hex(&st.case_toml)),
    };
    output::write_atomic(
        &dir.join("run.json"),
        serde_json::to_string_pretty(&rf)?.as_bytes(),
    )
}

/// How a run's turn ended ([`ShearRun::run_turn`]).
#[derive(Debug)]
pub enum Turn {
    /// The run ended (its goal, its duration or its stop step): its summary.
    Ended(Box<ShearSummary>),
    /// The turn is over before the run: it waits at its checkpoint, at
    /// `at_s` seconds of simulated time.
    Paused {
        /// Simulated time of the checkpoint, s.
        at_s: f64,
    },
}

impl Turn {
    /// The summary of a run given no turn, which runs to its end.
    pub fn ended(self) -> ShearSummary {
        match self {
            Turn::Ended(s) => *s,
            Turn::Paused { .. } => unreachable!("a run without a turn runs to its end"),
        }
    }
}

/// Where [`ShearRun::branch_with`] starts in its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BranchPoint {
    /// The parent's final checkpoint.
    End,
    /// The kept checkpoint of this time, s (`shear --branch --at`).
    Time(f64),
    /// The kept (or final) checkpoint of this step (a store's branch spec).
    Step(u64),
}

/// The step a run in `dir` branched from its parent at (its `run.json`);
/// `None` for a run that did not branch.
pub fn branch_step(dir: &Path) -> Result<Option<u64>> {
    Ok(read_run_file(dir)?.opts.parent.map(|p| p.step))
}

/// Steps per snapshot interval (at least 1): the grid on which runs
/// check, checkpoint and write snapshots.
pub fn snapshot_steps(case: &Case) -> u64 {
    ((case.spec.output.snapshot_interval / case.dt).round() as u64).max(1)
}

/// The turn grid, in steps: `turn_s` seconds of shear rounded up to a
/// whole number of snapshot intervals (one interval without a turn). Runs
/// given turns pause on its multiples, counted from step 0, so that where
/// a run pauses is a function of the step alone: a run resumed from a
/// wall-time checkpoint in the middle of a turn pauses where the run that
/// was not interrupted did (it used to pause a whole turn after where it
/// resumed, and a campaign killed and started again then checked its
/// paired rule at other times).
pub fn turn_grid(case: &Case, turn_s: Option<f64>) -> u64 {
    let interval = case.spec.output.snapshot_interval;
    let snap = snapshot_steps(case);
    // Whole intervals counted on the times, so that a turn of three
    // intervals is three whatever the rounding of each to steps.
    let n = turn_s.map_or(1.0, |t| (t / interval - 1e-9).ceil().max(1.0));
    n as u64 * snap
}

/// The turn's last step for a run standing at `step`: the next multiple of
/// the turn grid `grid` ([`turn_grid`]) after it.
pub fn turn_end(step: u64, grid: u64) -> u64 {
    (step / grid + 1) * grid
}

/// The step of the last checkpoint of the run in `dir` (its end, once it
/// is done).
pub fn last_step(dir: &Path) -> Result<u64> {
    Ok(checkpoint::read(&dir.join("checkpoint.bin"))?.step)
}

fn read_run_file(dir: &Path) -> Result<RunFile> {
    let p = dir.join("run.json");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    crate::json::from_str(&text).with_context(|| format!("{}: not a run description", p.display()))
}

/// A run's time series ([`timeseries::read`]).
pub use crate::files::timeseries::{read as read_timeseries, TimeSeries};

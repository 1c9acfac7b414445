//! `wetcell bench`: the same work in every available code, side by side.
//!
//! Two works from state files: (a) the settled bed of 10,000 equal 2.2 mm
//! spheres (`bench-bed`, dry, periodic in x and y on a floor) and (b) the
//! `crosscode` shear cell with bridges, a fixed number of steps. Every timed
//! run is a child process (`wetcell bench-run`, hidden) reaped with `wait4`,
//! so that its peak memory is its own ([`child`]); the child builds the job
//! from the state file ([`bench_job`]) and runs it natively or through the
//! adapters, and reports the loop time (stepping only: LIGGGHTS' `Loop
//! time`, the wall time of YADE's `O.run`, the native step loop) and, for
//! the native engine, the seconds per stage. Statistics in [`stats`],
//! exporters in [`json`] (hyperfine-style) and [`markdown`]; the parity
//! check of a peer against the native engine in `parity.rs`, the scaling
//! series and the paper projection in `scaling.rs`, the machine's
//! provenance (the measured core clock included) in `provenance.rs`.

pub mod child;
pub mod json;
pub mod markdown;
mod parity;
mod provenance;
mod scaling;
pub mod stats;

pub use parity::{parity, parity_tolerances, Parity};
pub use provenance::{core_clock_ghz, load_average, Provenance};
pub use scaling::{paper_projection, scaling, PaperPoint, PaperProjection, ScalePoint, Scaling};

use crate::case::profiles;
use crate::case::{self, Case, Geometry};
use crate::cell::setup;
use crate::codes::{CodeName, Laws};
use crate::files::state;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;
use wetcell_adapters::Job;
use wetcell_engine::{Boundary, DVec3, ParticleInit, Particles, Simulation, StageTimings};

/// Result of one timed run.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Worker threads.
    pub threads: usize,
    /// Particles.
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps, s.
    pub wall_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Particle-steps per second per thread.
    pub per_thread: f64,
    /// Listed pairs per particle at the end.
    pub pairs_per_particle: f64,
    /// Contacts per particle at the end.
    pub contacts_per_particle: f64,
    /// Neighbour list builds during the timed steps.
    pub rebuilds: u64,
    /// Share of wall time per stage.
    pub stages: Vec<(String, f64)>,
}

/// Settle a bed (the `bench-bed` profile or another periodic-box case): drop the particles and damp them (with 20 times the
/// normal damping of the case, to settle quickly) until the kinetic energy is
/// below 1e-4 of the elastic energy, then restore the case's damping.
///
/// With `cache`, a state file of a previous settling is read if it exists,
/// and written after settling otherwise.
pub fn settled_bed(
    case: &str,
    threads: usize,
    progress: bool,
    cache: Option<&Path>,
) -> Result<Simulation> {
    settle_case(&profiles::load(case)?, threads, progress, cache)
}

/// [`settled_bed`] of a case already loaded.
pub fn settle_case(
    case: &Case,
    threads: usize,
    progress: bool,
    cache: Option<&Path>,
) -> Result<Simulation> {
    if let Some(path) = cache.filter(|p| p.exists()) {
        let st = state::read(path)?;
        if st.case_name != case.spec.name {
            anyhow::bail!(
                "{}: state of case `{}`, expected `{}`",
                path.display(),
                st.case_name,
                case.spec.name
            );
        }
        let inits = st.particles;
        if progress {
            eprintln!("read the settled bed from {}", path.display());
        }
        return Ok(Simulation::new(
            setup::engine_config(case, threads),
            Particles::from_inits(&inits),
        )?);
    }
    let mut sim = setup::simulation(case, threads)?;
    let laws = case.laws();
    let mut settle = laws;
    settle.normal.damping *= 20.0;
    sim.set_laws(settle);
    let t0 = Instant::now();
    let mut rounds = 0;
    loop {
        sim.run(2000)?;
        rounds += 1;
        let ke = sim.particles.kinetic_energy();
        let ee = sim.elastic_energy();
        if progress {
            eprintln!(
                "settling: t = {:.3} s, kinetic {:.3e} J, elastic {:.3e} J ({:.0} s wall)",
                sim.time(),
                ke,
                ee,
                t0.elapsed().as_secs_f64()
            );
        }
        if (sim.time() > 0.2 && ke < 1e-4 * ee) || rounds >= 100 {
            break;
        }
    }
    sim.set_laws(laws);
    if let Some(path) = cache {
        let groups = vec![state::Group::Mobile; sim.particles.len()];
        let st = state::State::from_particles(
            &case.spec.name,
            &case.to_toml(),
            sim.time(),
            &sim.particles,
            &groups,
        );
        state::write(path, &st)?;
    }
    Ok(sim)
}

/// Time `steps` steps from the settled state with `threads` threads.
pub fn time_run(settled: &Simulation, threads: usize, steps: u64) -> Result<BenchResult> {
    let mut cfg = settled.config().clone();
    cfg.threads = threads;
    let particles: Particles = settled.particles.clone();
    let mut sim = Simulation::new(cfg, particles).context("bench set-up")?;
    sim.run(200)?; // warm-up
    let before: StageTimings = sim.timings();
    let t0 = Instant::now();
    sim.run(steps)?;
    let wall = t0.elapsed().as_secs_f64();
    let after = sim.timings();
    let n = sim.particles.len();
    let stages = after.shares_since(&before, Some(wall));
    let rate = n as f64 * steps as f64 / wall;
    let (contacts, _) = sim.contact_counts();
    Ok(BenchResult {
        threads,
        particles: n,
        steps,
        wall_s: wall,
        particle_steps_per_s: rate,
        per_thread: rate / threads as f64,
        pairs_per_particle: sim.neighbour_list().len() as f64 / n as f64,
        contacts_per_particle: contacts as f64 / n as f64,
        rebuilds: after.rebuilds - before.rebuilds,
        stages,
    })
}

/// The bench-bed case scaled in x and y by `1/side` ... `side` times (its
/// count by `side^2`): `side = 0.5` gives the 2,500-particle bed of the same
/// depth, the seed of the scaling beds.
pub fn bed_case(base: &Case, factor: f64) -> Result<Case> {
    let mut spec = base.spec.clone();
    let Geometry::PeriodicBox { lx, ly, .. } = &mut spec.geometry else {
        bail!("case `{}` is not a periodic box", base.spec.name);
    };
    *lx *= factor;
    *ly *= factor;
    let count = spec.particles.count.unwrap_or(0) as f64 * factor * factor;
    spec.particles.count = Some(count.round() as _);
    spec.name = format!("{}-{}", base.spec.name, count.round() as u64);
    Ok(Case::from_spec(
        &spec,
        &format!("{} scaled by {factor}", base.origin),
    )?)
}

/// Which work a run does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Work {
    /// (a) The settled bed, dry.
    Bed,
    /// (b) The crosscode shear cell with bridges.
    Shear,
    /// (b) dry: the same cell and state at 0 nl, where every code joins
    /// (LAMMPS has no bridge law).
    ShearDry,
}

impl Work {
    /// Short label.
    pub fn label(self) -> &'static str {
        match self {
            Work::Bed => "(a) settled bed, dry",
            Work::Shear => "(b) crosscode shear cell, wet",
            Work::ShearDry => "(b) crosscode shear cell, dry",
        }
    }
}

/// One timed run, as the parent hands it to the `bench-run` worker.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunSpec {
    /// The work.
    pub work: Work,
    /// The code.
    pub code: CodeName,
    /// Threads (native, YADE) or MPI ranks (LIGGGHTS).
    pub width: usize,
    /// State file of the work.
    pub state: PathBuf,
    /// Steps.
    pub steps: u64,
    /// Bed only: copies of the bed in x and in y (1: as is).
    pub tile: usize,
    /// The laws: a code's own ([`crate::codes::CodeName::own_laws`]); the
    /// native engine also runs each peer's, for the native/peer pair.
    pub laws: crate::codes::Laws,
    /// Run directory (external codes write their input and output there).
    pub dir: PathBuf,
}

/// What the worker reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WorkerResult {
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Wall time of the stepping, s.
    pub loop_s: f64,
    /// Native only: seconds per stage (the engine's five, plus `output`).
    pub stages_s: Vec<(String, f64)>,
    /// Native only: neighbour-list builds.
    pub rebuilds: u64,
    /// The code's version line.
    pub version: String,
}

/// The particles of a periodic bed wrapped into `[0, lx) x [0, ly)` and
/// copied `tile x tile` times (the copy at `(a lx, b ly)`); ids renumbered.
pub fn tile_bed(p: &[ParticleInit], lx: f64, ly: f64, tile: usize) -> Vec<ParticleInit> {
    let mut out = Vec::with_capacity(p.len() * tile * tile);
    for a in 0..tile {
        for b in 0..tile {
            for q in p {
                let mut q = q.clone();
                q.position = DVec3::new(
                    q.position.x.rem_euclid(lx) + a as f64 * lx,
                    q.position.y.rem_euclid(ly) + b as f64 * ly,
                    q.position.z,
                );
                q.id = out.len() as u64;
                out.push(q);
            }
        }
    }
    out
}

/// The case embedded in a state file.
pub fn state_case(path: &Path, st: &state::State) -> Result<Case> {
    Ok(case::parse(&path.display().to_string(), &st.case_toml)?)
}

/// The job of a run spec: the same for every code, with the spec's laws.
pub fn bench_job(spec: &RunSpec) -> Result<Job> {
    let st = state::read(&spec.state)?;
    let case = state_case(&spec.state, &st)?;
    let mut job = match spec.work {
        Work::Bed => {
            let mut cfg = setup::engine_config(&case, 1);
            let Boundary::PeriodicXY { lx, ly } = cfg.boundary else {
                bail!(
                    "{}: case `{}` is not a periodic bed; --bed takes the state of a `periodic_box` case",
                    spec.state.display(),
                    case.spec.name
                );
            };
            let t = spec.tile.max(1);
            cfg.boundary = Boundary::PeriodicXY {
                lx: lx * t as f64,
                ly: ly * t as f64,
            };
            Job {
                name: format!("bench bed {}x{}", t, t),
                config: cfg,
                particles: tile_bed(&st.particles, lx, ly, t),
                steps: spec.steps,
                every: spec.steps.max(1),
                trajectory: false,
                torque_groups: vec![],
                momentum_group: vec![],
                snapshot_every: 0,
            }
        }
        Work::Shear | Work::ShearDry => {
            if !matches!(case.spec.geometry, Geometry::ShearCell(ref c) if c.sector_angle_deg == 360.0)
            {
                bail!(
                    "{}: case `{}` is not a full 360 degree shear cell; --shear-state takes a state of `wetcell prepare --profile crosscode`",
                    spec.state.display(),
                    case.spec.name
                );
            }
            let volume = if spec.work == Work::ShearDry {
                0.0
            } else {
                case.bridge_volume
            };
            // The runner's job (crate::run::job: the laws applied), timed
            // without snapshots.
            let mut job =
                crate::run::job(&case, &st, spec.laws, volume, spec.steps as f64 * case.dt)?;
            job.steps = spec.steps;
            job.snapshot_every = 0;
            return Ok(job);
        }
    };
    job = spec.laws.apply(&job);
    Ok(job)
}

/// The native engine's configuration for a job with `threads` threads.
pub(super) fn native_sim(job: &Job, threads: usize) -> Result<Simulation> {
    let mut cfg = job.config.clone();
    cfg.threads = threads.max(1);
    if cfg.boundary == (Boundary::Sector { n: 1 }) {
        cfg.boundary = Boundary::Open;
    }
    Ok(Simulation::new(cfg, Particles::from_inits(&job.particles))?)
}

/// Run a spec in this process (the `bench-run` worker).
pub fn run_worker(spec: &RunSpec) -> Result<WorkerResult> {
    let job = bench_job(spec)?;
    std::fs::create_dir_all(&spec.dir)
        .with_context(|| format!("cannot create {}", spec.dir.display()))?;
    match spec.code {
        CodeName::Native => {
            let mut sim = native_sim(&job, spec.width)?;
            let before: StageTimings = sim.timings();
            let path = spec.dir.join("torque.csv");
            let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
            let every = job.every.max(1);
            let mut output = 0.0;
            let t0 = Instant::now();
            let mut done = 0;
            while done < job.steps {
                let next = ((done / every + 1) * every).min(job.steps);
                sim.run(next - done)?;
                done = next;
                if !job.torque_groups.is_empty() {
                    // The torque output every code writes: (x cross F + T)_z per group.
                    let t = Instant::now();
                    let p = &sim.particles;
                    let row: Vec<String> = job
                        .torque_groups
                        .iter()
                        .map(|(_, m)| {
                            let tz: f64 = m
                                .iter()
                                .map(|&i| p.pos[i].cross(p.force[i]).z + p.torque[i].z)
                                .sum();
                            format!("{tz:e}")
                        })
                        .collect();
                    use std::io::Write;
                    writeln!(f, "{done},{}", row.join(","))?;
                    output += t.elapsed().as_secs_f64();
                }
            }
            let loop_s = t0.elapsed().as_secs_f64();
            let after = sim.timings();
            let mut stages_s = after.seconds_since(&before);
            stages_s.push(("output".into(), output));
            Ok(WorkerResult {
                particles: job.particles.len(),
                steps: job.steps,
                loop_s,
                stages_s,
                rebuilds: after.rebuilds - before.rebuilds,
                version: crate::codes::native::version_line(),
            })
        }
        CodeName::Liggghts | CodeName::Yade | CodeName::Lammps => {
            let code = spec.code.open(spec.width);
            let out = wetcell_adapters::run_job(code.as_ref(), &job, Some(&spec.dir))?;
            let log = match spec.code {
                CodeName::Liggghts => Some(wetcell_adapters::liggghts::LOG),
                CodeName::Lammps => Some(wetcell_adapters::lammps::LOG),
                CodeName::Yade | CodeName::Native => None,
            };
            let loop_s = if let Some(log) = log {
                let p = spec.dir.join(log);
                let text = String::from_utf8_lossy(&std::fs::read(&p)?).into_owned();
                let (t, n) = wetcell_adapters::family::loop_time(&text)
                    .with_context(|| format!("{}: no `Loop time` line", p.display()))?;
                if n != job.steps {
                    bail!(
                        "{}: the last run has {n} steps, expected {}",
                        p.display(),
                        job.steps
                    );
                }
                t
            } else {
                let p = spec.dir.join(wetcell_adapters::yade::LOOP_TIME);
                std::fs::read_to_string(&p)
                    .with_context(|| format!("cannot read {}", p.display()))?
                    .trim()
                    .parse()
                    .with_context(|| format!("{}: not a number", p.display()))?
            };
            Ok(WorkerResult {
                particles: job.particles.len(),
                steps: job.steps,
                loop_s,
                stages_s: vec![],
                rebuilds: 0,
                version: out.version,
            })
        }
    }
}

/// One run of a measurement.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// Process wall time (start-up and input included), s.
    pub wall_s: f64,
    /// Loop time (stepping only), s.
    pub loop_s: f64,
    /// User CPU time of the process tree, s.
    pub user_s: f64,
    /// System CPU time, s.
    pub system_s: f64,
    /// Peak resident set of the largest process, bytes.
    pub max_rss_bytes: u64,
    /// Native only: seconds per stage.
    pub stages_s: Vec<(String, f64)>,
}

/// Repeated runs of one spec.
#[derive(Clone, Debug, Serialize)]
pub struct Measurement {
    /// The spec (of the last run; the run directory is reused).
    pub spec: RunSpec,
    /// The code's version line.
    pub version: String,
    /// Particles.
    pub particles: usize,
    /// The runs after the warm-up.
    pub runs: Vec<RunRecord>,
    /// Particle-steps per second of each run (from the loop time).
    pub rate: stats::Summary,
    /// Loop time, s.
    pub loop_s: stats::Summary,
    /// Process wall time, s.
    pub wall_s: stats::Summary,
    /// Median particle-steps per second per core (threads or ranks).
    pub rate_per_core: f64,
    /// Largest peak resident set over the runs, bytes.
    pub max_rss_bytes: u64,
    /// Native only: median seconds per stage.
    pub stages_s: Vec<(String, f64)>,
}

impl Measurement {
    /// Label: code and width.
    pub fn label(&self) -> String {
        let unit = self.spec.code.width_unit();
        let s = if self.spec.width == 1 { "" } else { "s" };
        let laws = if self.spec.laws != Laws::Profile && self.spec.code == CodeName::Native {
            format!(" ({} laws)", self.spec.laws)
        } else {
            String::new()
        };
        format!("{} {} {unit}{s}{laws}", self.spec.code, self.spec.width)
    }
}

/// Run `spec` once in a child process (`wetcell bench-run`).
pub fn run_child(spec: &RunSpec) -> Result<(child::ChildRun, WorkerResult)> {
    let exe = std::env::current_exe().context("cannot find the wetcell binary")?;
    let mut cmd = std::process::Command::new(&exe);
    cmd.arg("bench-run").arg(serde_json::to_string(spec)?);
    let r = child::run(cmd)?;
    if r.exit_code != 0 {
        bail!(
            "{} {} failed (exit {}); its run directory: {}",
            spec.code,
            spec.width,
            r.exit_code,
            spec.dir.display()
        );
    }
    let line = r.stdout.lines().last().unwrap_or("");
    let w: WorkerResult = serde_json::from_str(line)
        .with_context(|| format!("bench-run printed `{line}`, not a result"))?;
    Ok((r, w))
}

/// Run `spec` in a child process `runs` times after a warm-up run of
/// `warmup_steps` steps (not recorded; 0: none).
pub fn measure(spec: &RunSpec, runs: usize, warmup_steps: u64) -> Result<Measurement> {
    Ok(measure_interleaved(std::slice::from_ref(spec), runs, warmup_steps, &mut |_| {})?.remove(0))
}

/// Measure several specs side by side: one warm-up run of each, then
/// `runs` rounds, each running every spec once in turn, so that a change of
/// the machine's load during the invocation falls on every code alike.
pub fn measure_interleaved(
    specs: &[RunSpec],
    runs: usize,
    warmup_steps: u64,
    say: &mut dyn FnMut(&str),
) -> Result<Vec<Measurement>> {
    if warmup_steps > 0 {
        for spec in specs {
            let mut w = spec.clone();
            w.steps = warmup_steps;
            run_child(&w)?;
        }
    }
    let mut records: Vec<Vec<RunRecord>> = vec![vec![]; specs.len()];
    let mut last: Vec<Option<WorkerResult>> = vec![None; specs.len()];
    for round in 0..runs.max(1) {
        for (k, spec) in specs.iter().enumerate() {
            let (r, w) = run_child(spec)?;
            say(&format!(
                "    round {}: {} {}: loop {:.3} s",
                round + 1,
                spec.code,
                spec.width,
                w.loop_s
            ));
            records[k].push(RunRecord {
                wall_s: r.wall_s,
                loop_s: w.loop_s,
                user_s: r.user_s,
                system_s: r.system_s,
                max_rss_bytes: r.max_rss_bytes,
                stages_s: w.stages_s.clone(),
            });
            last[k] = Some(w);
        }
    }
    let mut out = Vec::new();
    for ((spec, records), w) in specs.iter().zip(records).zip(last) {
        let w = w.expect("at least one run");
        let ps = w.particles as f64 * w.steps as f64;
        let rates: Vec<f64> = records.iter().map(|r| ps / r.loop_s).collect();
        let rate = stats::summary(&rates);
        let stages_s = w
            .stages_s
            .iter()
            .enumerate()
            .map(|(k, (name, _))| {
                let v: Vec<f64> = records.iter().map(|r| r.stages_s[k].1).collect();
                (name.clone(), stats::median(&v))
            })
            .collect();
        out.push(Measurement {
            spec: spec.clone(),
            version: w.version,
            particles: w.particles,
            rate_per_core: rate.median / spec.width as f64,
            rate,
            loop_s: stats::summary(&records.iter().map(|r| r.loop_s).collect::<Vec<_>>()),
            wall_s: stats::summary(&records.iter().map(|r| r.wall_s).collect::<Vec<_>>()),
            max_rss_bytes: records.iter().map(|r| r.max_rss_bytes).max().unwrap_or(0),
            runs: records,
            stages_s,
        });
    }
    Ok(out)
}

/// A native/peer ratio measured in one invocation.
#[derive(Clone, Debug, Serialize)]
pub struct Ratio {
    /// The work.
    pub work: Work,
    /// The peer code.
    pub peer: CodeName,
    /// Threads of the native run and ranks or threads of the peer's.
    pub width: usize,
    /// Native median particle-steps/s over the peer's (per core alike, same width).
    pub native_over_peer: f64,
    /// The target for this pair (5 for LIGGGHTS, 30 for YADE).
    pub target: f64,
}

/// Everything one `wetcell bench` invocation measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Machine and versions.
    pub provenance: Provenance,
    /// Repetitions per measurement (after one warm-up run).
    pub runs: usize,
    /// Steps of the warm-up run.
    pub warmup_steps: u64,
    /// Every measurement, in the order run.
    pub measurements: Vec<Measurement>,
    /// Native/peer ratios.
    pub ratios: Vec<Ratio>,
    /// Native 2 threads over 1 thread, per work (target 1.8).
    pub speedup_2_over_1: Vec<(Work, f64)>,
    /// Parity checks.
    pub parity: Vec<Parity>,
    /// Codes skipped, with the reason.
    pub skipped: Vec<String>,
    /// The scaling series (when asked for).
    pub scaling: Option<Scaling>,
    /// The paper-sweep projection (when asked for).
    pub paper: Option<PaperProjection>,
}

impl BenchReport {
    /// Fill in the ratios and speed-ups from the measurements.
    pub fn derive(&mut self) {
        self.ratios.clear();
        self.speedup_2_over_1.clear();
        let find = |work: Work, code: CodeName, width: usize, laws: Laws| {
            self.measurements.iter().find(|m| {
                m.spec.work == work
                    && m.spec.code == code
                    && m.spec.width == width
                    && m.spec.laws == laws
            })
        };
        for work in [Work::Bed, Work::Shear, Work::ShearDry] {
            for m in &self.measurements {
                if m.spec.work != work || m.spec.code == CodeName::Native {
                    continue;
                }
                let yade = m.spec.code == CodeName::Yade;
                // The native run of the same job (the peer's laws, where measured).
                let n = find(work, CodeName::Native, m.spec.width, m.spec.laws)
                    .or_else(|| find(work, CodeName::Native, m.spec.width, Laws::Profile));
                if let Some(n) = n {
                    self.ratios.push(Ratio {
                        work,
                        peer: m.spec.code,
                        width: m.spec.width,
                        native_over_peer: n.rate.median / m.rate.median,
                        target: if yade { 30.0 } else { 5.0 },
                    });
                }
            }
            if let (Some(a), Some(b)) = (
                find(work, CodeName::Native, 1, Laws::Profile),
                find(work, CodeName::Native, 2, Laws::Profile),
            ) {
                self.speedup_2_over_1
                    .push((work, b.rate.median / a.rate.median));
            }
        }
    }
}

/// The paper's sweep of bridge volumes, nl (`harness/profiles/paper.toml`).
pub const PAPER_VOLUMES_NL: [f64; 10] = [0.0, 1.0, 2.0, 4.2, 8.0, 14.0, 20.0, 75.0, 140.0, 200.0];

/// Simulated seconds per volume of the paper sweep.
pub const PAPER_DURATION_S: f64 = 50.0;

/// What `wetcell bench` was asked for (its command-line options).
#[derive(Clone, Debug, clap::Args)]
pub struct Options {
    /// Works: bed (a), shear (b, wet: the case's 20 nl), shear-dry (b at
    /// 0 nl, where LAMMPS joins).
    #[arg(long, default_value = "bed,shear,shear-dry", value_delimiter = ',')]
    pub work: Vec<Work>,
    /// Codes (missing ones are skipped with the reason).
    #[arg(
        long,
        default_value = "native,liggghts,yade,lammps",
        value_delimiter = ','
    )]
    pub codes: Vec<CodeName>,
    /// Threads (native, YADE) and MPI ranks (LIGGGHTS) to time.
    #[arg(long, default_value = "1,2", value_delimiter = ',')]
    pub widths: Vec<usize>,
    /// Timed steps of the bed (a).
    #[arg(long, default_value_t = 20000)]
    pub steps: u64,
    /// Timed steps of the shear cell (b).
    #[arg(long, default_value_t = 2000)]
    pub shear_steps: u64,
    /// Timed runs per code and width, after one warm-up run.
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Steps of the warm-up run (0: none).
    #[arg(long, default_value_t = 500)]
    pub warmup_steps: u64,
    /// Steps of the parity check of each peer against native (0: none).
    #[arg(long, default_value_t = 200)]
    pub parity_steps: u64,
    /// The bed: a profile or case file with a periodic-box geometry.
    #[arg(long, default_value = "bench-bed")]
    pub case: String,
    /// State file of the settled bed: read if it exists, else written after settling.
    #[arg(long)]
    pub bed: Option<PathBuf>,
    /// State of the crosscode cell for (b) (`wetcell prepare --profile crosscode --out DIR` writes DIR/state.csv).
    #[arg(long)]
    pub shear_state: Option<PathBuf>,
    /// Also time native beds of 2,500, 10,000, 40,000 and 160,000 particles
    /// (tiles of a settled 2,500 bed; this state file is read or written).
    #[arg(long)]
    pub scaling_bed: Option<PathBuf>,
    /// Particle-steps per size of the scaling series.
    #[arg(long, default_value_t = 4e7)]
    pub scaling_budget: f64,
    /// Also project the paper sweep from a prepared `paper` state (`wetcell prepare --profile paper`).
    #[arg(long)]
    pub paper_state: Option<PathBuf>,
    /// Steps timed per volume and thread count for the projection.
    #[arg(long, default_value_t = 1000)]
    pub paper_steps: u64,
    /// Directory of the runs' inputs and outputs (default: a temporary one).
    #[arg(long)]
    pub dir: Option<PathBuf>,
}

/// Run the whole benchmark; `say` gets progress lines.
pub fn run(o: &Options, say: &mut dyn FnMut(&str)) -> Result<BenchReport> {
    let mut prov = Provenance::now();
    // Without --dir, a temporary folder removed when the benchmark ends.
    let tmp;
    let dir = match &o.dir {
        Some(d) => d.clone(),
        None => {
            tmp = tempfile::Builder::new()
                .prefix("wetcell-bench-")
                .tempdir()
                .context("cannot create a temporary folder for the benchmark (give --dir)")?;
            tmp.path().to_path_buf()
        }
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut report = BenchReport {
        provenance: prov.clone(),
        runs: o.runs.max(1),
        warmup_steps: o.warmup_steps,
        measurements: vec![],
        ratios: vec![],
        speedup_2_over_1: vec![],
        parity: vec![],
        skipped: vec![],
        scaling: None,
        paper: None,
    };
    prov.codes
        .push(("native".into(), crate::codes::native::version_line()));
    let mut available = vec![];
    for &name in &o.codes {
        if !name.is_external() {
            continue;
        }
        match name.open(1).version() {
            Ok(v) => {
                prov.codes.push((name.to_string(), v));
                available.push(name);
            }
            Err(e) => report.skipped.push(format!("{name}: {e}")),
        }
    }
    for &work in &o.work {
        let (state, steps) = match work {
            Work::Bed => {
                let path = o.bed.clone().unwrap_or_else(|| dir.join("bed-state.csv"));
                if !path.exists() {
                    say("settling the bench bed (10,000 spheres of 2.2 mm) ...");
                }
                settled_bed(&o.case, 2, false, Some(&path))?;
                (path, o.steps)
            }
            Work::Shear | Work::ShearDry => match &o.shear_state {
                Some(p) => (p.clone(), o.shear_steps),
                None => {
                    report.skipped.push(format!("{}: no --shear-state (make one with `wetcell prepare --profile crosscode --out DIR`, then pass DIR/state.csv)", work.label()));
                    continue;
                }
            },
        };
        let spec = |code: CodeName, width: usize, laws: Laws| RunSpec {
            work,
            code,
            width,
            state: state.clone(),
            steps,
            tile: 1,
            laws,
            dir: dir.join(format!("{work:?}-{code}-{width}{}", laws.dir_tag(code))),
        };
        // Which peers can express this work.
        let mut peers: Vec<CodeName> = vec![];
        for &name in &available {
            let job = bench_job(&spec(name, 1, name.own_laws()))?;
            match name.open(1).check(&job) {
                Ok(()) => peers.push(name),
                Err(e) => report.skipped.push(format!("{}: {e}", work.label())),
            }
        }
        let mut planned = peers.clone();
        if o.codes.contains(&CodeName::Native) {
            planned.insert(0, CodeName::Native);
        }
        for &width in &o.widths {
            let mut todo = vec![];
            for (name, laws) in crate::codes::plan(&planned) {
                todo.push(spec(name, width, laws));
            }
            say(&format!(
                "{}: width {width}: {} in turn, {} rounds ...",
                work.label(),
                todo.iter()
                    .map(|s| format!(
                        "{}{}",
                        s.code,
                        if s.laws != Laws::Profile && s.code == CodeName::Native {
                            format!(" ({} laws)", s.laws)
                        } else {
                            String::new()
                        }
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
                o.runs.max(1)
            ));
            for m in measure_interleaved(&todo, o.runs, o.warmup_steps, say)? {
                say(&format!(
                    "    {}: {:.3e} particle-steps/s (median; {:.3e}..{:.3e})",
                    m.label(),
                    m.rate.median,
                    m.rate.min,
                    m.rate.max
                ));
                report.measurements.push(m);
            }
        }
        if o.parity_steps > 0 {
            for c in &peers {
                say(&format!(
                    "{}: parity of {c} with native over {} steps ...",
                    work.label(),
                    o.parity_steps
                ));
                match parity(
                    work,
                    &state,
                    *c,
                    o.parity_steps,
                    &dir.join(format!("parity-{work:?}-{c}")),
                ) {
                    Ok(p) => report.parity.push(p),
                    Err(e) => report
                        .skipped
                        .push(format!("parity of {c} on {}: {e:#}", work.label())),
                }
            }
        }
    }
    if let Some(seed) = &o.scaling_bed {
        let base = profiles::load(&o.case)?;
        let case = bed_case(&base, 0.5)?;
        if !seed.exists() {
            say("settling the 2,500-particle seed bed of the scaling series ...");
        }
        settle_case(&case, 2, false, Some(seed))?;
        say("scaling series: 2,500, 10,000, 40,000, 160,000 particles, 1 thread ...");
        report.scaling = Some(scaling(
            seed,
            &[1, 2, 4, 8],
            1,
            o.scaling_budget,
            o.runs,
            &dir,
        )?);
    }
    if let Some(p) = &o.paper_state {
        say("paper sweep projection: 10 volumes at 1 and 2 threads ...");
        report.paper = Some(paper_projection(
            p,
            &PAPER_VOLUMES_NL,
            PAPER_DURATION_S,
            o.paper_steps,
        )?);
    }
    prov.load_end = load_average();
    report.provenance = prov;
    report.derive();
    Ok(report)
}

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
//! exporters in [`json`] (hyperfine-style) and [`markdown`].

pub mod child;
pub mod json;
pub mod markdown;
pub mod stats;

use crate::case::profiles;
use crate::case::{self, Case, Geometry};
use crate::cell::setup;
use crate::cell::shearcell;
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
fn native_sim(job: &Job, threads: usize) -> Result<Simulation> {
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

/// Parity of a peer with the native engine on the first steps of a work.
#[derive(Clone, Debug, Serialize)]
pub struct Parity {
    /// The work.
    pub work: Work,
    /// The peer.
    pub code: CodeName,
    /// Steps compared.
    pub steps: u64,
    /// Largest position difference over the particles, in diameters.
    pub max_dx_over_d: f64,
    /// Largest velocity difference over the largest native speed.
    pub max_dv_over_vmax: f64,
    /// Relative difference of the total kinetic energy.
    pub kinetic_rel: f64,
    /// Tolerance on `max_dx_over_d`.
    pub tol_dx: f64,
    /// Tolerance on `kinetic_rel`.
    pub tol_kinetic: f64,
    /// Both within tolerance.
    pub pass: bool,
}

/// Tolerances of the parity check (dx/d, relative kinetic energy) per code:
/// LIGGGHTS runs the same laws and the same floor, so its states agree to
/// round-off growth; YADE clips the normal force, puts the floor contact point
/// on the plane ([`wetcell_adapters::yade::periodic_floors`])
/// and integrates a leapfrog in another order, so it gets wider bounds.
pub fn parity_tolerances(code: CodeName) -> (f64, f64) {
    match code {
        // LAMMPS runs the same laws, its levers included (the full radii:
        // `laws = lammps` sets them natively).
        CodeName::Liggghts | CodeName::Lammps => (1e-6, 1e-3),
        CodeName::Yade | CodeName::Native => (1e-4, 5e-2),
    }
}

/// Run `steps` steps of the work natively and in `code` and compare the
/// final positions, velocities and the kinetic energy (the YADE job for
/// YADE, run natively too).
pub fn parity(work: Work, state: &Path, code: CodeName, steps: u64, dir: &Path) -> Result<Parity> {
    let spec = RunSpec {
        work,
        code,
        width: 1,
        state: state.to_path_buf(),
        steps,
        tile: 1,
        laws: code.own_laws(),
        dir: dir.to_path_buf(),
    };
    let mut job = bench_job(&spec)?;
    job.trajectory = true;
    job.every = steps;
    job.torque_groups.clear();
    job.momentum_group.clear();
    let mut sim = native_sim(&job, 1)?;
    if code == CodeName::Yade {
        sim = native_sim(&leapfrog_start(&job, &sim), 1)?;
    }
    sim.run(steps)?;
    let peer = code.open(1);
    let out = wetcell_adapters::run_job(peer.as_ref(), &job, Some(dir))?;
    let traj = out
        .outputs
        .trajectory
        .context("the peer wrote no trajectory")?;
    let (pos, vel) = (
        traj.pos.last().context("empty trajectory")?,
        traj.vel.last().context("empty trajectory")?,
    );
    let period = match job.config.boundary {
        Boundary::PeriodicXY { lx, ly } => Some((lx, ly)),
        _ => None,
    };
    let p = &sim.particles;
    let (mut dx, mut dv, mut vmax, mut ke_n, mut ke_p) = (0.0f64, 0.0f64, 0.0f64, 0.0, 0.0);
    for i in 0..p.len() {
        if !p.motion[i].is_free() {
            continue;
        }
        let mut d = pos[i] - p.pos[i];
        if let Some((lx, ly)) = period {
            d.x -= lx * (d.x / lx).round();
            d.y -= ly * (d.y / ly).round();
        }
        dx = dx.max(d.length() / (2.0 * p.radius[i]));
        dv = dv.max((vel[i] - p.vel[i]).length());
        vmax = vmax.max(p.vel[i].length());
        let m = 1.0 / p.inv_mass[i];
        ke_n += 0.5 * m * p.vel[i].length_squared();
        ke_p += 0.5 * m * vel[i].length_squared();
    }
    let kinetic_rel = (ke_p - ke_n).abs() / ke_n.max(1e-300);
    let (tol_dx, tol_kinetic) = parity_tolerances(code);
    Ok(Parity {
        work,
        code,
        steps,
        max_dx_over_d: dx,
        max_dv_over_vmax: dv / vmax.max(1e-300),
        kinetic_rel,
        tol_dx,
        tol_kinetic,
        pass: dx <= tol_dx && kinetic_rel <= tol_kinetic,
    })
}

/// The job whose native run follows YADE's reading of `job`'s state.
/// YADE's leapfrog takes a state's velocities as those half a step before
/// (`v(-dt/2)`: its first step adds the whole `a(0) dt`), the native velocity
/// Verlet as those at `t = 0` (its first half kick adds `a(0) dt/2`). Started
/// from `v(0) + a(0) dt/2` (`a(0)` from `sim`'s initial forces and gravity),
/// the native run has YADE's first half-step velocities, so that the parity
/// compares the laws and not the two readings of the same file: in a cell
/// with falling or accelerating particles the readings alone part by
/// `a dt t / 2` (2.8e-4 diameters after 200 steps of the crosscode cell,
/// 5.5e-5 once aligned; the settled bed is at rest and barely changes).
fn leapfrog_start(job: &Job, sim: &Simulation) -> Job {
    let mut out = job.clone();
    let (g, h) = (job.config.gravity, 0.5 * job.config.dt);
    let p = &sim.particles;
    for (k, q) in out.particles.iter_mut().enumerate() {
        if q.motion.is_free() {
            q.velocity += h * (p.force[k] * p.inv_mass[k] + g);
        }
    }
    out
}

/// One bed size of the scaling series.
#[derive(Clone, Debug, Serialize)]
pub struct ScalePoint {
    /// Particles.
    pub particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// The measurement.
    pub measurement: Measurement,
    /// Median cost per particle-step, s.
    pub s_per_particle_step: f64,
    /// Peak resident set per particle, bytes.
    pub rss_per_particle: f64,
}

/// The scaling series: native cost per particle-step over bed sizes.
#[derive(Clone, Debug, Serialize)]
pub struct Scaling {
    /// Threads.
    pub threads: usize,
    /// The sizes.
    pub points: Vec<ScalePoint>,
    /// Log-log slope of the loop time per step against the particle count
    /// (1: linear cost).
    pub slope: f64,
    /// Marginal memory per particle between the smallest and the largest
    /// bed (peak RSS difference over the particle difference), bytes.
    pub marginal_rss_per_particle: f64,
}

/// Time the native engine on the seed bed tiled `tiles` times in x and y
/// (`t^2` copies), `budget` particle-steps per size (at least 200 steps).
pub fn scaling(
    seed: &Path,
    tiles: &[usize],
    threads: usize,
    budget: f64,
    runs: usize,
    dir: &Path,
) -> Result<Scaling> {
    let n0 = state::read(seed)?.particles.len();
    let mut points = Vec::new();
    for &t in tiles {
        let n = n0 * t * t;
        let steps = ((budget / n as f64).round() as u64).max(200);
        let spec = RunSpec {
            work: Work::Bed,
            code: CodeName::Native,
            width: threads,
            state: seed.to_path_buf(),
            steps,
            tile: t,
            laws: Laws::Profile,
            dir: dir.join(format!("scale-{n}")),
        };
        let m = measure(&spec, runs, 0)?;
        points.push(ScalePoint {
            particles: n,
            steps,
            s_per_particle_step: 1.0 / m.rate.median,
            rss_per_particle: m.max_rss_bytes as f64 / n as f64,
            measurement: m,
        });
    }
    let x: Vec<f64> = points.iter().map(|p| p.particles as f64).collect();
    let y: Vec<f64> = points
        .iter()
        .map(|p| p.s_per_particle_step * p.particles as f64)
        .collect();
    let (a, b) = (points.first(), points.last());
    let marginal = match (a, b) {
        (Some(a), Some(b)) if b.particles > a.particles => {
            (b.measurement.max_rss_bytes as f64 - a.measurement.max_rss_bytes as f64)
                / (b.particles - a.particles) as f64
        }
        _ => f64::NAN,
    };
    Ok(Scaling {
        threads,
        slope: stats::log_log_slope(&x, &y),
        marginal_rss_per_particle: marginal,
        points,
    })
}

/// Measured cost of one bridge volume of the paper profile.
#[derive(Clone, Debug, Serialize)]
pub struct PaperPoint {
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Seconds per step at 1 thread.
    pub s_per_step_1: f64,
    /// Seconds per step at 2 threads.
    pub s_per_step_2: f64,
}

/// Projection of the paper sweep's wall time from measured throughput.
#[derive(Clone, Debug, Serialize)]
pub struct PaperProjection {
    /// Particles of the paper state.
    pub particles: usize,
    /// Time step, s.
    pub dt: f64,
    /// Simulated seconds per volume.
    pub duration_s: f64,
    /// Steps timed per volume and thread count.
    pub steps_timed: u64,
    /// Per volume.
    pub points: Vec<PaperPoint>,
    /// Sweep wall time running the volumes one after another on 2 threads, h.
    pub hours_serial_2_threads: f64,
    /// Sweep wall time running two volumes at once on 1 thread each, h
    /// (the 1-thread cost halved; assumes no interference between the two).
    pub hours_two_at_once: f64,
    /// The smaller of the two, h.
    pub hours: f64,
}

/// Time `steps` steps (after 100 of warm-up) of the paper state sheared at
/// each volume, at 1 and 2 threads, and project the sweep.
pub fn paper_projection(
    state_path: &Path,
    volumes_nl: &[f64],
    duration_s: f64,
    steps: u64,
) -> Result<PaperProjection> {
    let st = state::read(state_path)?;
    let case = state_case(state_path, &st)?;
    let mut points = Vec::new();
    for &v in volumes_nl {
        let mut cost = [0.0; 2];
        for (k, threads) in [1usize, 2].into_iter().enumerate() {
            let mut sim = shearcell::shear_simulation(&case, &st, v * 1e-12, threads)?;
            sim.run(100)?;
            let t0 = Instant::now();
            sim.run(steps)?;
            cost[k] = t0.elapsed().as_secs_f64() / steps as f64;
        }
        points.push(PaperPoint {
            volume_nl: v,
            s_per_step_1: cost[0],
            s_per_step_2: cost[1],
        });
    }
    let n_steps = (duration_s / case.dt).round();
    let serial: f64 = points.iter().map(|p| p.s_per_step_2 * n_steps).sum::<f64>() / 3600.0;
    let pair: f64 = points.iter().map(|p| p.s_per_step_1 * n_steps).sum::<f64>() / 2.0 / 3600.0;
    Ok(PaperProjection {
        particles: st.particles.len(),
        dt: case.dt,
        duration_s,
        steps_timed: steps,
        points,
        hours_serial_2_threads: serial,
        hours_two_at_once: pair,
        hours: serial.min(pair),
    })
}

/// Where the machine stood: for the provenance of every export.
#[derive(Clone, Debug, Serialize)]
pub struct Provenance {
    /// UTC time of the start, RFC 3339 (from `date -u`).
    pub started_utc: String,
    /// `uname -srm`.
    pub kernel: String,
    /// CPU model (from /proc/cpuinfo).
    pub cpu: String,
    /// Logical cores.
    pub cores: usize,
    /// Memory, bytes (from /proc/meminfo).
    pub memory_bytes: u64,
    /// The clock the cores run at, GHz, measured at the start
    /// ([`core_clock_ghz`]; `None` where it cannot be measured). Under boost
    /// or in a VM it is not the nominal frequency of /proc/cpuinfo.
    pub clock_ghz: Option<f64>,
    /// Load averages (1, 5, 15 min) at the start and at the end.
    pub load_start: [f64; 3],
    /// Load averages at the end.
    pub load_end: [f64; 3],
    /// wetcell version and git commit (when built in a checkout).
    pub wetcell: String,
    /// The version line of each code measured.
    pub codes: Vec<(String, String)>,
    /// The command line.
    pub command: String,
}

fn sh(cmd: &str, args: &[&str]) -> String {
    std::process::Command::new(cmd)
        .args(args)
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default()
}

/// The clock the current core runs at, GHz: a chain of dependent 64-bit
/// register multiplications, `imul r64, r64`, each 3 cycles of latency on
/// every x86-64 core since Intel's Core 2 and AMD's K10 (A. Fog,
/// Instruction tables, "IMUL r64,r64" latency 3), so 10^8 of them (about
/// 0.1 s) give the cycles per second. A chain of `add reg, 1` was used
/// until session 23: an Intel Xeon there retired four of them a cycle
/// (immediate adds folded at rename), and the probe read 10.6 to 13.8 GHz.
/// x86_64 only (`None` elsewhere). `scripts/probes/clock.c` is the same
/// measurement in C.
///
/// The chain runs as 50 windows of about 2 ms and the fastest counts: a
/// window in which the scheduler gave the core to another thread only runs
/// slower, never faster. One window of 0.1 s read half the clock (1.70 GHz
/// against 3.47 GHz by the add chain) while other tests' threads and two
/// campaigns shared the 2 cores (session 27).
pub fn core_clock_ghz() -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        fastest_rate(Chain::Multiply).map(|per_s| 3.0 * per_s / 1e9)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        None
    }
}

/// A dependent instruction chain for [`core_clock_ghz`].
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
enum Chain {
    /// `imul x, y` (3 cycles each).
    Multiply,
    /// `add x, y` of two registers (1 cycle each).
    #[cfg_attr(not(test), allow(dead_code))]
    AddRegisters,
}

/// The fastest rate of `chain`, instructions per second, over 50 windows of
/// 125 000 iterations (500 000 instructions, 1.5 million cycles of `imul`:
/// about 0.5 ms at 3 GHz, shorter than a scheduler's time slice).
#[cfg(target_arch = "x86_64")]
fn fastest_rate(chain: Chain) -> Option<f64> {
    (0..50)
        .map(|_| chain_seconds(chain, 125_000))
        .filter(|&(_, s)| s > 0.0)
        .map(|(n, s)| n as f64 / s)
        .reduce(f64::max)
}

/// Seconds for `n` iterations of four dependent instructions of `chain`:
/// the instructions run and the seconds they took.
#[cfg(target_arch = "x86_64")]
fn chain_seconds(chain: Chain, n: u64) -> (u64, f64) {
    let mut x: u64 = 1;
    let y: u64 = std::hint::black_box(1);
    let t = std::time::Instant::now();
    for _ in 0..n {
        // SAFETY: four register operations; no memory, no stack.
        unsafe {
            match chain {
                Chain::Multiply => std::arch::asm!(
                    "imul {0}, {1}",
                    "imul {0}, {1}",
                    "imul {0}, {1}",
                    "imul {0}, {1}",
                    inout(reg) x,
                    in(reg) y,
                    options(nomem, nostack)
                ),
                Chain::AddRegisters => std::arch::asm!(
                    "add {0}, {1}",
                    "add {0}, {1}",
                    "add {0}, {1}",
                    "add {0}, {1}",
                    inout(reg) x,
                    in(reg) y,
                    options(nomem, nostack)
                ),
            }
        }
    }
    let s = t.elapsed().as_secs_f64();
    std::hint::black_box(x);
    (4 * n, s)
}

#[cfg(all(test, target_arch = "x86_64"))]
mod clock_tests {
    use super::*;

    /// The Xeon of session 23 retired four `add reg, 1` a cycle and the
    /// probe read 10.6 GHz: the multiply chain's clock must agree with one
    /// from a chain of register adds (1 cycle each, which no core folds),
    /// within 40 %. A core that shortened either chain would be off by a
    /// factor of 2 or more; 40 % leaves room for another process taking the
    /// core during one of the two 0.1 s measurements (22 % seen under a
    /// build).
    #[test]
    fn the_clock_probe_is_not_fooled_by_a_core_that_folds_adds() {
        let ghz = core_clock_ghz().unwrap();
        let by_add = fastest_rate(Chain::AddRegisters).unwrap() / 1e9;
        assert!((0.3..10.0).contains(&ghz), "{ghz} GHz");
        assert!(
            (ghz / by_add - 1.0).abs() < 0.4,
            "multiply chain {ghz:.3} GHz, add chain {by_add:.3} GHz"
        );
    }

    /// Session 27: with other tests' threads and two campaigns on the 2
    /// cores, one 0.1 s window of the multiply chain read 1.70 GHz where
    /// the add chain read 3.47 GHz. Here two spinning threads per core
    /// compete with the probe for its whole measurement, and the add chain
    /// runs after they stopped: the fastest of the short windows must still
    /// give the add chain's clock within the same 40 % (the one long window
    /// got about 2/5 of a core here and read 60 % low).
    #[test]
    fn the_clock_probe_is_not_fooled_by_threads_that_share_its_core() {
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::sync::Arc;
        let stop = Arc::new(AtomicBool::new(false));
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let spinners: Vec<_> = (0..2 * cores)
            .map(|_| {
                let stop = Arc::clone(&stop);
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = std::hint::black_box(x.wrapping_add(1));
                    }
                })
            })
            .collect();
        let ghz = core_clock_ghz().unwrap();
        stop.store(true, Ordering::Relaxed);
        for s in spinners {
            s.join().unwrap();
        }
        let by_add = fastest_rate(Chain::AddRegisters).unwrap() / 1e9;
        assert!(
            (ghz / by_add - 1.0).abs() < 0.4,
            "multiply chain {ghz:.3} GHz, add chain {by_add:.3} GHz, {} spinning threads",
            2 * cores
        );
    }
}

/// The load averages (1, 5, 15 min) from /proc/loadavg.
pub fn load_average() -> [f64; 3] {
    let t = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let v: Vec<f64> = t
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    [0, 1, 2].map(|k| v.get(k).copied().unwrap_or(f64::NAN))
}

impl Provenance {
    /// The provenance now (codes and load at the end filled in later).
    pub fn now() -> Provenance {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = cpuinfo
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split(':').nth(1))
            .unwrap_or("unknown")
            .trim()
            .to_string();
        let mem = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
        let memory_bytes = mem
            .lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|k| k.parse::<u64>().ok())
            .unwrap_or(0)
            * 1024;
        Provenance {
            started_utc: sh("date", &["-u", "+%Y-%m-%dT%H:%M:%SZ"]),
            kernel: sh("uname", &["-srm"]),
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            memory_bytes,
            clock_ghz: core_clock_ghz(),
            load_start: load_average(),
            load_end: [f64::NAN; 3],
            wetcell: format!("{} ({})", env!("CARGO_PKG_VERSION"), crate::COMMIT),
            codes: vec![],
            command: std::env::args().collect::<Vec<_>>().join(" "),
        }
    }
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

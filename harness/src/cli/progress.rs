//! Progress for long work: bars, periodic log lines, preparation and shear runs with both.

use super::*;

pub(super) fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} steps, {per_sec}, ETA {eta} {msg}",
        )
        .unwrap()
        .progress_chars("=> "),
    );
    pb.set_prefix(what.to_string());
    pb
}

/// Progress lines for logs: when stderr is not a terminal (no progress bar
/// is drawn), a line at most every 10 s.
pub(super) struct LogTicker {
    tty: bool,
    last: std::time::Instant,
}

impl LogTicker {
    pub(super) fn new() -> LogTicker {
        use std::io::IsTerminal;
        LogTicker {
            tty: std::io::stderr().is_terminal(),
            last: std::time::Instant::now(),
        }
    }

    pub(super) fn line(&mut self, msg: impl FnOnce() -> String) {
        if !self.tty && self.last.elapsed().as_secs_f64() >= 10.0 {
            eprintln!("{}", msg());
            self.last = std::time::Instant::now();
        }
    }
}

pub(super) fn prepare(profile: &str, out: &std::path::Path, threads: usize) -> Result<PathBuf> {
    let case = profiles::load(profile)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let spinner = ProgressBar::new_spinner();
    let mut log = LogTicker::new();
    let start = std::time::Instant::now();
    println!(
        "{}",
        shearcell::Estimate::of_preparation(&case)?.line(threads)
    );
    let (st, rep) = shearcell::prepare(&case, threads, &mut |stage, t, ratio| {
        let msg = format!("{stage}: {t:.2} s simulated, kinetic/elastic = {ratio:.2e}");
        log.line(|| format!("[{:.0} s] {msg}", start.elapsed().as_secs_f64()));
        spinner.set_message(msg);
        spinner.tick();
    })?;
    spinner.finish_and_clear();
    let path = out.join("state.csv");
    state::write(&path, &st)?;
    std::fs::write(
        out.join("prepare.json"),
        serde_json::to_string_pretty(&rep)?,
    )?;
    println!(
        "prepared `{}`: {} mobile, {} inner and {} outer wall particles (mould of {}); surface at {:.4} m; \
         {:.3} s simulated in {:.1} s wall ({:.3e} particle-steps/s); kinetic/elastic = {:.1e}",
        case.spec.name,
        rep.mobile,
        rep.inner_wall,
        rep.outer_wall,
        rep.mould_particles,
        rep.surface_height_m,
        rep.simulated_s,
        rep.wall_s,
        rep.particle_steps_per_s,
        rep.kinetic_over_elastic
    );
    println!("wrote {} (sha256 {})", path.display(), st.hash());
    Ok(path)
}

pub(super) fn shear_run(mut run: ShearRun, label: &str) -> Result<ShearSummary> {
    let first = run.opts.start_step;
    let total = run.total_steps() - first;
    let pb = bar(total, label);
    let done0 = run.sim.step_count() - first;
    pb.set_position(done0);
    let dt = run.case.dt;
    let mut log = LogTicker::new();
    let start = std::time::Instant::now();
    let until = run.opts.until_steady;
    if let Some(p) = &run.opts.parent {
        println!(
            "{label}: branched from {} at t = {:.3} s (step {}, {} nl) with V_b = {} nl",
            p.dir,
            p.time_s,
            p.step,
            p.volume_nl,
            run.opts.volume_m3 * 1e12
        );
    }
    let dir = run.dir.clone();
    let s = run.run(None, &mut |done, total| {
        pb.set_position(done);
        pb.set_message(format!("t = {:.3} s", (first + done) as f64 * dt));
        log.line(|| {
            let el = start.elapsed().as_secs_f64();
            let rate = (done - done0) as f64 / el.max(1e-9);
            let steady = match &until {
                Some(c) => wetcell::orchestrate::campaign::latest_check(&dir)
                    .map(|r| {
                        format!(
                            ", torque {:.4e} +- {:.1} % over a window of {:.1} s (about {:.1} s more needed){}",
                            r.check.mean,
                            100.0 * r.check.rel_se,
                            r.check.window(),
                            r.check.shear_left(c),
                            if r.check.steady { ", steady" } else { ", not steady yet" }
                        )
                    })
                    .unwrap_or_default(),
                None => String::new(),
            };
            format!(
                "[{el:.0} s] {label}: t = {:.3} s, step {done}/{total} of this run, {rate:.0} steps/s, at most {:.0} s left{steady}",
                (first + done) as f64 * dt,
                (total - done) as f64 / rate.max(1e-9)
            )
        });
    })?;
    pb.finish_and_clear();
    println!(
        "{label}: V_b = {} nl, t = {:.3} s ({} steps) after {:.1} s wall, {:.0} steps/s, particles {} mobile / {} inner / {} outer; stopped: {}",
        s.volume_nl, s.simulated_s, s.steps, s.wall_s, s.steps_per_s, s.particles[0], s.particles[1], s.particles[2], s.stopped
    );
    let w = s.window_s.unwrap_or((f64::NAN, f64::NAN));
    println!(
        "    full-cell torque over the steady window {:.3} to {:.3} s ({} samples): {:.5e} +- {:.1e} N m; contacts {:.0}, bridges {:.0}",
        w.0, w.1, s.samples, s.torque_mean_nm, s.torque_se_nm, s.contacts_mean, s.bridges_mean
    );
    println!("    wrote {}", run.dir.display());
    Ok(s)
}

/// Run a [`wetcell::run::Runner`] with a progress bar and log lines, then
/// print its summary.
pub(super) fn run_with_progress(runner: wetcell::run::Runner, label: &str) -> Result<ShearSummary> {
    let job = match runner {
        wetcell::run::Runner::Native(r) => return shear_run(*r, label),
        wetcell::run::Runner::Job(j) => j,
    };
    println!(
        "{label}: running {} on `{}` ({} particles, {} steps) in {} ...",
        job.code,
        job.job.name,
        job.job.particles.len(),
        job.job.steps,
        job.dir.display()
    );
    let pb = bar(job.job.steps, label);
    let mut log = LogTicker::new();
    let start = std::time::Instant::now();
    let dir = job.dir.clone();
    let s = wetcell::run::Runner::Job(job).run(&mut |done, total| {
        pb.set_position(done);
        log.line(|| {
            format!(
                "[{:.0} s] {label}: step {done}/{total}",
                start.elapsed().as_secs_f64()
            )
        });
    })?;
    pb.finish_and_clear();
    let w = s.window_s.unwrap_or((f64::NAN, f64::NAN));
    println!(
        "{label}: {} ({}), t = {:.3} s ({} steps) after {:.1} s wall; full-cell torque over {:.3} to {:.3} s ({} samples): {:.5e} +- {:.1e} N m",
        s.code, s.code_version, s.simulated_s, s.steps, s.wall_s, w.0, w.1, s.samples, s.torque_mean_nm, s.torque_se_nm
    );
    println!(
        "    wrote {} (the code's own files in work/)",
        dir.display()
    );
    Ok(s)
}

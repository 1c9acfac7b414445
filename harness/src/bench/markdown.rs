//! Markdown tables of a bench report (printed by `wetcell bench`).

use super::BenchReport;
use std::fmt::Write as _;

fn mib(b: f64) -> f64 {
    b / (1024.0 * 1024.0)
}

/// The report as Markdown: one table of every measurement, the ratios, the
/// native stage times, parity, scaling and the projection.
pub fn render(r: &BenchReport) -> String {
    let mut s = String::new();
    let p = &r.provenance;
    let _ = writeln!(
        s,
        "wetcell bench: {} ({} cores, {:.1} GiB), {}; load average {:.2} / {:.2} / {:.2} at the start, {:.2} / {:.2} / {:.2} at the end; {} runs after a warm-up of {} steps",
        p.cpu, p.cores, p.memory_bytes as f64 / 1073741824.0, p.kernel,
        p.load_start[0], p.load_start[1], p.load_start[2], p.load_end[0], p.load_end[1], p.load_end[2],
        r.runs, r.warmup_steps
    );
    if let Some(ghz) = p.clock_ghz {
        let _ = writeln!(
            s,
            "- core clock: {ghz:.2} GHz (measured; cycles below are per core at this clock)"
        );
    }
    for (code, v) in &p.codes {
        let _ = writeln!(s, "- {code}: {v}");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "| work | code | particles | steps | loop time median [s] | min..max [s] | particle-steps/s (median) | spread (MAD) | per core | cycles per particle-step | process wall [s] | peak RSS [MiB] |");
    let _ = writeln!(
        s,
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for m in &r.measurements {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} | {:.3}..{:.3} | {:.3e} | {:.2e} | {:.3e} | {} | {:.2} | {:.0} |",
            m.spec.work.label(),
            m.label(),
            m.particles,
            m.spec.steps,
            m.loop_s.median,
            m.loop_s.min,
            m.loop_s.max,
            m.rate.median,
            m.rate.mad,
            m.rate_per_core,
            p.clock_ghz
                .map_or("-".to_string(), |g| format!("{:.0}", g * 1e9 / m.rate_per_core)),
            m.wall_s.median,
            mib(m.max_rss_bytes as f64)
        );
    }
    if !r.ratios.is_empty() {
        let _ = writeln!(
            s,
            "\n| work | pair | width | native/peer (per core) | target | met |"
        );
        let _ = writeln!(s, "|---|---|---:|---:|---:|---|");
        for q in &r.ratios {
            let _ = writeln!(
                s,
                "| {} | native/{} | {} | {:.2} | {} | {} |",
                q.work.label(),
                q.peer,
                q.width,
                q.native_over_peer,
                q.target,
                if q.native_over_peer >= q.target {
                    "yes"
                } else {
                    "no"
                }
            );
        }
    }
    for (w, x) in &r.speedup_2_over_1 {
        let _ = writeln!(
            s,
            "\nnative 2 threads / 1 thread on {}: {x:.2} (target 1.8: {})",
            w.label(),
            if *x >= 1.8 { "met" } else { "not met" }
        );
    }
    let natives: Vec<_> = r
        .measurements
        .iter()
        .filter(|m| m.spec.code == crate::codes::CodeName::Native && !m.stages_s.is_empty())
        .collect();
    if let Some(first) = natives.first() {
        let _ = write!(
            s,
            "\nnative stages, median seconds (share of the loop time)\n\n| work | run |"
        );
        for (k, _) in &first.stages_s {
            let _ = write!(s, " {k} [s] |");
        }
        let _ = write!(s, "\n|---|---|");
        for _ in &first.stages_s {
            let _ = write!(s, "---:|");
        }
        let _ = writeln!(s);
        for m in &natives {
            let _ = write!(s, "| {} | {} |", m.spec.work.label(), m.label());
            for (_, v) in &m.stages_s {
                let _ = write!(s, " {v:.3} ({:.0} %) |", 100.0 * v / m.loop_s.median);
            }
            let _ = writeln!(s);
        }
    }
    if !r.parity.is_empty() {
        let _ = writeln!(s, "\n| parity | code | steps | max dx/d | max dv/v_max | kinetic energy rel. | tolerance (dx/d, KE) | pass |");
        let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---|---|");
        for q in &r.parity {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.0e}, {:.0e} | {} |",
                q.work.label(),
                q.code,
                q.steps,
                q.max_dx_over_d,
                q.max_dv_over_vmax,
                q.kinetic_rel,
                q.tol_dx,
                q.tol_kinetic,
                if q.pass { "yes" } else { "NO" }
            );
        }
    }
    for k in &r.skipped {
        let _ = writeln!(s, "\nskipped: {k}");
    }
    if let Some(sc) = &r.scaling {
        let _ = writeln!(
            s,
            "\nscaling (native, {} thread(s)): log-log slope of the time per step against N = {:.3}; marginal memory {:.0} bytes per particle\n",
            sc.threads, sc.slope, sc.marginal_rss_per_particle
        );
        let _ = writeln!(s, "| particles | steps | s per particle-step (median) | particle-steps/s | peak RSS [MiB] | RSS per particle [bytes] |");
        let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|");
        for q in &sc.points {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3e} | {:.3e} | {:.1} | {:.0} |",
                q.particles,
                q.steps,
                q.s_per_particle_step,
                q.measurement.rate.median,
                mib(q.measurement.max_rss_bytes as f64),
                q.rss_per_particle
            );
        }
    }
    if let Some(pp) = &r.paper {
        let _ = writeln!(
            s,
            "\npaper sweep projection ({} particles, dt = {:.3e} s, {} s per volume, {} volumes, {} steps timed each):\n",
            pp.particles,
            pp.dt,
            pp.duration_s,
            pp.points.len(),
            pp.steps_timed
        );
        let _ = writeln!(
            s,
            "| V_b [nl] | s per step, 1 thread | s per step, 2 threads |"
        );
        let _ = writeln!(s, "|---:|---:|---:|");
        for q in &pp.points {
            let _ = writeln!(
                s,
                "| {} | {:.3e} | {:.3e} |",
                q.volume_nl, q.s_per_step_1, q.s_per_step_2
            );
        }
        let _ = writeln!(
            s,
            "\none volume at a time on 2 threads: {:.2} h; two volumes at once on 1 thread each: {:.2} h; projected sweep: {:.2} h (target 3 h: {})",
            pp.hours_serial_2_threads,
            pp.hours_two_at_once,
            pp.hours,
            if pp.hours <= 3.0 { "met" } else { "not met" }
        );
    }
    s
}

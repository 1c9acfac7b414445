//! JSON export of a bench report, in the shape of hyperfine's `--export-json`
//! (`results[]` with `command`, `mean`, `stddev`, `median`, `user`, `system`,
//! `min`, `max`, `times`, `memory_usage_byte`, `exit_codes`, `parameters`;
//! times are process wall times in s, as hyperfine's), each result extended
//! with the loop times and particle-steps per second that the comparison
//! uses, and the report's provenance, ratios, parity, scaling and projection
//! at the top level.

use super::{BenchReport, Measurement};
use serde_json::{json, Value};

/// One hyperfine-style result.
pub fn result(m: &Measurement) -> Value {
    let times: Vec<f64> = m.runs.iter().map(|r| r.wall_s).collect();
    let n = m.runs.len().max(1) as f64;
    json!({
        "command": format!("wetcell bench-run ({}, {})", m.spec.work.label(), m.label()),
        "mean": m.wall_s.mean,
        "stddev": m.wall_s.stddev,
        "median": m.wall_s.median,
        "user": m.runs.iter().map(|r| r.user_s).sum::<f64>() / n,
        "system": m.runs.iter().map(|r| r.system_s).sum::<f64>() / n,
        "min": m.wall_s.min,
        "max": m.wall_s.max,
        "times": times,
        "memory_usage_byte": m.runs.iter().map(|r| r.max_rss_bytes).collect::<Vec<_>>(),
        "exit_codes": vec![0; m.runs.len()],
        "parameters": {
            "work": m.spec.work,
            "code": m.spec.code,
            "width": m.spec.width.to_string(),
            "laws": m.spec.laws.as_str(),
        },
        "wetcell": {
            "version": m.version,
            "particles": m.particles,
            "steps": m.spec.steps,
            "loop_times_s": m.runs.iter().map(|r| r.loop_s).collect::<Vec<_>>(),
            "loop_s": m.loop_s,
            "particle_steps_per_s": m.rate,
            "particle_steps_per_s_per_core": m.rate_per_core,
            "max_rss_bytes": m.max_rss_bytes,
            "stages_s": m.stages_s.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        }
    })
}

/// The whole report.
pub fn export(r: &BenchReport) -> Value {
    json!({
        "results": r.measurements.iter().map(result).collect::<Vec<_>>(),
        "provenance": r.provenance,
        "runs": r.runs,
        "warmup_steps": r.warmup_steps,
        "ratios": r.ratios,
        "speedup_2_over_1": r.speedup_2_over_1,
        "parity": r.parity,
        "skipped": r.skipped,
        "scaling": r.scaling,
        "paper_projection": r.paper,
    })
}

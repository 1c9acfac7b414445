//! What a campaign writes about itself: each run's plateau check, the
//! branch shortcut, the cost per precision (`campaign.json`,
//! `campaign.md`), and reading them back.

use super::*;

/// One run's result in `campaign.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// Store key.
    pub key: String,
    /// `pre-shear`, `branch` or `direct`.
    pub role: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Store state (`done`, `running`, ...).
    pub state: String,
    /// Simulated time at its end (or so far), s.
    pub simulated_s: f64,
    /// Its start (the branch time for a branch), s.
    pub start_s: f64,
    /// Wall seconds per simulated second (1 thread).
    pub wall_per_sim_s: f64,
    /// CPU seconds of its threads per simulated second (its cost in core
    /// seconds, not inflated by other work on the cores); absent for runs
    /// recorded before it was measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_per_sim_s: Option<f64>,
    /// The latest plateau check.
    pub check: Option<plateau::Check>,
    /// Contact-law settings switched on at its start (`--branch-set`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub settings: Vec<String>,
}

impl RunResult {
    /// Core seconds per simulated second: the CPU time of its threads
    /// where measured, else (runs of before) the wall time, which counts
    /// the waits for a core shared with other work too.
    pub fn core_per_sim_s(&self) -> f64 {
        self.cpu_per_sim_s.unwrap_or(self.wall_per_sim_s)
    }
}

/// The branch shortcut against a direct run of the same volume.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Shortcut {
    /// Volume, nl.
    pub volume_nl: f64,
    /// Branched run: mean, SE (N m), transient length (s after its start).
    pub branched: Option<(f64, f64, f64)>,
    /// Direct run from the settled packing: mean, SE, transient (s).
    pub direct: Option<(f64, f64, f64)>,
    /// |difference| / combined SE.
    pub z: Option<f64>,
    /// Agree within two combined standard errors.
    pub agree: Option<bool>,
    /// |difference| / combined SE with each run's SE the larger of its
    /// reported SE and the SE from the spread of its independent window
    /// means (correlations longer than the estimators see show here).
    #[serde(default)]
    pub z_windows: Option<f64>,
}

/// Cost of the campaign at one precision.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Cost {
    /// SE / mean asked.
    pub precision: f64,
    /// Simulated seconds of the whole campaign.
    pub simulated_s: f64,
    /// Hours on this machine's cores (pre-shear, then the branches shared
    /// out over the cores).
    pub hours_here: f64,
    /// Hours on a Slurm cluster with a core per run (pre-shear, then all
    /// branches at once).
    pub hours_slurm: f64,
}

/// `campaign.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Case.
    pub case: String,
    /// The store.
    pub store: String,
    /// The plateau rule's thresholds.
    pub criteria: Criteria,
    /// Each run.
    pub runs: Vec<RunResult>,
    /// The shortcut check per direct volume.
    pub shortcut: Vec<Shortcut>,
    /// Measured (so far) and projected cost per precision.
    pub cost: Vec<Cost>,
    /// How the cost was projected.
    pub cost_basis: String,
    /// The case's cell is the paper's ([`crate::report::is_paper_cell`]);
    /// absent in campaign.json files of before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper_cell: Option<bool>,
    /// Where the branches' paired rule (`--pair-precision`) stands, in one
    /// line; absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paired_rule: Option<String>,
}

fn result_of(store: &Store, key: &str, spec: &RunSpec) -> RunResult {
    let dir = store.run_dir(spec);
    let rec = latest_check(&dir);
    let state = store
        .status(key)
        .map(|s| match s.state {
            RunState::Done => "done".to_string(),
            RunState::Pending => "pending".into(),
            RunState::Running { .. } => "running".into(),
            RunState::Failed { reason } => format!("failed: {reason}"),
            RunState::Paused { at_s } => format!("paused at {at_s:.3} s"),
        })
        .unwrap_or_else(|e| format!("unreadable: {e:#}"));
    RunResult {
        key: key.to_string(),
        role: spec.role.clone().unwrap_or_default(),
        volume_nl: spec.volume_nl,
        state,
        simulated_s: rec.as_ref().map(|r| r.simulated_s).unwrap_or(0.0),
        start_s: rec.as_ref().map(|r| r.start_s).unwrap_or(0.0),
        wall_per_sim_s: rec.as_ref().map(|r| r.wall_per_sim_s).unwrap_or(f64::NAN),
        cpu_per_sim_s: rec.as_ref().and_then(|r| r.cpu_per_sim_s),
        // The check redone on the time series as it stands now (the run's
        // own `steady.json` is as of its last snapshot interval).
        check: shearcell::read_timeseries(&dir.join("timeseries.csv"))
            .ok()
            .and_then(|ts| {
                plateau::check(
                    &ts.t,
                    &ts.torque_full,
                    &spec.until_steady.unwrap_or_default(),
                )
                .ok()
            })
            .or(rec.map(|r| r.check)),
        settings: spec.settings.clone(),
    }
}

/// Summarise the campaign as it stands (also while it runs).
pub fn summary(store: &Store, plan: &Plan, cores: usize) -> Summary {
    let c = plan
        .branches
        .first()
        .and_then(|b| b.1.until_steady)
        .or(plan.pre.1.until_steady)
        .unwrap_or_default();
    let runs: Vec<RunResult> = plan
        .all()
        .iter()
        .map(|(k, s)| result_of(store, k, s))
        .collect();
    let stat = |r: &RunResult| {
        r.check
            .as_ref()
            .map(|c| (c.mean, c.se, c.window_start - r.start_s))
    };
    let se_max = |r: &RunResult| {
        r.check.as_ref().map(|c| {
            if c.se_windows.is_finite() {
                c.se.max(c.se_windows)
            } else {
                c.se
            }
        })
    };
    let mut shortcut = Vec::new();
    let mut direct_vols: Vec<f64> = vec![0.0];
    direct_vols.extend(plan.direct.iter().map(|d| d.1.volume_nl));
    for v in direct_vols {
        // Dry: the pre-shear is the direct run, and the 0 nl branch its
        // continuation (the same trajectory): their plateaus are compared
        // all the same, the pre-shear's at its looser precision.
        let b = runs.iter().find(|r| r.role == "branch" && r.volume_nl == v);
        let d = if v == 0.0 {
            runs.iter().find(|r| r.role == "pre-shear")
        } else {
            runs.iter().find(|r| r.role == "direct" && r.volume_nl == v)
        };
        let (bw, dw) = (b.and_then(se_max), d.and_then(se_max));
        let (b, d) = (b.and_then(stat), d.and_then(stat));
        let z = match (b, d) {
            (Some(b), Some(d)) => Some((b.0 - d.0).abs() / (b.1 * b.1 + d.1 * d.1).sqrt()),
            _ => None,
        };
        let z_windows = match (b, d, bw, dw) {
            (Some(b), Some(d), Some(eb), Some(ed)) => {
                Some((b.0 - d.0).abs() / (eb * eb + ed * ed).sqrt())
            }
            _ => None,
        };
        shortcut.push(Shortcut {
            volume_nl: v,
            branched: b,
            direct: d,
            z,
            agree: z.map(|z| z <= 2.0),
            z_windows,
        });
    }
    // Cost: each run's needed window at precision P from its measured
    // fluctuation and correlation time (the pre-shear's for runs without a
    // check), plus its measured transient, times the measured wall per
    // simulated second.
    let pre = &runs[0];
    let (cv0, tau0, tr0) = pre
        .check
        .as_ref()
        .map(|c| {
            (
                c.std_dev / c.mean.abs(),
                c.tau_int,
                c.window_start - pre.start_s,
            )
        })
        .unwrap_or((DEFAULT_CV, DEFAULT_TAU_S, DEFAULT_TRANSIENT_S));
    // Core seconds per simulated second: the CPU time where the runs
    // measured it (the cost on cores of their own), else the wall time.
    let cpu_known = runs.iter().any(|r| r.cpu_per_sim_s.is_some());
    let mut w: Vec<f64> = runs
        .iter()
        .map(|r| {
            if cpu_known {
                r.cpu_per_sim_s.unwrap_or(f64::NAN)
            } else {
                r.wall_per_sim_s
            }
        })
        .filter(|w| w.is_finite())
        .collect();
    w.sort_by(f64::total_cmp);
    let wps = w.get(w.len() / 2).copied().unwrap_or(f64::NAN);
    let per = if cpu_known {
        "CPU s per simulated s (median of the runs that measured it, 1 thread each: hours on cores of their own)"
    } else {
        "wall s per simulated s (median of the runs, 1 thread each, with whatever else ran on the cores)"
    };
    let mut cost = Vec::new();
    for p in [0.01, 0.02, 0.03] {
        let need = |r: &RunResult| -> f64 {
            let (cv, tau, tr) = r
                .check
                .as_ref()
                .map(|c| {
                    (
                        c.std_dev / c.mean.abs(),
                        c.tau_int,
                        c.window_start - r.start_s,
                    )
                })
                .unwrap_or((cv0, tau0, tr0));
            c.min_n_eff.max((cv / p).powi(2)) * tau + tr.max(0.0)
        };
        let pre_t = need(pre);
        let rest: Vec<f64> = runs
            .iter()
            .filter(|r| r.role == "branch")
            .map(need)
            .collect();
        let total = pre_t + rest.iter().sum::<f64>();
        let longest = rest.iter().copied().fold(0.0, f64::max);
        cost.push(Cost {
            precision: p,
            simulated_s: total,
            hours_here: (pre_t + rest.iter().sum::<f64>() / cores.max(1) as f64) * wps / 3600.0,
            hours_slurm: (pre_t + longest) * wps / 3600.0,
        });
    }
    Summary {
        case: plan.case.spec.name.clone(),
        store: store.root.display().to_string(),
        criteria: c,
        runs,
        shortcut,
        cost,
        cost_basis: format!(
            "needed window max(min_n_eff, (s/(P mean))^2) tau_int plus the measured transient, per run from its own latest check (runs without one: the pre-shear's, else s/mean {DEFAULT_CV}, tau {DEFAULT_TAU_S} s, transient {DEFAULT_TRANSIENT_S} s); {wps:.0} {per}, {cores} runs at once here; Slurm: one core per run, all branches at once after the pre-shear"
        ),
        paper_cell: shearcell::CellInfo::of(&plan.case)
            .ok()
            .map(|c| crate::report::is_paper_cell(&c, true)),
        paired_rule: if plan.branches_wait {
            None
        } else {
            let mut specs: Vec<RunSpec> = plan.branches.iter().map(|(_, s)| s.clone()).collect();
            pair_line(store, plan, &mut specs)
        },
    }
}

fn settings_note(s: &[String]) -> String {
    if s.is_empty() {
        String::new()
    } else {
        format!(" with {}", s.join(", "))
    }
}

/// `campaign.md`: the runs, the shortcut and the cost.
pub fn markdown(s: &Summary, command: &str) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "# Campaign `{}`\n", s.case);
    let _ = writeln!(o, "Made by `{command}` (store `{}`).\n", s.store);
    let _ = writeln!(
        o,
        "Plateau rule (`harness/src/analysis/plateau.rs`): MSER-5 start, SE = max(block SE, s sqrt(tau_int/n), SE of the means of 3 to 8 windows of at least 5 tau_int), n_eff >= {}, |trend| < {} SE, SE/mean <= {} %.\n",
        s.criteria.min_n_eff,
        s.criteria.trend_z,
        crate::units::percent(s.criteria.precision)
    );
    let _ = writeln!(o, "| run | V_b [nl] | state | start [s] | simulated [s] | window [s] | torque [N m] | SE [N m] | SE/mean | SE from k window means (k) | n_eff | tau_int [s] | s.d./mean | trend z | steady | precise | wall s per simulated s | CPU s per simulated s |");
    let _ = writeln!(
        o,
        "|---|---:|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---:|---:|"
    );
    for r in &s.runs {
        match &r.check {
            Some(c) => {
                let _ = writeln!(
                    o,
                    "| {} `{}`{} | {} | {} | {:.2} | {:.2} | {:.2}-{:.2} | {:.5} | {:.5} | {:.2} % | {} | {:.1} | {:.3} | {:.2} | {:.2} | {} | {} | {:.0} | {} |",
                    r.role,
                    &r.key[..8.min(r.key.len())],
                    settings_note(&r.settings),
                    r.volume_nl,
                    r.state,
                    r.start_s,
                    r.simulated_s,
                    c.window_start,
                    c.window_end,
                    c.mean,
                    c.se,
                    100.0 * c.rel_se,
                    if c.n_windows > 0 {
                        format!("{:.5} ({})", c.se_windows, c.n_windows)
                    } else {
                        "-".into()
                    },
                    c.n_eff,
                    c.tau_int,
                    c.std_dev / c.mean.abs(),
                    c.trend_z,
                    if c.steady { "yes" } else { "no" },
                    if c.precise { "yes" } else { "no" },
                    r.wall_per_sim_s,
                    r.cpu_per_sim_s.map_or("-".into(), |x| format!("{x:.0}"))
                );
            }
            None => {
                let _ = writeln!(
                    o,
                    "| {} `{}`{} | {} | {} | | | | | | | | | | | | | | | |",
                    r.role,
                    &r.key[..8.min(r.key.len())],
                    settings_note(&r.settings),
                    r.volume_nl,
                    r.state
                );
            }
        }
    }
    if let Some(l) = &s.paired_rule {
        let _ = writeln!(
            o,
            "\nThe branches stop on their paired differences, not on their own precision (`--pair-precision`): {l}."
        );
    }
    let _ = writeln!(o, "\nWhy not yet precise (latest check):\n");
    for r in &s.runs {
        if let Some(c) = &r.check {
            if !c.precise {
                let _ = writeln!(
                    o,
                    "- {} {} nl: {}",
                    r.role,
                    r.volume_nl,
                    c.reasons.join("; ")
                );
            }
        }
    }
    let _ = writeln!(o, "\n## Branched against direct\n");
    let _ = writeln!(o, "| V_b [nl] | branched: torque +- SE [N m], transient [s] | direct: torque +- SE, transient | z | within 2 SE | z, each SE at least that of its window means |");
    let _ = writeln!(o, "|---:|---|---|---:|---|---:|");
    let f = |x: &Option<(f64, f64, f64)>| match x {
        Some((m, e, t)) => format!("{m:.5} +- {e:.5}, {t:.2}"),
        None => "-".into(),
    };
    for c in &s.shortcut {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} |",
            c.volume_nl,
            f(&c.branched),
            f(&c.direct),
            c.z.map(|z| format!("{z:.2}")).unwrap_or("-".into()),
            c.agree
                .map(|a| if a { "yes" } else { "no" }.to_string())
                .unwrap_or("-".into()),
            c.z_windows.map(|z| format!("{z:.2}")).unwrap_or("-".into())
        );
    }
    let _ = writeln!(o, "\n## Cost per precision\n");
    let _ = writeln!(
        o,
        "| precision | simulated [s] | hours here | hours on Slurm (a core per run) |"
    );
    let _ = writeln!(o, "|---:|---:|---:|---:|");
    for c in &s.cost {
        let _ = writeln!(
            o,
            "| {:.0} % | {:.0} | {:.1} | {:.1} |",
            100.0 * c.precision,
            c.simulated_s,
            c.hours_here,
            c.hours_slurm
        );
    }
    let _ = writeln!(o, "\n{}", s.cost_basis);
    o
}

/// The file name of a run's time series in a campaign's `timeseries/`.
pub fn timeseries_name(role: &str, volume_nl: f64) -> String {
    format!("{role}-{volume_nl}nl.csv")
}

/// A campaign's runs with their time series as [`write()`] left them
/// (`campaign.json` beside `timeseries/`); runs without a series are left
/// out.
pub fn read_with_series(path: &Path) -> Result<(Summary, Vec<(usize, shearcell::TimeSeries)>)> {
    let s = read_summary(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut v = Vec::new();
    for (k, r) in s.runs.iter().enumerate() {
        let p = dir
            .join("timeseries")
            .join(timeseries_name(&r.role, r.volume_nl));
        if p.exists() {
            v.push((k, shearcell::read_timeseries(&p)?));
        }
    }
    Ok((s, v))
}

/// Write `campaign.json` and `campaign.md` into `out`, and each run's torque
/// time series (`timeseries/<role>-<V>nl.csv`, the run's own rows).
pub fn write(out: &Path, store: &Store, plan: &Plan, s: &Summary, command: &str) -> Result<()> {
    std::fs::create_dir_all(out.join("timeseries"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    crate::files::output::write_atomic(
        &out.join("campaign.json"),
        serde_json::to_string_pretty(s)?.as_bytes(),
    )?;
    crate::files::output::write_atomic(&out.join("campaign.md"), markdown(s, command).as_bytes())?;
    for (_, spec) in plan.all() {
        let src = store.run_dir(&spec).join("timeseries.csv");
        if src.exists() {
            let name = timeseries_name(spec.role.as_deref().unwrap_or_default(), spec.volume_nl);
            let text =
                std::fs::read(&src).with_context(|| format!("cannot read {}", src.display()))?;
            crate::files::output::write_atomic(&out.join("timeseries").join(name), &text)?;
        }
    }
    Ok(())
}

/// The run directories of the report: the branches (0 nl: the dry point),
/// those that are done.
pub fn report_dirs(store: &Store, plan: &Plan) -> Result<Vec<PathBuf>> {
    let mut v = Vec::new();
    for (k, s) in &plan.branches {
        // A branch not yet in the store (its pre-shear still running) is
        // not done; `campaign --status` reads such a store.
        if matches!(store.status(k).map(|s| s.state), Ok(RunState::Done)) {
            v.push(store.run_dir(s));
        }
    }
    Ok(v)
}

/// A `campaign.json` written by [`write()`].
pub fn read_summary(path: &Path) -> Result<Summary> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    crate::json::from_str(&text)
        .with_context(|| format!("{}: not a campaign.json of this wetcell", path.display()))
}

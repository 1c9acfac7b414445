//! `wetcell campaign` and `wetcell effects`: the paper protocol in a run store, and the screening table of its arms.

use super::*;
use wetcell::orchestrate::sweep;

/// The options of `wetcell campaign`.
#[derive(clap::Args, Clone)]
pub(super) struct CampaignArgs {
    /// Profile name or case file.
    #[arg(long, default_value = "paper")]
    profile: String,
    /// The run store (keep it outside the working tree).
    #[arg(long)]
    store: PathBuf,
    /// Bridge volumes with units (default: the profile's sweep); 0 nl is
    /// the pre-shear's continuation.
    #[arg(long, value_delimiter = ',')]
    vb: Vec<String>,
    /// Volumes also run directly from the settled packing, to check the
    /// branch shortcut (0 nl: the pre-shear is that run).
    #[arg(long, value_delimiter = ',')]
    direct: Vec<String>,
    /// Required standard error / mean of each run's torque (0.02: 2 %).
    #[arg(long, default_value_t = wetcell::orchestrate::campaign::DEFAULT_PRECISION)]
    precision: f64,
    /// The pre-shear's precision: it only needs a steady state to branch
    /// from (the 0 nl branch continues it until --precision).
    #[arg(long, default_value_t = wetcell::orchestrate::campaign::DEFAULT_PRE_PRECISION)]
    pre_precision: f64,
    /// Stop the dry continuation and the wet branches together once every
    /// wet volume's mean paired difference (its torque minus the dry
    /// continuation's at the same times) has an SE of at most this
    /// fraction of --pair-yardstick's b V_b^(1/3), with at least
    /// --min-n-eff effective samples, every run steady (0.2: 20 %): the
    /// runs then need not each reach --precision, which the paired
    /// differences do not use. Needs 0 nl and a wet volume in --vb, and
    /// turns (not --turn 0).
    #[arg(long, value_name = "FRACTION")]
    pair_precision: Option<f64>,
    /// What --pair-precision is a fraction of: `paper` (b V_b^(1/3) with
    /// the paper's b, reference/paper.toml), a slope b with its unit (e.g.
    /// 40N), or `own` (the difference itself: the rule before session 23,
    /// which stops where the difference has fluctuated up and biases it up
    /// by some 4 %); default: paper.
    #[arg(long, value_name = "paper|own|SLOPE")]
    pair_yardstick: Option<String>,
    /// Minimum effective number of independent torque samples.
    #[arg(long, default_value_t = 30.0)]
    min_n_eff: f64,
    /// Longest simulated time of any run, s.
    #[arg(long, default_value_t = 200.0)]
    max_duration: f64,
    /// Cores the runs share (default: all).
    #[arg(long)]
    cores: Option<usize>,
    /// Threads of each run.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Wall seconds between checkpoints (a kill loses at most this).
    #[arg(long, default_value_t = 600.0)]
    checkpoint_every: f64,
    /// Seconds of shear a run gets at a time while other runs wait for a
    /// core, so that the dry continuation and the wet branches grow
    /// together when there are fewer cores than runs; a run pauses at a
    /// checkpoint on its snapshot grid, which changes no result (default:
    /// the case's snapshot interval; 0: each run to its end, in order).
    #[arg(long, value_name = "SECONDS")]
    turn: Option<f64>,
    /// Seconds between progress lines.
    #[arg(long, default_value_t = 60.0)]
    progress_every: f64,
    /// Do not write particle and contact snapshots.
    #[arg(long)]
    no_snapshots: bool,
    /// Where campaign.json, campaign.md, the time series and the report
    /// go (default: STORE/campaign).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run nothing: write the campaign's results as they stand.
    #[arg(long)]
    status: bool,
    /// Change a case field for every run, KEY=VALUE (repeatable), e.g.
    /// contact.normal.stiffness=100: the changed case gets its own
    /// preparation and pre-shear.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Change a contact law where the branches and direct runs start,
    /// KEY=VALUE (repeatable), e.g. contact.normal.damping=2e-3 or
    /// contact.bridge.radius=reduced: they share the pre-shear of the case
    /// without it.
    #[arg(long = "branch-set", value_name = "KEY=VALUE")]
    branch_set: Vec<String>,
}

/// The slope (N) of `--pair-yardstick`: the paper's b for `paper`, None
/// for `own`, else a slope with its unit.
fn pair_yardstick(text: &str) -> Result<Option<f64>> {
    let t = text.trim();
    if t == "own" {
        return Ok(None);
    }
    if t == "paper" {
        let b = wetcell::reference::paper()?.coefficient("b")?.value;
        return Ok(Some(b));
    }
    let number = t.strip_suffix('N').map(str::trim);
    match number.and_then(|n| n.parse::<f64>().ok()) {
        Some(b) if b.is_finite() && b > 0.0 => Ok(Some(b)),
        _ => anyhow::bail!(
            "--pair-yardstick {text}: expected `paper`, `own` or a positive slope in newtons, e.g. 40N"
        ),
    }
}

pub(super) fn campaign_cmd(a: CampaignArgs) -> Result<ExitCode> {
    use wetcell::orchestrate::campaign;
    let mut store = wetcell::orchestrate::store::Store::open(&a.store)?;
    if !(a.checkpoint_every.is_finite() && a.checkpoint_every > 0.0) {
        anyhow::bail!(
            "--checkpoint-every {}: expected a positive number of seconds",
            a.checkpoint_every
        );
    }
    store.checkpoint_wall_s = a.checkpoint_every;
    use wetcell::case::settings::{self, Setting};
    let set = Setting::parse_all(&a.set, "--set").map_err(anyhow::Error::msg)?;
    let branch_set =
        Setting::parse_all(&a.branch_set, "--branch-set").map_err(anyhow::Error::msg)?;
    let case = settings::apply(
        &profiles::load(&a.profile)?,
        &set,
        "--set",
        settings::Step::Rule,
    )?;
    let volumes_m3 = sweep_volumes(&case, &a.vb)?;
    let direct_m3 = parse_volumes(&a.direct, "--direct")?;
    check_runs(&case, &volumes_m3, Some(a.max_duration))?;
    check_runs(&case, &direct_m3, Some(a.max_duration))?;
    let cores = threads(a.cores);
    let turn_s = match a.turn {
        None => Some(case.spec.output.snapshot_interval),
        Some(0.0) => None,
        Some(t) if t.is_finite() && t > 0.0 => Some(t),
        Some(t) => anyhow::bail!(
            "--turn {t}: expected seconds of shear, a positive number (0: each run to its end)"
        ),
    };
    if let Some(p) = a.pair_precision {
        if !(p.is_finite() && p > 0.0 && p < 1.0) {
            anyhow::bail!(
                "--pair-precision {p}: expected a fraction in (0, 1), e.g. 0.15 for 15 %"
            );
        }
        let dry = volumes_m3.contains(&0.0);
        if !dry || volumes_m3.iter().all(|&v| v == 0.0) {
            anyhow::bail!(
                "--pair-precision {p}: pairs a dry continuation with wet branches; --vb needs 0 nl and a wet volume"
            );
        }
        if turn_s.is_none() {
            anyhow::bail!(
                "--pair-precision {p} with --turn 0: the paired rule is checked where a run's turn ends; give --turn seconds of shear, or leave it out"
            );
        }
    }
    let pair_rule = match (a.pair_precision, &a.pair_yardstick) {
        (None, None) => None,
        (None, Some(y)) => anyhow::bail!(
            "--pair-yardstick {y}: measures --pair-precision, which is not given; give both or neither"
        ),
        (Some(precision), y) => Some(wetcell::analysis::plateau::Paired {
            precision,
            yardstick_n: pair_yardstick(y.as_deref().unwrap_or("paper"))?,
            stop_at: None,
        }),
    };
    let opts = campaign::CampaignOptions {
        profile: a.profile.clone(),
        volumes_m3,
        direct_m3,
        criteria: wetcell::analysis::plateau::Criteria {
            precision: a.precision,
            min_n_eff: a.min_n_eff,
            ..Default::default()
        },
        pre_precision: a.pre_precision,
        max_duration_s: a.max_duration,
        cores,
        threads: a.threads.clamp(1, cores.max(1)),
        snapshots: !a.no_snapshots,
        checkpoint_wall_s: a.checkpoint_every,
        turn_s,
        set,
        branch_set,
        pair_rule,
    };
    let say = |s: String| {
        use std::io::Write;
        println!("{s}");
        std::io::stdout().flush().ok();
    };
    let command: String = std::env::args().collect::<Vec<_>>().join(" ");
    let out = a.out.clone().unwrap_or_else(|| store.root.join("campaign"));
    let lock = if a.status {
        None
    } else {
        let l = store.lock(&format!("wetcell campaign --profile {}", a.profile))?;
        if let Some(m) = &l.replaced_stale {
            say(m.clone());
        }
        Some(l)
    };
    let mut plan = campaign::plan(&store, &opts, !a.status, &mut |s| say(s))?;
    say(format!(
        "campaign `{}` in {}: pre-shear [{}], {} branched volumes, {} direct runs; precision {} %, at most {} s each; {} cores, {} thread(s) per run; keys hold `{}` (commits that change no result keep them)",
        plan.case.spec.name,
        store.root.display(),
        plan.pre.0,
        plan.branches.len(),
        plan.direct.len(),
        wetcell::units::percent(opts.criteria.precision),
        opts.max_duration_s,
        cores,
        opts.threads,
        wetcell::orchestrate::store::physics_id()
    ));
    say(campaign::progress_line(
        &store,
        &plan,
        campaign::runs_at_once(cores, opts.threads),
    ));
    if let Some(l) = campaign::pair_status(&store, &plan, &opts) {
        say(l);
    }
    let mut failures = Vec::new();
    let every = std::time::Duration::from_secs_f64(a.progress_every.max(0.1));
    let run_rest = |plan: &campaign::Plan| campaign::run_local(&store, plan, &opts, every, &say);
    if !a.status {
        failures = run_rest(&plan)?;
        if plan.branches_wait && failures.is_empty() {
            // The pre-shear is done: the branches start from its end.
            plan = campaign::plan(&store, &opts, true, &mut |s| say(s))?;
            say(format!(
                "the pre-shear is done: {} branches from its end",
                plan.branches.len()
            ));
            failures = run_rest(&plan)?;
        }
        // A wet branch that ended after the dry continuation reopens it,
        // and a dry continuation that ended after its wet branches reopens
        // them (each runs at least to the others' ends, `campaign::plan`).
        // They stop on one snapshot grid, so two rounds meet; a few more
        // are allowed.
        for _ in 0..4 {
            if !failures.is_empty() {
                break;
            }
            plan = campaign::plan(&store, &opts, true, &mut |s| say(s))?;
            let reopened = campaign::pending_branches(&store, &plan);
            if reopened.is_empty() {
                break;
            }
            if opts.pair_rule.is_some() {
                say("the branches go on to the stop times of their paired rule".into());
            } else if reopened.iter().any(|(_, s)| s.volume_nl == 0.0) {
                say("the dry continuation goes on to the end of its wet branches (their paired differences cover their windows)".into());
            }
            if opts.pair_rule.is_none() && reopened.iter().any(|(_, s)| s.volume_nl > 0.0) {
                say("the wet branches go on to the end of their dry continuation (its shear pairs with theirs)".into());
            }
            failures = run_rest(&plan)?;
        }
    }
    let summary = campaign::summary(&store, &plan, cores);
    campaign::write(&out, &store, &plan, &summary, &command)?;
    say(format!(
        "campaign results: {}",
        out.join("campaign.md").display()
    ));
    let keys: Vec<String> = plan.all().iter().map(|r| r.0.clone()).collect();
    print!("{}", store.table_of(Some(&keys))?);
    let dirs = campaign::report_dirs(&store, &plan)?;
    if dirs.len() >= 2 {
        let rdir = out.join("report");
        // No golden gate here: the golden files hold runs from the prepared
        // state (sweeps, reproduce, the nightly check), while a campaign's
        // branches start from the end of its pre-shear.
        sweep::report(&dirs, &rdir, None, None)?;
        say(format!("report: {}", rdir.join("index.html").display()));
    } else {
        say(format!(
            "{} finished run(s) of the pre-shear and branches: no report yet",
            dirs.len()
        ));
    }
    if !failures.is_empty() {
        for f in &failures {
            say(format!("failed: {} [{}]: {}", f.run, f.key, f.reason));
        }
        return Ok(ExitCode::from(2));
    }
    drop(lock);
    Ok(ExitCode::SUCCESS)
}

/// `NAME=PATH` of `--base`, `--variant` and `--campaign`.
fn pair(a: &str, flag: &str) -> Result<(String, PathBuf)> {
    // The name may hold `=` (a setting), a path rarely does.
    match a.rsplit_once('=') {
        Some((n, p)) if !n.trim().is_empty() && !p.trim().is_empty() => {
            Ok((n.trim().to_string(), PathBuf::from(p.trim())))
        }
        _ => anyhow::bail!(
            "{flag} {a}: expected NAME=PATH (a name for the table, the campaign.json)"
        ),
    }
}

/// Run the `campaign`, `effects`, `pool` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
        Command::Campaign { args } => campaign_cmd(args),
        Command::Effects { base, variant, out } => {
            let (bn, bp) = pair(&base, "--base")?;
            let vs = variant
                .iter()
                .map(|v| pair(v, "--variant"))
                .collect::<Result<Vec<_>>>()?;
            let cmd = std::env::args().collect::<Vec<_>>().join(" ");
            let md = wetcell::orchestrate::campaign::write_effects((&bn, &bp), &vs, &out, &cmd)?;
            println!("{md}");
            Ok(ExitCode::SUCCESS)
        }
        Command::Pool { campaign, out } => {
            let cs = campaign
                .iter()
                .map(|c| pair(c, "--campaign"))
                .collect::<Result<Vec<_>>>()?;
            let cmd = std::env::args().collect::<Vec<_>>().join(" ");
            let md = wetcell::orchestrate::campaign::write_pool(&cs, &out, &cmd)?;
            println!("{md}");
            Ok(ExitCode::SUCCESS)
        }
        _ => unreachable!("cli::campaign called with another command"),
    }
}

//! Across campaigns: the screening table's arms (`effects.json`) and the
//! pool of packings (`pool.json`, `pool.md`) from their committed results.

use super::*;

/// A campaign's branched runs with a plateau check, as one arm of a
/// screening table ([`crate::analysis::effects`]).
pub fn arm(name: &str, s: &Summary) -> crate::analysis::effects::Arm {
    use crate::analysis::effects::{Arm, Point};
    Arm {
        name: name.to_string(),
        points: s
            .runs
            .iter()
            .filter(|r| r.role == "branch")
            .filter_map(|r| {
                let c = r.check.as_ref()?;
                Some(Point {
                    key: r.key.clone(),
                    volume_nl: r.volume_nl,
                    torque_nm: c.mean,
                    se_nm: c.se,
                    rel_sd: c.std_dev / c.mean.abs(),
                    tau_int_s: c.tau_int,
                    window_s: c.window_end - c.window_start,
                    precise: c.precise,
                })
            })
            .collect(),
    }
}

/// `wetcell effects`: the screening table of `variants` (name, the path
/// of its `campaign.json`) against `base`, written as `effects.md` and
/// `effects.json` into `out`; returns the Markdown.
pub fn write_effects(
    base: (&str, &Path),
    variants: &[(String, PathBuf)],
    out: &Path,
    command: &str,
) -> Result<String> {
    use crate::analysis::effects;
    let b = arm(base.0, &read_summary(base.1)?);
    let mut vs = Vec::new();
    for (n, p) in variants {
        vs.push(arm(n, &read_summary(p)?));
    }
    let e = effects::effects(&b, &vs);
    let md = format!(
        "# Effects of the settings\n\nMade by `{command}`.\n\n{}",
        effects::markdown(&e)
    );
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    crate::files::output::write_atomic(&out.join("effects.md"), md.as_bytes())?;
    crate::files::output::write_atomic(
        &out.join("effects.json"),
        serde_json::to_string_pretty(&e)?.as_bytes(),
    )?;
    Ok(md)
}

/// A campaign's dry trajectory: the pre-shear and its 0 nl continuation
/// joined (the branch continues it bit for bit from its end), or one of
/// them alone.
enum Dry {
    Joined {
        t: Vec<f64>,
        x: Vec<f64>,
        pre: usize,
        branch: usize,
    },
    One {
        run: usize,
        t: Vec<f64>,
        x: Vec<f64>,
    },
}

fn dry_trajectory(s: &Summary, series: &[(usize, shearcell::TimeSeries)]) -> Option<Dry> {
    let of = |role: &str| {
        s.runs
            .iter()
            .position(|r| r.role == role && r.volume_nl == 0.0)
            .and_then(|k| series.iter().find(|(i, _)| *i == k).map(|(_, t)| (k, t)))
    };
    match (of("pre-shear"), of("branch")) {
        (Some((kp, tp)), Some((kb, tb)))
            if (s.runs[kb].start_s - s.runs[kp].simulated_s).abs() < 1e-6 =>
        {
            let end = tp.t.last().copied().unwrap_or(f64::NEG_INFINITY);
            let (mut t, mut x) = (tp.t.clone(), tp.torque_full.clone());
            for (ti, xi) in tb.t.iter().zip(&tb.torque_full) {
                if *ti > end {
                    t.push(*ti);
                    x.push(*xi);
                }
            }
            Some(Dry::Joined {
                t,
                x,
                pre: kp,
                branch: kb,
            })
        }
        (_, Some((kb, tb))) => Some(Dry::One {
            run: kb,
            t: tb.t.clone(),
            x: tb.torque_full.clone(),
        }),
        (Some((kp, tp)), None) => Some(Dry::One {
            run: kp,
            t: tp.t.clone(),
            x: tp.torque_full.clone(),
        }),
        (None, None) => None,
    }
}

/// The paired slope of a campaign's packing ([`crate::analysis::paired`]):
/// its steady wet branches (from `samples`, this campaign's) against its
/// dry trajectory at the same times; why it has none otherwise.
fn paired_slope_of(
    name: &str,
    s: &Summary,
    series: &[(usize, shearcell::TimeSeries)],
    dry: Option<&Dry>,
    samples: &[crate::analysis::pool::Sample],
) -> std::result::Result<crate::analysis::paired::PairedSlope, String> {
    use crate::analysis::paired::{paired_slope, Branch, Pairing};
    let (t, x) = match dry {
        Some(Dry::Joined { t, x, .. }) | Some(Dry::One { t, x, .. }) => (t, x),
        None => return Err(format!("{name}: no dry trajectory")),
    };
    let mut branches = Vec::new();
    for smp in samples
        .iter()
        .filter(|m| m.steady && m.volume_nl > 0.0 && m.runs == "branch")
    {
        let Some(k) = s.runs.iter().position(|r| smp.keys.contains(&r.key)) else {
            continue;
        };
        let Some((_, ts)) = series.iter().find(|(i, _)| *i == k) else {
            continue;
        };
        branches.push((smp, ts));
    }
    if branches.is_empty() {
        return Err(format!("{name}: no steady wet branch"));
    }
    let packing = samples
        .first()
        .map(|m| m.packing.clone())
        .unwrap_or_default();
    let bs: Vec<Branch> = branches
        .iter()
        .map(|(m, ts)| Branch {
            key: &m.keys[0],
            volume_nl: m.volume_nl,
            window_s: m.window_s,
            t: &ts.t,
            x: &ts.torque_full,
        })
        .collect();
    paired_slope(name, &packing, t, x, &bs, Pairing::torque())
}

/// A campaign read for the pool ([`pool_campaign`]).
pub struct PoolCampaign {
    /// Its steady torques as samples.
    pub samples: Vec<crate::analysis::pool::Sample>,
    /// Its packing's paired slope, or why it has none.
    pub paired: std::result::Result<crate::analysis::paired::PairedSlope, String>,
    /// Whether its cell is the paper's (None: recorded before that field).
    pub paper_cell: Option<bool>,
    /// Its band cohesions, from the report beside its `campaign.json`, or
    /// why it has none.
    pub cohesion: std::result::Result<Cohesion, String>,
}

/// A campaign's band fits as samples of the cohesion pool
/// ([`crate::analysis::pool::Quantity::cohesion`]), from its report
/// (`report/summary.json` beside `campaign.json`, which `campaign` writes
/// once two branches are done).
pub struct Cohesion {
    /// One sample per run of the report that is a run of a torque sample:
    /// c and its SE from the band fit over the run's own steady window, the
    /// time blocks as n_eff, the torque sample's packing, steadiness and
    /// core time. The dry one is the 0 nl branch (the pre-shear is not in
    /// the report).
    pub samples: Vec<crate::analysis::pool::Sample>,
    /// The same runs' band fits, for mu.
    pub bands: Vec<crate::report::BandResult>,
    /// The same runs' points of eq. 12, T = c' M (mu P_avg + c), T the
    /// report's mean over the run's window.
    pub eq12: Vec<crate::report::Eq12Run>,
    /// The packing's paired slope a: each wet run's snapshot fits minus
    /// the dry run's at the same snapshot times
    /// ([`crate::analysis::paired::Pairing::snapshots`]), or why none.
    pub paired: std::result::Result<crate::analysis::paired::PairedSlope, String>,
}

/// See [`Cohesion`]; `torque` are the campaign's torque samples.
fn cohesion_of(
    name: &str,
    path: &Path,
    torque: &[crate::analysis::pool::Sample],
) -> std::result::Result<Cohesion, String> {
    let rp = path
        .parent()
        .unwrap_or(Path::new("."))
        .join("report")
        .join("summary.json");
    let text = std::fs::read_to_string(&rp)
        .map_err(|e| format!("{name}: no report ({}: {e})", rp.display()))?;
    let r: crate::report::Report = crate::json::from_str(&text).map_err(|e| {
        format!(
            "{name}: {}: not a report summary of this wetcell: {e}",
            rp.display()
        )
    })?;
    let (mut samples, mut bands, mut without) = (Vec::new(), Vec::new(), Vec::new());
    let mut eq12 = Vec::new();
    for run in &r.runs {
        // A store's run directory is runs/<key>/<name>.
        let key = run
            .dir
            .parent()
            .and_then(|p| p.file_name())
            .map(|k| k.to_string_lossy().to_string())
            .unwrap_or_default();
        let Some(t) = torque.iter().find(|t| t.keys.contains(&key)) else {
            continue;
        };
        let Some(b) = &run.band else {
            without.push(format!(
                "{} nl: {}",
                run.volume_nl,
                run.band_error.as_deref().unwrap_or("no band fit")
            ));
            continue;
        };
        samples.push(crate::analysis::pool::Sample {
            replica: name.to_string(),
            // The dry torque sample joins the pre-shear and its 0 nl
            // continuation (keys in that order); a band fit is one run's.
            runs: match t.keys.iter().position(|k| *k == key) {
                Some(0) if t.keys.len() > 1 => "pre-shear".into(),
                Some(_) if t.keys.len() > 1 => "branch 0 nl".into(),
                _ => t.runs.clone(),
            },
            keys: vec![key],
            packing: t.packing.clone(),
            volume_nl: run.volume_nl,
            value: b.c_pa,
            se: b.se_c_pa,
            n_eff: b.time_blocks.max(2) as f64,
            window_s: [run.torque.window_start_s, run.torque.window_end_s],
            steady: t.steady && b.se_c_pa > 0.0,
            core_s: t.core_s,
        });
        eq12.push(crate::report::Eq12Run {
            rupture_distance_m: run.rupture_distance_m,
            run: crate::analysis::fit::TorqueRun {
                torque: run.torque.mean_nm,
                torque_se: Some(run.torque.se_nm.max(1e-300)),
                mu: b.mu,
                p_avg: b.p_avg_pa,
                c: b.c_pa,
                lever_m3: run.lever_m3,
            },
        });
        bands.push(b.clone());
    }
    let paired = cohesion_pairs(name, &samples, &bands);
    if samples.is_empty() {
        return Err(format!(
            "{name}: its report ({}) has no band fit of its runs{}",
            rp.display(),
            if without.is_empty() {
                String::new()
            } else {
                format!(" ({})", without.join("; "))
            }
        ));
    }
    Ok(Cohesion {
        samples,
        bands,
        eq12,
        paired,
    })
}

/// The paired cohesion slope of a campaign's packing from its runs' snapshot
/// fits: the dry run (0 nl) against each steady wet run at the same times.
fn cohesion_pairs(
    name: &str,
    samples: &[crate::analysis::pool::Sample],
    bands: &[crate::report::BandResult],
) -> std::result::Result<crate::analysis::paired::PairedSlope, String> {
    use crate::analysis::paired::{paired_slope, Branch, Pairing};
    let series = |b: &crate::report::BandResult| -> (Vec<f64>, Vec<f64>) {
        b.snapshot_fits.iter().map(|f| (f.t_s, f.c_pa)).unzip()
    };
    let Some(k) = samples.iter().position(|s| s.volume_nl == 0.0) else {
        return Err(format!("{name}: no dry run in its report"));
    };
    let (dt, dx) = series(&bands[k]);
    if dt.is_empty() {
        return Err(format!(
            "{name}: its report has no snapshot fits (a report of before they were written)"
        ));
    }
    // (sample index, its snapshot times, its c).
    type Wet = (usize, Vec<f64>, Vec<f64>);
    let wet: Vec<Wet> = samples
        .iter()
        .enumerate()
        .filter(|(_, s)| s.volume_nl > 0.0 && s.steady)
        .map(|(i, _)| {
            let (t, x) = series(&bands[i]);
            (i, t, x)
        })
        .collect();
    let bs: Vec<Branch> = wet
        .iter()
        .map(|(i, t, x)| Branch {
            key: &samples[*i].keys[0],
            volume_nl: samples[*i].volume_nl,
            window_s: samples[*i].window_s,
            t,
            x,
        })
        .collect();
    if bs.is_empty() {
        return Err(format!("{name}: no steady wet run in its report"));
    }
    paired_slope(
        name,
        &samples[k].packing,
        &dt,
        &dx,
        &bs,
        Pairing::snapshots(),
    )
}

/// A campaign's steady torques as samples of a pool
/// ([`crate::analysis::pool`]), from its `campaign.json` and time series
/// (today's plateau rule, the campaign's thresholds). The dry sample is
/// the pre-shear and its continuation, the 0 nl branch, as one trajectory
/// (the branch continues it bit for bit from its end); each wet branch is
/// a sample of its own. Direct runs (from rest, another protocol) are left
/// out. With them, the packing's paired slope and whether the cell is the
/// paper's; the campaign is read once.
pub fn pool_campaign(name: &str, path: &Path) -> Result<PoolCampaign> {
    use crate::analysis::pool::Sample;
    let (s, series) = read_with_series(path)?;
    let cost = |r: &RunResult| (r.simulated_s - r.start_s).max(0.0) * r.core_per_sim_s();
    // The packing: the pre-shear every branch of the campaign starts from.
    let packing = s
        .runs
        .iter()
        .find(|r| r.role == "pre-shear")
        .map(|r| r.key.clone())
        .unwrap_or_default();
    let mut out = Vec::new();
    let mut push = |runs: String,
                    keys: Vec<String>,
                    r: &RunResult,
                    t: &[f64],
                    x: &[f64],
                    core_s: f64|
     -> Result<()> {
        let core_s = if core_s.is_finite() { core_s } else { 0.0 };
        // A run with too few samples for the plateau rule (a branch that has
        // only begun) is listed as not steady, with the reason, and left out
        // of the fit; it does not stop the pool.
        let (runs, torque_nm, se_nm, n_eff, window_s, steady) =
            match plateau::check(t, x, &s.criteria) {
                Ok(c) => (
                    runs,
                    c.mean,
                    c.se,
                    c.n_eff,
                    [c.window_start, c.window_end],
                    c.steady,
                ),
                Err(e) => (
                    format!("{runs} (no check: {e})"),
                    f64::NAN,
                    f64::NAN,
                    0.0,
                    [f64::NAN, f64::NAN],
                    false,
                ),
            };
        out.push(Sample {
            replica: name.to_string(),
            runs,
            keys,
            packing: packing.clone(),
            volume_nl: r.volume_nl,
            value: torque_nm,
            se: se_nm,
            n_eff,
            window_s,
            steady,
            core_s,
        });
        Ok(())
    };
    let dry = dry_trajectory(&s, &series);
    match &dry {
        Some(Dry::Joined { t, x, pre, branch }) => {
            let core = cost(&s.runs[*pre]) + cost(&s.runs[*branch]);
            let keys = vec![s.runs[*pre].key.clone(), s.runs[*branch].key.clone()];
            push(
                "pre-shear + branch 0 nl".into(),
                keys,
                &s.runs[*branch],
                t,
                x,
                core,
            )?;
        }
        Some(Dry::One { run, t, x }) => push(
            if s.runs[*run].role == "pre-shear" {
                "pre-shear"
            } else {
                "branch"
            }
            .into(),
            vec![s.runs[*run].key.clone()],
            &s.runs[*run],
            t,
            x,
            cost(&s.runs[*run]),
        )?,
        None => {}
    }
    for (k, t) in &series {
        let r = &s.runs[*k];
        if r.role == "branch" && r.volume_nl != 0.0 {
            push(
                "branch".into(),
                vec![r.key.clone()],
                r,
                &t.t,
                &t.torque_full,
                cost(r),
            )?;
        }
    }
    let paired = paired_slope_of(name, &s, &series, dry.as_ref(), &out);
    let cohesion = cohesion_of(name, path, &out);
    Ok(PoolCampaign {
        samples: out,
        paired,
        paper_cell: s.paper_cell,
        cohesion,
    })
}

/// Pool campaigns of one setting (`NAME`, path of each `campaign.json`) and
/// compare T0, b and b' with the paper: `pool.md` and `pool.json` in
/// `out`. Returns the Markdown.
pub fn write_pool(campaigns: &[(String, PathBuf)], out: &Path, command: &str) -> Result<String> {
    use crate::analysis::pool::{self, Target};
    let mut samples = Vec::new();
    let mut unrecorded = Vec::new();
    let mut shared = Vec::new();
    let mut paired = Vec::new();
    let mut no_pairs = Vec::new();
    let (mut c_samples, mut bands, mut no_cohesion) = (Vec::new(), Vec::new(), Vec::new());
    let mut eq12 = Vec::new();
    let (mut c_paired, mut c_no_pairs) = (Vec::new(), Vec::new());
    for (n, p) in campaigns {
        let c = pool_campaign(n, p)?;
        match c.cohesion {
            Ok(co) => {
                let packing = co
                    .samples
                    .first()
                    .map(|m| m.packing.clone())
                    .unwrap_or_default();
                match co.paired {
                    Ok(q)
                        if !c_paired
                            .iter()
                            .any(|p: &crate::analysis::paired::PairedSlope| {
                                p.packing == packing
                            }) =>
                    {
                        c_paired.push(q)
                    }
                    Ok(_) => c_no_pairs.push(format!("{n}: its packing's pairs entered already")),
                    Err(why) => c_no_pairs.push(why),
                }
                for ((x, b), e) in co.samples.into_iter().zip(co.bands).zip(co.eq12) {
                    // A run an earlier campaign brought enters once.
                    if !c_samples
                        .iter()
                        .any(|s: &pool::Sample| s.keys.iter().any(|k| x.keys.contains(k)))
                    {
                        bands.push(b);
                        eq12.push(e);
                        c_samples.push(x);
                    }
                }
            }
            Err(why) => no_cohesion.push(why),
        }
        match c.paper_cell {
            Some(false) => anyhow::bail!(
                "--campaign {n}={}: its cell is not the paper's (R_i, R_o, R_s or the contact angle differ from reference/paper.toml); nothing to compare with the paper",
                p.display()
            ),
            Some(true) => {}
            None => unrecorded.push(n.clone()),
        }
        let mine = c.samples;
        let packing = mine.first().map(|m| m.packing.clone()).unwrap_or_default();
        if paired
            .iter()
            .any(|q: &crate::analysis::paired::PairedSlope| q.packing == packing)
        {
            no_pairs.push(format!("{n}: its packing's pairs entered already"));
        } else {
            match c.paired {
                Ok(q) => paired.push(q),
                Err(why) => no_pairs.push(why),
            }
        }
        for x in mine {
            // A run an earlier campaign brought already (one pre-shear in
            // two campaigns of a store) enters once.
            match samples.iter().find(|s: &&crate::analysis::pool::Sample| {
                s.keys.iter().any(|k| x.keys.contains(k))
            }) {
                Some(s) => shared.push(format!(
                    "{} {} ({} nl, {}) is also in {}",
                    x.replica,
                    x.runs,
                    x.volume_nl,
                    x.keys.join("+"),
                    s.replica
                )),
                None => samples.push(x),
            }
        }
    }
    let paper = crate::reference::paper()?;
    let target = |name: &str| -> Result<Target> {
        Ok(Target {
            value: paper.coefficient(name)?.value,
            margin: paper.margin(name)?.relative,
        })
    };
    let theta = paper.liquid("contact_angle")?;
    anyhow::ensure!(
        theta.unit == "deg",
        "reference/paper.toml: liquid.contact_angle in {}, expected deg",
        theta.unit
    );
    let p = pool::pool(
        &pool::Quantity::torque(),
        &samples,
        &paired,
        [target("T0")?, target("b")?, target("b_prime")?],
        crate::analysis::fit::rupture_factor(theta.value.to_radians()),
    )
    .map_err(|e| anyhow::anyhow!("pooling {} campaign(s): {e}", campaigns.len()))?;
    let md = format!(
        "# The campaigns pooled against the paper\n\nMade by `{command}`.\n\nCampaigns: {}.{}\n\n{}",
        campaigns
            .iter()
            .map(|(n, p)| format!("{n} (`{}`)", p.display()))
            .collect::<Vec<_>>()
            .join(", "),
        [
            (
                &unrecorded,
                ", ",
                " The campaign.json of {} is older than the record of its cell: taken as the paper's.",
            ),
            (&shared, "; ", " Left out, their runs entered already: {}."),
            (
                &no_pairs,
                "; ",
                " No paired differences (b from their own means instead): {}.",
            ),
        ]
        .iter()
        .filter(|(list, _, _)| !list.is_empty())
        .map(|(list, sep, text)| text.replace("{}", &list.join(sep)))
        .collect::<String>(),
        pool::markdown(&p)
    );
    let mut figs = crate::report::pool_figures(&p, target("T0")?.value, target("b")?.value)?;
    // The cohesion: the same model over the campaigns' band fits.
    let rf = p.rupture_factor;
    let pc = pool::pool(
        &pool::Quantity::cohesion(),
        &c_samples,
        &c_paired,
        [target("c0")?, target("a")?, target("a_prime")?],
        rf,
    );
    let steady_bands: Vec<&crate::report::BandResult> = bands
        .iter()
        .zip(&c_samples)
        .filter(|(_, s)| s.steady)
        .map(|(b, _)| b)
        .collect();
    let mu = crate::report::mu_over_runs(&steady_bands)
        .map(|(m, se, dof)| -> Result<_> {
            let t = target("mu")?;
            Ok((
                m,
                se,
                dof,
                crate::analysis::verdict::compare_to_published(
                    m, se, dof as f64, t.value, t.margin,
                )
                .map_err(|e| anyhow::anyhow!("mu: {e}"))?,
            ))
        })
        .transpose()?;
    // c' of eq. 12 over the same runs, by the fit each report makes
    // (`fit::fit_c_prime`, each run with its own cell's M): T = c' M (mu
    // P_avg + c) through the origin, weighted by 1/SE_T^2, the SE scaled by
    // the Birge ratio where the runs scatter more than their torques' SEs
    // (their mu and c do), on n - 1 dof.
    let steady12: Vec<crate::report::Eq12Run> = eq12
        .iter()
        .zip(&c_samples)
        .filter(|(_, s)| s.steady)
        .map(|(e, _)| *e)
        .collect();
    let c_prime = (steady12.len() >= 2)
        .then(|| -> Result<_> {
            let f = crate::analysis::fit::fit_c_prime(
                &steady12.iter().map(|e| e.run).collect::<Vec<_>>(),
                crate::analysis::fit::SeScaling::Auto,
            )
            .map_err(|e| anyhow::anyhow!("c': {e}"))?;
            let t = target("c_prime")?;
            let v = crate::analysis::verdict::compare_to_published(
                f.fit.k,
                f.fit.se,
                f.fit.dof as f64,
                t.value,
                t.margin,
            )
            .map_err(|e| anyhow::anyhow!("c': {e}"))?;
            Ok((f, v))
        })
        .transpose()?;
    let mut md = md;
    md.push_str(&format!(
        "\n# The cohesion: c = c0 + a V_b^(1/3) (eq. 6)\n\nThe same model over the band fits of the campaigns' reports (each campaign's `report/summary.json`); a packing's paired differences are its wet runs' snapshot fits (each snapshot's band fit at the run's band nodes) minus its dry run's at the same snapshot times, their SE s / sqrt(n) (snapshots 1 s apart are nearly independent).{}{}\n\n",
        if no_cohesion.is_empty() {
            String::new()
        } else {
            format!(" No band fits from: {}.", no_cohesion.join("; "))
        },
        if c_no_pairs.is_empty() {
            String::new()
        } else {
            format!(" No paired differences (a from their own means instead): {}.", c_no_pairs.join("; "))
        }
    ));
    match &pc {
        Ok(pc) => {
            md.push_str(&pool::markdown(pc));
            figs.extend(crate::report::pool_figures(
                pc,
                target("c0")?.value,
                target("a")?.value,
            )?);
        }
        Err(e) => md.push_str(&format!("No cohesion pool: {e}.\n")),
    }
    // The cohesion with one mu for every run (the paper: mu "approximately
    // equal to 0.15", and "an offset is observed" as the volume grows): each
    // run's line through its band's mean point, shifted to the common mu.
    let pcs = mu.as_ref().map(|(m, se_mu, dof, _)| {
        let steady: Vec<(&pool::Sample, &crate::report::BandResult)> = c_samples
            .iter()
            .zip(&bands)
            .filter(|(s, _)| s.steady)
            .collect();
        let p_avg = steady.iter().map(|(_, b)| b.p_avg_pa).sum::<f64>() / steady.len() as f64;
        let samples: Vec<pool::Sample> = steady
            .iter()
            .map(|(s, b)| pool::Sample {
                value: b.c_pa + (b.mu - m) * b.p_avg_pa,
                se: 1.0,
                ..(*s).clone()
            })
            .collect();
        pool::pool(
            &pool::Quantity::cohesion_common_mu(
                *m,
                ((p_avg * se_mu).powi(2), (*dof).max(1) as f64),
            ),
            &samples,
            &[],
            [target("c0")?, target("a")?, target("a_prime")?],
            rf,
        )
        .map_err(|e| anyhow::anyhow!(e))
    });
    md.push_str("\n# The cohesion with one mu for every run: c* = c0 + a V_b^(1/3)\n\n");
    let pcs = match pcs {
        Some(Ok(q)) => {
            md.push_str(&pool::markdown(&q));
            figs.extend(crate::report::pool_figures(
                &q,
                target("c0")?.value,
                target("a")?.value,
            )?);
            Some(q)
        }
        Some(Err(e)) => {
            md.push_str(&format!("No pool of c*: {e}.\n"));
            None
        }
        None => {
            md.push_str("No pool of c*: no steady band fit for mu.\n");
            None
        }
    };
    if let Some((m, se, dof, v)) = &mu {
        md.push_str(&format!(
            "\nmu over the {} steady runs' band fits (the paper's one value for every volume; SE the s.d. of the runs' mu over sqrt(n)): {m:.4} +- {se:.4} on {dof} dof against the paper's {} (ratio {:.3}, 90 % CI [{:.3}, {:.3}], margin {}): {:?}.\n",
            steady_bands.len(),
            v.published,
            v.ratio,
            v.ci90_low,
            v.ci90_high,
            v.margin,
            v.verdict
        ));
    }
    if let Some((f, _)) = &c_prime {
        figs.push(crate::report::pool_fig5(
            &steady12,
            f,
            target("c_prime")?.value,
            target("T0")?.value,
            target("b_prime")?.value,
        )?);
    }
    match &c_prime {
        Some((crate::analysis::fit::CPrimeFit { fit: f, .. }, v)) => md.push_str(&format!(
            "\nc' of eq. 12, T = c' M (mu P_avg + c), over the same {} steady runs (each run's torque over its window, its band's mu, c and P_avg, M from its fill height; a line through the origin weighted by 1/SE_T^2{}, as each report's eq. 12): {:.4} +- {:.4} on {} dof against the paper's {} (ratio {:.3}, 90 % CI [{:.3}, {:.3}], margin {}): {:?}.\n",
            f.n,
            if f.scaled { format!(", the SE scaled by the Birge ratio sqrt(chi^2/dof) = {:.2}", f.chi2_per_dof.sqrt()) } else { String::new() },
            f.k, f.se, f.dof, v.published, v.ratio, v.ci90_low, v.ci90_high, v.margin, v.verdict
        )),
        None => md.push_str("\nNo c' of eq. 12: fewer than two steady runs with a band fit.\n"),
    }
    // Every coefficient in one table.
    md.push_str("\n# Every coefficient against the paper\n\n| coefficient | estimate | SE | dof | paper | ratio | 90 % CI | margin | verdict |\n|---|---:|---:|---:|---:|---:|---|---:|---|\n");
    let rows = p
        .coefficients
        .iter()
        .chain(&p.slope_inverse_variance)
        .chain(
            pc.iter()
                .flat_map(|pc| pc.coefficients.iter().chain(&pc.slope_inverse_variance)),
        )
        .map(|c| (format!("{} [{}]", c.name, c.unit), &c.comparison))
        .chain(pcs.iter().flat_map(|q| {
            q.coefficients
                .iter()
                .map(|c| (format!("{} [{}], common mu", c.name, c.unit), &c.comparison))
        }))
        .chain(mu.iter().map(|(_, _, _, v)| ("mu [1]".to_string(), v)))
        .chain(c_prime.iter().map(|(_, v)| ("c_prime [1]".to_string(), v)))
        .chain(
            std::iter::once(&p)
                .chain(pc.iter())
                .flat_map(|q| &q.one_packing)
                .map(|o| {
                    (
                        format!("{} [{}], the paper as one packing", o.name, o.unit),
                        &o.comparison,
                    )
                }),
        );
    for (name, v) in rows {
        md.push_str(&format!("| {name} | {} |\n", pool::comparison_cells(v)));
    }
    let md = format!(
        "{md}\n## Figures\n\n{}",
        figs.iter()
            .map(|(f, _)| format!("- [{f}]({f})\n"))
            .collect::<String>()
    );
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    // A pool that has no cohesion leaves no earlier pool's file to be read
    // as this one's.
    write_or_remove(&out.join("pool_cohesion.json"), pc.as_ref().ok())?;
    write_or_remove(&out.join("pool_cohesion_common_mu.json"), pcs.as_ref())?;
    for (f, svg) in &figs {
        crate::files::output::write_atomic(&out.join(f), svg.as_bytes())?;
    }
    crate::files::output::write_atomic(&out.join("pool.md"), md.as_bytes())?;
    crate::files::output::write_atomic(
        &out.join("pool.json"),
        serde_json::to_string_pretty(&p)?.as_bytes(),
    )?;
    Ok(md)
}

/// `value` as JSON at `path`, or, without one, no file there.
fn write_or_remove(path: &Path, value: Option<&crate::analysis::pool::Pool>) -> Result<()> {
    match value {
        Some(v) => {
            crate::files::output::write_atomic(path, serde_json::to_string_pretty(v)?.as_bytes())
        }
        None if path.exists() => std::fs::remove_file(path)
            .with_context(|| format!("cannot remove the earlier {}", path.display())),
        None => Ok(()),
    }
}

//! From run directories to results: every run (any code) is read from the
//! common tables it left (`summary.json`, `timeseries.csv`,
//! `snapshots/particles_K.csv` and `contacts_K.csv`), analysed the same way
//! (steady window and block-averaged torque, coarse-grained fields over the
//! snapshots of the window, the shear band and its `tau = mu P + c` fit),
//! then the runs of one code and case are fitted to the paper's laws
//! (eqs. 6, 7, 9, 10) and compared with the paper and with each other.
//! [`write()`] turns that into `summary.json`, `report.md`, `index.html` and
//! SVG figures.
//!
//! The run's tables are read through `files::timeseries` (polars) and
//! `files::snapshot` (serde rows).

pub mod fields;
pub mod figures;
pub mod gate;
pub mod junit;

use crate::analysis::{band, cg, fit, steady, verdict};
use crate::cell::shearcell::{CellInfo, ShearSummary};
use crate::files::snapshot;
use crate::units::sig4;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Options of the analysis.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Options {
    /// Coarse-graining width in particle diameters (default 0.5).
    pub cg_width_d: f64,
    /// Band threshold: fraction of the row maximum of the strain rate.
    pub band_fraction: f64,
    /// Smallest pressure of a band point, Pa (default: the paper's 100 Pa
    /// scaled by the fill height, 100 Pa x H / 0.039 m, so that a smaller
    /// cell leaves out the same top part of its depth).
    pub p_min: Option<f64>,
    /// Start of the averaging window as a fraction of the simulated time
    /// (default: none, the MSER-5 start of the steady state).
    pub window_start_fraction: Option<f64>,
    /// Factor on p_min (1 in reports; the sensitivity table varies it).
    pub p_min_factor: f64,
    /// Band rows closer than this to the bottom (z = 0, the top of its wall
    /// particles) are left out, in mean diameters (default 2, as the side
    /// walls are; at most a third of the fill height): next to wall
    /// particles tau/P rises and the straight line's intercept goes
    /// negative (issue 16).
    pub bottom_gap_d: f64,
    /// Shear-stress definition of the band fit (default sqrt(J2), the
    /// group's; the other is the shear on the planes of the azimuthal flow).
    /// Reports written before it existed used the default.
    #[serde(default)]
    pub shear_stress: cg::ShearStress,
    /// P and tau from the contact stress alone, without the kinetic part
    /// (default false: the total stress, as reports before it).
    #[serde(default)]
    pub contact_stress_only: bool,
    /// How contacts between mobile and wall particles enter the contact
    /// stress (default: as pairs, the full branch; reports before it).
    #[serde(default)]
    pub wall_contacts: WallContacts,
}

/// How a contact between a mobile particle and a wall particle enters the
/// coarse-grained contact stress (issue 16: at the bottom 42 % of P comes
/// from them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallContacts {
    /// An ordinary pair: f (x) b on the whole branch, to the wall particle's
    /// centre (inside the wall layer).
    #[default]
    Pair,
    /// A boundary contact (Weinhart et al. 2012): f (x) b carried on the
    /// mobile particle's part of the branch only, from its centre to the
    /// contact point (fraction r_m / (r_m + r_w) of the branch), as a
    /// geometric wall's.
    MobileSide,
    /// Left out of the stress.
    LeftOut,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            cg_width_d: 0.5,
            band_fraction: 0.8,
            p_min: None,
            window_start_fraction: None,
            p_min_factor: 1.0,
            bottom_gap_d: 2.0,
            shear_stress: cg::ShearStress::SqrtJ2,
            contact_stress_only: false,
            wall_contacts: WallContacts::Pair,
        }
    }
}

/// The law coefficients of one analysis variant (one analysis choice
/// changed from the report's options), for the sensitivity table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SensitivityRow {
    /// What was changed (`CG width 0.25 d`, ...).
    pub variant: String,
    /// Code.
    pub code: String,
    /// Laws.
    pub laws: String,
    /// Case.
    pub case: String,
    /// c0 and a of eq. 6 (Pa, Pa/m) with standard errors.
    pub c0_a: Option<[f64; 4]>,
    /// T0 and b of eq. 9 (N m, N) with standard errors.
    pub t0_b: Option<[f64; 4]>,
    /// Mean friction coefficient mu of the band fits over the runs.
    pub mu_mean: f64,
}

/// The analysis variants of the sensitivity table: CG width halved and
/// doubled, band fraction 0.7 and 0.9, p_min halved and doubled, the window
/// starting at a quarter and at half of the simulated time.
pub fn variants(base: &Options) -> Vec<(String, Options)> {
    let mut out = vec![("as reported".to_string(), base.clone())];
    for f in [0.5, 2.0] {
        let mut o = base.clone();
        o.cg_width_d = base.cg_width_d * f;
        out.push((format!("CG width {} d", o.cg_width_d), o));
    }
    for b in [0.7, 0.9] {
        let mut o = base.clone();
        o.band_fraction = b;
        out.push((format!("band fraction {b}"), o));
    }
    for f in [0.5, 2.0] {
        let mut o = base.clone();
        o.p_min_factor = base.p_min_factor * f;
        out.push((format!("p_min x {f}"), o));
    }
    for w in [0.25, 0.5] {
        let mut o = base.clone();
        o.window_start_fraction = Some(w);
        out.push((format!("window from {w} of the run"), o));
    }
    let mut o = base.clone();
    o.bottom_gap_d = 0.0;
    out.push(("rows next to the bottom kept".to_string(), o));
    let mut o = base.clone();
    o.shear_stress = match base.shear_stress {
        cg::ShearStress::SqrtJ2 => cg::ShearStress::RThetaZTheta,
        cg::ShearStress::RThetaZTheta => cg::ShearStress::SqrtJ2,
    };
    out.push((
        match o.shear_stress {
            cg::ShearStress::RThetaZTheta => "tau = sqrt(s_rtheta^2 + s_ztheta^2)",
            cg::ShearStress::SqrtJ2 => "tau = sqrt(J2)",
        }
        .to_string(),
        o,
    ));
    let mut o = base.clone();
    o.contact_stress_only = !base.contact_stress_only;
    out.push((
        if o.contact_stress_only {
            "contact stress only (no kinetic part)"
        } else {
            "kinetic part included"
        }
        .to_string(),
        o,
    ));
    for (w, name) in [
        (WallContacts::Pair, "wall-particle contacts as pairs"),
        (
            WallContacts::MobileSide,
            "wall-particle contacts on the mobile side only",
        ),
        (WallContacts::LeftOut, "wall-particle contacts left out"),
    ] {
        if w != base.wall_contacts {
            let mut o = base.clone();
            o.wall_contacts = w;
            out.push((name.to_string(), o));
        }
    }
    out
}

/// Re-analyse the runs under each variant and fit the laws: the effect of
/// the analysis choices on the coefficients.
pub fn sensitivity(dirs: &[PathBuf], base: &Options) -> Result<Vec<SensitivityRow>> {
    let mut rows = Vec::new();
    for (name, o) in variants(base) {
        let mut runs = Vec::new();
        for d in dirs {
            match analyse_run(d, &o) {
                Ok(a) => runs.push(a.result),
                Err(e) => eprintln!("sensitivity `{name}`: {} not analysed: {e:#}", d.display()),
            }
        }
        for l in fit_laws(&runs) {
            let mus: Vec<f64> = runs
                .iter()
                .filter(|r| r.code == l.code && r.laws == l.laws && r.case == l.case)
                .filter_map(|r| r.band.as_ref().map(|b| b.mu))
                .collect();
            let four = |x: &Option<Line>| {
                x.as_ref()
                    .map(|f| [f.intercept, f.se_intercept, f.slope, f.se_slope])
            };
            rows.push(SensitivityRow {
                variant: name.clone(),
                code: l.code.clone(),
                laws: l.laws.clone(),
                case: l.case.clone(),
                c0_a: four(&l.c_vs_vb),
                t0_b: four(&l.t_vs_vb),
                mu_mean: if mus.is_empty() {
                    f64::NAN
                } else {
                    crate::stats::mean(&mus)
                },
            });
        }
    }
    Ok(rows)
}

/// The torque of one run over its steady window.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TorqueResult {
    /// Mean full-cell torque (eq. 8), N m.
    pub mean_nm: f64,
    /// Standard error, N m: the larger of the block-averaged and the
    /// autocorrelation-time estimates ([`crate::cell::shearcell::TorqueEstimate`]).
    pub se_nm: f64,
    /// Start of the steady window (MSER-5), s.
    pub window_start_s: f64,
    /// End of the window, s.
    pub window_end_s: f64,
    /// Samples in the window.
    pub samples: usize,
    /// Effective number of independent samples.
    pub n_eff: f64,
    /// A warning of the steady-state detection, if any.
    pub warning: Option<String>,
}

/// The shear band of one run and its `tau = mu P + c` fit.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BandResult {
    /// Friction coefficient mu.
    pub mu: f64,
    /// Its standard error (from the fit residuals; neighbouring nodes are
    /// correlated through the kernel, so this understates the uncertainty).
    pub se_mu: f64,
    /// Bulk cohesion c, Pa.
    pub c_pa: f64,
    /// Its standard error, Pa: the larger of the fit's and the time
    /// blocks'.
    pub se_c_pa: f64,
    /// The SE of c from the fit residuals over the band nodes, Pa (nodes
    /// are correlated through the kernel: too small alone).
    pub se_c_fit_pa: f64,
    /// The SE of c from the spread of the fits over consecutive blocks of
    /// the window's snapshots (same band nodes), Pa; NaN with fewer than 3
    /// snapshots.
    pub se_c_blocks_pa: f64,
    /// Number of those time blocks (0: none).
    pub time_blocks: usize,
    /// Mean pressure over the band points, Pa.
    pub p_avg_pa: f64,
    /// Band points in the fit.
    pub points: usize,
    /// Snapshots averaged.
    pub snapshots: usize,
    /// The fit of each snapshot of the window alone at the same band nodes
    /// (its time, mu, c): the cohesion's time series, which the pool pairs
    /// across the branches of one packing. Empty in reports of before.
    #[serde(default)]
    pub snapshot_fits: Vec<SnapshotFit>,
}

/// The band fit of one snapshot at the window's band nodes.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct SnapshotFit {
    /// Its time, s.
    pub t_s: f64,
    /// mu.
    pub mu: f64,
    /// c, Pa.
    pub c_pa: f64,
}

/// One analysed run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// Run directory.
    pub dir: PathBuf,
    /// Code.
    pub code: String,
    /// Code version line.
    pub code_version: String,
    /// The laws the code ran (`profile`, or `yade` for YADE's laws).
    pub laws: String,
    /// Case.
    pub case: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Rupture distance S_c (eq. 4), m.
    pub rupture_distance_m: f64,
    /// Contact angle of the bridge law, degrees.
    pub contact_angle_deg: f64,
    /// The lever of eq. 12, M = 2 pi H (R_o^2 - R_i^2) + 2/3 pi (R_o^3 +
    /// R_i^3 - 2 R_s^3), m^3, from the run's cell.
    pub lever_m3: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Torque.
    pub torque: TorqueResult,
    /// Band fit (None when there are no snapshots in the window or no band).
    pub band: Option<BandResult>,
    /// Why there is no band fit.
    pub band_error: Option<String>,
    /// The run's cell is the paper's (R_i, R_o and R_s of
    /// `reference/paper.toml`, to 1e-9 m, and its bridges' contact angle
    /// when wet): its laws are compared with the paper's, whatever the
    /// case's name.
    pub paper_cell: bool,
}

/// Whether a cell is the paper's (see [`RunResult::paper_cell`]).
pub fn is_paper_cell(cell: &CellInfo, wet: bool) -> bool {
    let Ok(p) = crate::reference::paper() else {
        return false;
    };
    let g = |n: &str| p.geometry(n).map(|x| x.value).unwrap_or(f64::NAN);
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9;
    let angle = p
        .liquid
        .get("contact_angle")
        .map(|x| x.value)
        .unwrap_or(f64::NAN);
    same(cell.inner_radius_m, g("R_i"))
        && same(cell.outer_radius_m, g("R_o"))
        && same(cell.split_radius_m, g("R_s"))
        && (!wet || (cell.contact_angle_deg - angle).abs() <= 1e-9)
}

/// A fitted straight line with its 90 % confidence intervals.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Line {
    /// Intercept.
    pub intercept: f64,
    /// Its standard error.
    pub se_intercept: f64,
    /// Slope.
    pub slope: f64,
    /// Its standard error.
    pub se_slope: f64,
    /// 90 % CI of the intercept.
    pub ci90_intercept: [f64; 2],
    /// 90 % CI of the slope.
    pub ci90_slope: [f64; 2],
    /// chi^2 per degree of freedom.
    pub chi2_per_dof: f64,
    /// Degrees of freedom.
    pub dof: usize,
}

impl Line {
    fn of(f: &fit::LineFit) -> Line {
        Line {
            intercept: f.a,
            se_intercept: f.se_a,
            slope: f.b,
            se_slope: f.se_b,
            ci90_intercept: f.ci90_a,
            ci90_slope: f.ci90_b,
            chi2_per_dof: f.chi2_per_dof,
            dof: f.dof,
        }
    }
}

/// The paper's laws fitted to the runs of one code, case and law set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LawFit {
    /// Code.
    pub code: String,
    /// Laws.
    pub laws: String,
    /// Case.
    pub case: String,
    /// Volumes, nl.
    pub volumes_nl: Vec<f64>,
    /// c = c0 + a V_b^(1/3) (eq. 6), Pa and Pa/m.
    pub c_vs_vb: Option<Line>,
    /// c = c0 + a' S_c (eq. 7).
    pub c_vs_sc: Option<Line>,
    /// T = T0 + b V_b^(1/3) (eq. 9), N m and N.
    pub t_vs_vb: Option<Line>,
    /// T = T0 + b' S_c (eq. 10).
    pub t_vs_sc: Option<Line>,
    /// b / b' against 1 + theta/2 (eq. 4): (ratio, expected); equal by
    /// construction when S_c = (1 + theta/2) V_b^(1/3) for every run.
    pub b_ratio: Option<(f64, f64)>,
    /// a / a' against 1 + theta/2: (ratio, expected).
    pub a_ratio: Option<(f64, f64)>,
    /// Eq. 12: c' fitted through the origin of T against M (mu P_avg + c),
    /// with its standard error; M in m^3.
    pub c_prime: Option<(f64, f64)>,
    /// mu over the runs with a band fit (the paper: "approximately equal to
    /// 0.15", one value for every volume): (mean, SE, dof) with SE the s.d.
    /// of the runs' mu over sqrt(n) (the spread between volumes, larger
    /// than each fit's SE), or the one run's SE.
    pub mu: Option<(f64, f64, usize)>,
    /// M of eq. 12, m^3.
    pub lever_m3: f64,
    /// T_macro = c' M (mu P_avg + c) per volume (nl, N m), for fig. 5.
    pub t_macro: Vec<(f64, f64)>,
    /// Why a fit is missing.
    pub notes: Vec<String>,
    /// Every run of the group is in the paper's cell
    /// ([`RunResult::paper_cell`]): the fit is compared with the paper.
    pub paper_cell: bool,
}

/// A verdict row.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VerdictRow {
    /// What is compared (`liggghts T(20 nl) vs native`, `T0 vs paper`).
    pub what: String,
    /// Estimate (or relative difference for two codes).
    pub estimate: f64,
    /// Reference.
    pub reference: f64,
    /// Ratio or relative difference.
    pub ratio: f64,
    /// 90 % CI of the ratio or difference.
    pub ci90: [f64; 2],
    /// Margin used.
    pub margin: f64,
    /// Verdict.
    pub verdict: String,
    /// Sample growth needed to decide (inconclusive only).
    pub grow_factor: Option<f64>,
}

/// Everything the report shows.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    /// wetcell version.
    pub wetcell_version: String,
    /// Git commit of the working tree, if known.
    pub commit: Option<String>,
    /// Machine (hostname, cores).
    pub machine: String,
    /// Options.
    pub options: Options,
    /// Runs.
    pub runs: Vec<RunResult>,
    /// Law fits.
    pub laws: Vec<LawFit>,
    /// Verdicts: each code against each other on the same case and volume.
    pub code_comparisons: Vec<VerdictRow>,
    /// Verdicts against the paper (the paper profile only).
    pub paper_comparisons: Vec<VerdictRow>,
    /// Notes (what was skipped and why).
    pub notes: Vec<String>,
    /// The law coefficients under other analysis choices (`wetcell report
    /// --sensitivity`; empty otherwise).
    pub sensitivity: Vec<SensitivityRow>,
}

/// The torque time series of a run: times (s) and full-cell torques (N m).
pub fn read_torque(dir: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let ts = crate::files::timeseries::read(&dir.join("timeseries.csv"))?;
    Ok((ts.t, ts.torque_full))
}

/// Read snapshot `k` of a run into the coarse-graining input, keeping the
/// mobile particles and every contact that touches one.
pub fn read_snapshot(
    dir: &Path,
    k: usize,
    cell: &CellInfo,
    wall: WallContacts,
) -> Result<cg::Snapshot> {
    let (pp, pc) = snapshot::paths(dir, k as u64);
    let (prows, crows) = snapshot::read(dir, k as u64)?;
    let mut pos: HashMap<i64, ([f64; 3], bool)> = HashMap::new();
    let mut radius: HashMap<i64, f64> = HashMap::new();
    let mut particles = Vec::new();
    for p in &prows {
        let x = [p.x_m, p.y_m, p.z_m];
        let mobile = p.group == "mobile";
        pos.insert(p.id, (x, mobile));
        radius.insert(p.id, p.radius_m);
        if mobile {
            let r = p.radius_m;
            particles.push(cg::Particle {
                id: p.id,
                radius: r,
                mass: cell.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r,
                pos: x,
                vel: [p.vx_m_s, p.vy_m_s, p.vz_m_s],
            });
        }
    }
    let t = prows.first().map(|p| p.t_s).unwrap_or(f64::NAN);
    let mut contacts = Vec::new();
    for (k, c) in crows.iter().enumerate() {
        let (i, j) = (c.id_i, c.id_j);
        let Some(&(xi, mi)) = pos.get(&i) else {
            bail!(
                "{}:{}: particle id {i} is not in {}",
                pc.display(),
                k + 2,
                pp.display()
            );
        };
        let mj = if j < 0 {
            false
        } else {
            pos.get(&j)
                .with_context(|| {
                    format!(
                        "{}:{}: particle id {j} is not in {}",
                        pc.display(),
                        k + 2,
                        pp.display()
                    )
                })?
                .1
        };
        if !(mi || mj) {
            continue;
        }
        let b = [c.bx_m, c.by_m, c.bz_m];
        if j >= 0 && mi != mj && wall != WallContacts::Pair {
            if wall == WallContacts::LeftOut {
                continue;
            }
            // The mobile particle as i of a boundary contact: the force on
            // it, the branch from its centre to the contact point.
            let (m, w, sign) = if mi { (i, j, 1.0) } else { (j, i, -1.0) };
            let (rm, rw) = (radius[&m], radius[&w]);
            let f = sign * rm / (rm + rw);
            let xm = pos[&m].0;
            let bm = [f * b[0], f * b[1], f * b[2]];
            contacts.push(cg::Contact {
                id_i: m,
                id_j: None,
                point: [xm[0] + bm[0], xm[1] + bm[1], xm[2] + bm[2]],
                branch: bm,
                force: [sign * c.fx_N, sign * c.fy_N, sign * c.fz_N],
                centre_i: xm,
            });
            continue;
        }
        contacts.push(cg::Contact {
            id_i: i,
            id_j: (j >= 0).then_some(j),
            point: [xi[0] + 0.5 * b[0], xi[1] + 0.5 * b[1], xi[2] + 0.5 * b[2]],
            branch: b,
            force: [c.fx_N, c.fy_N, c.fz_N],
            centre_i: xi,
        });
    }
    Ok(cg::Snapshot {
        t,
        particles,
        contacts,
    })
}

/// The (r, z) grid of a cell: cells of half a diameter from the axis to
/// R_o and from the bottom to 1.5 H.
pub fn grid(cell: &CellInfo) -> cg::Grid {
    let h = 0.5 * cell.d_mean_m;
    let nr = (cell.outer_radius_m / h).ceil() as usize;
    let nz = (1.5 * cell.fill_height_m / h).ceil() as usize;
    cg::Grid {
        r_min: 0.5 * h,
        r_max: (nr as f64 - 0.5) * h,
        nr,
        z_min: 0.5 * h,
        z_max: (nz as f64 - 0.5) * h,
        nz,
    }
}

/// The SEs of mu and c from the spread of the fits over up to 8
/// consecutive blocks of the snapshots, at the band's nodes (the selection
/// of the full window): (se_mu, se_c, blocks), or `None` with fewer than 3
/// snapshots. Snapshots 1 s apart are nearly independent where the
/// torque's correlation time is about 0.2 s, so the blocks are too.
fn block_errors(
    snaps: &[cg::Snapshot],
    g: &cg::Grid,
    o: &cg::CgOptions,
    nodes: &[usize],
) -> Option<(f64, f64, usize)> {
    let n = snaps.len();
    let k = n.min(8);
    if k < 3 {
        return None;
    }
    let (mut mus, mut cs) = (Vec::new(), Vec::new());
    for b in 0..k {
        let (mu, c) = fit_at_nodes(&snaps[b * n / k..(b + 1) * n / k], g, o, nodes)?;
        mus.push(mu);
        cs.push(c);
    }
    let se = |v: &[f64]| {
        use statrs::statistics::Statistics;
        v.std_dev() / (v.len() as f64).sqrt()
    };
    Some((se(&mus), se(&cs), k))
}

/// mu over runs' band fits, as the paper's one value for every volume:
/// (mean, SE, dof) with the SE the s.d. of the runs' mu over sqrt(n) (the
/// spread between volumes, larger than each fit's SE), or the one run's
/// own SE; `None` without a run.
pub fn mu_over_runs(bands: &[&BandResult]) -> Option<(f64, f64, usize)> {
    match bands {
        [] => None,
        [one] => Some((one.mu, one.se_mu, 1)),
        _ => {
            use statrs::statistics::Statistics;
            let mus: Vec<f64> = bands.iter().map(|b| b.mu).collect();
            let n = mus.len();
            Some((
                mus.iter().mean(),
                mus.iter().std_dev() / (n as f64).sqrt(),
                n - 1,
            ))
        }
    }
}

/// The fit of tau = mu P + c (OLS) to the fields of `snaps` at the band's
/// `nodes`: (mu, c), or `None` where the fields or the fit fail.
fn fit_at_nodes(
    snaps: &[cg::Snapshot],
    g: &cg::Grid,
    o: &cg::CgOptions,
    nodes: &[usize],
) -> Option<(f64, f64)> {
    let f = cg::coarse_grain(snaps, g, o).ok()?;
    let p: Vec<f64> = nodes.iter().map(|&i| f.pressure[i]).collect();
    let t: Vec<f64> = nodes.iter().map(|&i| f.shear_stress[i]).collect();
    let l = fit::ols_line(&p, &t).ok()?;
    Some((l.b, l.a))
}

/// The analysed run, and its coarse-grained fields (for the maps).
pub struct Analysed {
    /// Results.
    pub result: RunResult,
    /// Fields over the window's snapshots.
    pub fields: Option<cg::CgFields>,
    /// The band points (r, z), m.
    pub band_points: Vec<(f64, f64)>,
    /// The band points' grid nodes (ir, iz).
    pub band_nodes: Vec<(usize, usize)>,
}

/// Analyse one run directory.
pub fn analyse_run(dir: &Path, opts: &Options) -> Result<Analysed> {
    let sp = dir.join("summary.json");
    let text =
        std::fs::read_to_string(&sp).with_context(|| format!("cannot read {}", sp.display()))?;
    let s: ShearSummary = crate::json::from_str(&text)
        .with_context(|| format!("{}: not a run summary", sp.display()))?;
    let cell = s.cell.clone().with_context(|| {
        format!(
            "{}: no `cell` section (a summary written before the analysis existed: rerun it)",
            sp.display()
        )
    })?;
    let (t, x) = read_torque(dir)?;
    let st = steady::steady_state(
        &t,
        &x,
        steady::Truncation::default(),
        steady::PlateauRule::default(),
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", dir.join("timeseries.csv").display()))?;
    let mut st = st;
    if let Some(f) = opts.window_start_fraction {
        // A fixed window instead of MSER-5's.
        let t_end = t.last().copied().unwrap_or(0.0);
        let t0 = f * t_end;
        let xs: Vec<f64> = t
            .iter()
            .zip(&x)
            .filter(|(ti, _)| **ti >= t0)
            .map(|(_, xi)| *xi)
            .collect();
        if xs.len() < 2 {
            bail!(
                "{}: no samples after {t0} s",
                dir.join("timeseries.csv").display()
            );
        }
        let m = crate::stats::mean(&xs);
        let se = crate::stats::block_standard_error(&xs);
        let var = xs.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
        st.mean = m;
        st.se = se;
        st.start_time = t0;
        st.n_samples = xs.len();
        st.n_eff = if se > 0.0 {
            var / (se * se)
        } else {
            xs.len() as f64
        };
    }
    if opts.window_start_fraction.is_none() {
        // The one torque estimator of run summaries, the store and the
        // campaign: MSER-5's window, the larger of the block and the
        // autocorrelation standard errors.
        let est = crate::cell::shearcell::TorqueEstimate::of(&t, &x);
        if est.se.is_finite() {
            st.se = est.se;
            st.n_eff = if est.se > 0.0 {
                (st.std_dev / est.se).powi(2)
            } else {
                st.n_samples as f64
            };
        }
    }
    let torque = TorqueResult {
        mean_nm: st.mean,
        se_nm: st.se,
        window_start_s: st.start_time,
        window_end_s: st.end_time,
        samples: st.n_samples,
        n_eff: st.n_eff,
        warning: st.warning.clone(),
    };
    // Snapshots inside the steady window.
    let (mut snaps, mut snap_times) = (Vec::new(), Vec::new());
    // Snapshot numbers count from the start of the time axis, so a run
    // branched from another starts at the parent's next number.
    let mut numbers: Vec<usize> = std::fs::read_dir(dir.join("snapshots"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_prefix("particles_")?
                .strip_suffix(".csv")?
                .parse::<usize>()
                .ok()
        })
        .collect();
    numbers.sort_unstable();
    for k in numbers {
        let tk = k as f64 * cell.snapshot_interval_s;
        if tk + 1e-9 >= st.start_time {
            snaps.push(read_snapshot(dir, k, &cell, opts.wall_contacts)?);
            snap_times.push(tk);
        }
    }
    let (mut band_res, mut band_error, mut fields, mut band_points, mut band_nodes) =
        (None, None, None, Vec::new(), Vec::new());
    if snaps.is_empty() {
        band_error = Some(format!(
            "no snapshot in the steady window ({:.3} to {:.3} s)",
            st.start_time, st.end_time
        ));
    } else {
        let mut o = cg::CgOptions::for_diameter(cell.d_mean_m);
        o.width = opts.cg_width_d * cell.d_mean_m;
        o.shear_stress = opts.shear_stress;
        o.sector_images = (360.0 / cell.sector_deg).round().max(1.0) as usize;
        let g = grid(&cell);
        match cg::coarse_grain(&snaps, &g, &o) {
            Ok(mut f) => {
                if opts.contact_stress_only {
                    f.use_contact_stress_only();
                }
                let bo = band::BandOptions {
                    fraction: opts.band_fraction,
                    p_min: opts.p_min.unwrap_or(100.0 * cell.fill_height_m / 0.039)
                        * opts.p_min_factor,
                    r_range: Some([
                        cell.inner_radius_m + 2.0 * cell.d_mean_m,
                        cell.outer_radius_m - 2.0 * cell.d_mean_m,
                    ]),
                    // At most a third of the fill: a cell shallower than
                    // 6 d keeps rows for its band (the tiny test cell is
                    // 2.6 d deep).
                    z_min: (opts.bottom_gap_d > 0.0).then_some(
                        (opts.bottom_gap_d * cell.d_mean_m).min(cell.fill_height_m / 3.0),
                    ),
                };
                match band::shear_band_fit(&f, &bo) {
                    Ok(b) => {
                        let nodes: Vec<usize> =
                            b.points.iter().map(|p| g.index(p.ir, p.iz)).collect();
                        let blocks = block_errors(&snaps, &g, &o, &nodes);
                        let snapshot_fits = snaps
                            .iter()
                            .zip(&snap_times)
                            .filter_map(|(sn, &t_s)| {
                                fit_at_nodes(std::slice::from_ref(sn), &g, &o, &nodes)
                                    .map(|(mu, c_pa)| SnapshotFit { t_s, mu, c_pa })
                            })
                            .collect();
                        band_points = b.points.iter().map(|p| (p.r, p.z)).collect();
                        band_nodes = b.points.iter().map(|p| (p.ir, p.iz)).collect();
                        let (se_mu_t, se_c_t, k) = blocks.unwrap_or((f64::NAN, f64::NAN, 0));
                        band_res = Some(BandResult {
                            mu: b.mu,
                            se_mu: b.se_mu.max(if k > 0 { se_mu_t } else { 0.0 }),
                            c_pa: b.c,
                            se_c_pa: b.se_c.max(if k > 0 { se_c_t } else { 0.0 }),
                            se_c_fit_pa: b.se_c,
                            se_c_blocks_pa: se_c_t,
                            time_blocks: k,
                            p_avg_pa: b.p_avg,
                            points: b.n_points,
                            snapshots: snaps.len(),
                            snapshot_fits,
                        });
                    }
                    Err(e) => band_error = Some(format!("band fit: {e}")),
                }
                fields = Some(f);
            }
            Err(e) => band_error = Some(format!("coarse graining: {e}")),
        }
    }
    // The summary says which laws (session 9 on); older runs' laws are in
    // their directory's name.
    let name = dir.to_string_lossy();
    let laws = match s.laws.as_deref() {
        Some(l) => l,
        None if s.code == "yade" || name.contains("-yadelaws-") => "yade",
        None if s.code == "lammps" || name.contains("-lammpslaws-") => "lammps",
        None => "profile",
    };
    Ok(Analysed {
        result: RunResult {
            dir: dir.to_path_buf(),
            code: s.code.clone(),
            code_version: s.code_version.clone(),
            laws: laws.into(),
            case: s.case.clone(),
            volume_nl: s.volume_nl,
            rupture_distance_m: s.rupture_distance_m,
            contact_angle_deg: cell.contact_angle_deg,
            lever_m3: fit::macro_lever_m(
                cell.fill_height_m,
                cell.outer_radius_m,
                cell.inner_radius_m,
                cell.split_radius_m,
            ),
            simulated_s: s.simulated_s,
            wall_s: s.wall_s,
            torque,
            band: band_res,
            band_error,
            paper_cell: is_paper_cell(&cell, s.volume_nl > 0.0),
        },
        fields,
        band_points,
        band_nodes,
    })
}

/// The run directories under `roots`: each root that holds a
/// `summary.json`, and each of its sub-directories that does, sorted.
pub fn find_runs(roots: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for r in roots {
        if r.join("summary.json").exists() && r.join("timeseries.csv").exists() {
            out.push(r.clone());
            continue;
        }
        let mut sub: Vec<PathBuf> = std::fs::read_dir(r)
            .with_context(|| format!("cannot list {}", r.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("summary.json").exists() && p.join("timeseries.csv").exists())
            .collect();
        if sub.is_empty() {
            bail!(
                "{}: no run directories (folders with summary.json and timeseries.csv) here",
                r.display()
            );
        }
        sub.sort();
        out.extend(sub);
    }
    Ok(out)
}

fn line_fit(x: &[f64], y: &[f64], se: &[f64]) -> Result<Line, String> {
    let sigma: Vec<f64> = se.iter().map(|s| s.max(1e-300)).collect();
    fit::wls_line(x, y, &sigma, fit::SeScaling::Auto).map(|f| Line::of(&f))
}

/// Fit the paper's laws to the runs of each (code, laws, case).
pub fn fit_laws(runs: &[RunResult]) -> Vec<LawFit> {
    let mut groups: BTreeMap<(String, String, String), Vec<&RunResult>> = BTreeMap::new();
    for r in runs {
        groups
            .entry((r.code.clone(), r.laws.clone(), r.case.clone()))
            .or_default()
            .push(r);
    }
    let mut out = Vec::new();
    for ((code, laws, case), mut rs) in groups {
        rs.sort_by(|a, b| a.volume_nl.total_cmp(&b.volume_nl));
        let mut lf = LawFit {
            code,
            laws,
            case,
            volumes_nl: rs.iter().map(|r| r.volume_nl).collect(),
            c_vs_vb: None,
            c_vs_sc: None,
            t_vs_vb: None,
            t_vs_sc: None,
            b_ratio: None,
            a_ratio: None,
            c_prime: None,
            mu: None,
            lever_m3: rs.first().map(|r| r.lever_m3).unwrap_or(f64::NAN),
            t_macro: Vec::new(),
            notes: Vec::new(),
            paper_cell: rs.iter().all(|r| r.paper_cell),
        };
        let expected = fit::rupture_factor(
            rs.first()
                .map(|r| r.contact_angle_deg)
                .unwrap_or(0.0)
                .to_radians(),
        );
        let vb: Vec<f64> = rs.iter().map(|r| (r.volume_nl * 1e-12).cbrt()).collect();
        let sc: Vec<f64> = rs.iter().map(|r| r.rupture_distance_m).collect();
        let t: Vec<f64> = rs.iter().map(|r| r.torque.mean_nm).collect();
        let ts: Vec<f64> = rs.iter().map(|r| r.torque.se_nm).collect();
        match (line_fit(&vb, &t, &ts), line_fit(&sc, &t, &ts)) {
            (Ok(a), Ok(b)) => {
                lf.b_ratio = Some((a.slope / b.slope, expected));
                lf.t_vs_vb = Some(a);
                lf.t_vs_sc = Some(b);
            }
            (Err(e), _) | (_, Err(e)) => lf.notes.push(format!("torque laws: {e}")),
        }
        let with_band: Vec<&&RunResult> = rs.iter().filter(|r| r.band.is_some()).collect();
        let bx: Vec<f64> = with_band
            .iter()
            .map(|r| (r.volume_nl * 1e-12).cbrt())
            .collect();
        let bs: Vec<f64> = with_band.iter().map(|r| r.rupture_distance_m).collect();
        let c: Vec<f64> = with_band
            .iter()
            .map(|r| r.band.as_ref().unwrap().c_pa)
            .collect();
        let cs: Vec<f64> = with_band
            .iter()
            .map(|r| r.band.as_ref().unwrap().se_c_pa)
            .collect();
        match (line_fit(&bx, &c, &cs), line_fit(&bs, &c, &cs)) {
            (Ok(a), Ok(b)) => {
                lf.a_ratio = Some((a.slope / b.slope, expected));
                lf.c_vs_vb = Some(a);
                lf.c_vs_sc = Some(b);
            }
            (Err(e), _) | (_, Err(e)) => lf.notes.push(format!(
                "cohesion laws ({} runs with a band fit): {e}",
                with_band.len()
            )),
        }
        let bands: Vec<&BandResult> = with_band.iter().filter_map(|r| r.band.as_ref()).collect();
        lf.mu = mu_over_runs(&bands);
        // Eq. 12 over the runs with a band fit.
        let tr: Vec<fit::TorqueRun> = with_band
            .iter()
            .map(|r| {
                let b = r.band.as_ref().unwrap();
                fit::TorqueRun {
                    torque: r.torque.mean_nm,
                    torque_se: Some(r.torque.se_nm.max(1e-300)),
                    mu: b.mu,
                    p_avg: b.p_avg_pa,
                    c: b.c_pa,
                    lever_m3: lf.lever_m3,
                }
            })
            .collect();
        match fit::fit_c_prime(&tr, fit::SeScaling::Auto) {
            Ok(f) => {
                lf.c_prime = Some((f.fit.k, f.fit.se));
                lf.t_macro = with_band
                    .iter()
                    .zip(&f.predicted)
                    .map(|(r, p)| (r.volume_nl, *p))
                    .collect();
            }
            Err(e) => lf.notes.push(format!("eq. 12 (c'): {e}")),
        }
        out.push(lf);
    }
    out
}

/// Compare the torques of every pair of codes on the same case, volume and
/// laws (TOST on the relative difference, margin `margin`).
pub fn compare_codes(runs: &[RunResult], margin: f64) -> Vec<VerdictRow> {
    let mut out = Vec::new();
    for (k, a) in runs.iter().enumerate() {
        for b in &runs[k + 1..] {
            if a.case != b.case
                || a.volume_nl != b.volume_nl
                || a.laws != b.laws
                || a.code == b.code
            {
                continue;
            }
            let dof = |r: &RunResult| (r.torque.n_eff - 1.0).max(1.0);
            if let Ok(v) = verdict::compare_two(
                b.torque.mean_nm,
                b.torque.se_nm,
                dof(b),
                a.torque.mean_nm,
                a.torque.se_nm,
                dof(a),
                margin,
            ) {
                out.push(VerdictRow {
                    what: format!(
                        "T({} nl, {} laws): {} vs {}",
                        a.volume_nl, a.laws, b.code, a.code
                    ),
                    estimate: b.torque.mean_nm,
                    reference: a.torque.mean_nm,
                    ratio: v.rel_diff,
                    ci90: [v.ci90_low, v.ci90_high],
                    margin,
                    verdict: format!("{:?}", v.verdict),
                    grow_factor: v.grow_factor,
                });
            }
        }
    }
    out
}

/// Compare each fitted coefficient of the paper profile's runs with the
/// published value (TOST with the margins of `reference/paper.toml`).
pub fn compare_paper(laws: &[LawFit], paper: &crate::reference::PaperReference) -> Vec<VerdictRow> {
    let mut out = Vec::new();
    // By what the cell is, not by the case's name: a renamed copy of the
    // paper case is compared, another cell named `paper` is not.
    for lf in laws.iter().filter(|l| l.paper_cell) {
        type Estimate = Option<(f64, f64, usize)>;
        let n_band = lf.t_macro.len();
        let items: [(&str, Estimate); 8] = [
            ("mu", lf.mu),
            (
                "c_prime",
                lf.c_prime
                    .map(|(k, se)| (k, se, n_band.saturating_sub(1).max(1))),
            ),
            (
                "c0",
                lf.c_vs_vb
                    .as_ref()
                    .map(|l| (l.intercept, l.se_intercept, l.dof)),
            ),
            (
                "a",
                lf.c_vs_vb.as_ref().map(|l| (l.slope, l.se_slope, l.dof)),
            ),
            (
                "a_prime",
                lf.c_vs_sc.as_ref().map(|l| (l.slope, l.se_slope, l.dof)),
            ),
            (
                "T0",
                lf.t_vs_vb
                    .as_ref()
                    .map(|l| (l.intercept, l.se_intercept, l.dof)),
            ),
            (
                "b",
                lf.t_vs_vb.as_ref().map(|l| (l.slope, l.se_slope, l.dof)),
            ),
            (
                "b_prime",
                lf.t_vs_sc.as_ref().map(|l| (l.slope, l.se_slope, l.dof)),
            ),
        ];
        for (name, est) in items {
            let (Some((e, se, dof)), Ok(p)) = (est, paper.coefficient(name)) else {
                continue;
            };
            let m = paper.margins.get(name).map(|m| m.relative).unwrap_or(0.25);
            if let Ok(v) = verdict::compare_to_published(e, se, dof as f64, p.value, m) {
                out.push(VerdictRow {
                    what: format!("{name} ({} {} laws) vs paper", lf.code, lf.laws),
                    estimate: e,
                    reference: p.value,
                    ratio: v.ratio,
                    ci90: [v.ci90_low, v.ci90_high],
                    margin: m,
                    verdict: format!("{:?}", v.verdict),
                    grow_factor: v.grow_factor,
                });
            }
        }
    }
    out
}

/// Analyse every run under `roots` and fit and compare them.
pub fn build(roots: &[PathBuf], opts: &Options) -> Result<(Report, Vec<Analysed>)> {
    let dirs = find_runs(roots)?;
    let mut analysed = Vec::new();
    let mut notes = Vec::new();
    for d in &dirs {
        eprintln!("analysing {} ...", d.display());
        // A run that cannot be analysed is left out with the reason (the
        // gate then misses its values and says so), not the whole report.
        let a = match analyse_run(d, opts) {
            Ok(a) => a,
            Err(e) => {
                eprintln!("not analysed: {e:#}");
                notes.push(format!("{}: not analysed: {e:#}", d.display()));
                continue;
            }
        };
        if let Some(e) = &a.result.band_error {
            notes.push(format!("{}: no band fit: {e}", d.display()));
        }
        analysed.push(a);
    }
    if analysed.is_empty() {
        bail!("no run could be analysed: {}", notes.join("; "));
    }
    analysed.sort_by(|a, b| {
        (&a.result.case, &a.result.code, &a.result.laws)
            .cmp(&(&b.result.case, &b.result.code, &b.result.laws))
            .then(a.result.volume_nl.total_cmp(&b.result.volume_nl))
    });
    let runs: Vec<RunResult> = analysed.iter().map(|a| a.result.clone()).collect();
    let laws = fit_laws(&runs);
    let paper = crate::reference::paper()?;
    let margin = paper.margins.get("T0").map(|m| m.relative).unwrap_or(0.15);
    let report = Report {
        wetcell_version: env!("CARGO_PKG_VERSION").into(),
        commit: git_commit(),
        machine: machine(),
        options: opts.clone(),
        code_comparisons: compare_codes(&runs, margin),
        paper_comparisons: compare_paper(&laws, &paper),
        laws,
        runs,
        notes,
        sensitivity: Vec::new(),
    };
    Ok((report, analysed))
}

/// The commit the binary was built from (recorded by `build.rs`).
fn git_commit() -> Option<String> {
    Some(crate::COMMIT.to_string()).filter(|c| c != "unknown")
}

/// Host name, cores and architecture of this machine.
pub fn machine() -> String {
    let host = crate::host::hostname();
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{host}, {cores} cores, {}", std::env::consts::ARCH)
}

trait Legend {
    fn with_legend(self, l: figures::LegendPosition) -> Self;
}

impl Legend for figures::XyFigure {
    fn with_legend(mut self, l: figures::LegendPosition) -> Self {
        self.legend = l;
        self
    }
}

fn xy(title: &str, x: &str, y: &str, series: Vec<figures::Series>) -> figures::XyFigure {
    figures::XyFigure {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        series,
        ..Default::default()
    }
}

/// Fig. 4a (torque) or 2a (cohesion) of pooled replicas
/// ([`crate::analysis::pool`], its quantity): every steady sample per
/// packing with the pool's line (intercept + slope V_b^(1/3)) and the
/// paper's (`paper_t0`, `paper_b` in the quantity's units), and, where
/// packings have paired differences, the torque increase over the dry
/// continuation at the same times against b V_b^(1/3) and the paper's.
/// (file name, SVG) each.
pub fn pool_figures(
    p: &crate::analysis::pool::Pool,
    paper_t0: f64,
    paper_b: f64,
) -> Result<Vec<(String, String)>> {
    let x_of = |v: f64| (v * 1e-12f64).cbrt() * 1e3;
    let xmax = p
        .samples
        .iter()
        .filter(|s| s.steady)
        .map(|s| x_of(s.volume_nl))
        .fold(0.0f64, f64::max)
        .max(1e-3);
    let short = |k: &str| k.chars().take(8).collect::<String>();
    let label = |packing: &str| {
        let reps: Vec<&str> = p
            .samples
            .iter()
            .filter(|s| s.packing_key() == packing)
            .map(|s| s.replica.as_str())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        format!("{} ({})", reps.join(", "), short(packing))
    };
    let line = |a: f64, b: f64| [(0.0, a), (xmax, a + b * xmax * 1e-3)];
    let q = &p.quantity;
    let (y, u, su) = (&q.symbol, &q.unit, &q.slope_unit);
    let [n0, n1, _] = &q.coefficients;
    // The verdicts' slope (the packings' random-effects mean where there
    // are two or more).
    let (b, se_b) = (p.coefficients[1].estimate, p.coefficients[1].se);
    let mut series = vec![
        figures::Series::dashed_line(
            format!("paper: {paper_t0} {u} + {paper_b} {su} V_b^(1/3)"),
            0,
            &line(paper_t0, paper_b),
        ),
        figures::Series::line(
            format!(
                "pooled: {n0} {} {u}, {n1} {} +- {} {su}",
                sig4(p.coefficients[0].estimate),
                sig4(b),
                sig4(se_b)
            ),
            1,
            &line(p.coefficients[0].estimate, b),
        ),
    ];
    for (k, i) in p.packings.intercepts.iter().enumerate() {
        let pts: Vec<figures::Point> = p
            .samples
            .iter()
            .filter(|s| s.steady && s.se > 0.0 && s.packing_key() == i.packing)
            .map(|s| {
                let bar = (!p.quantity.se_from_residuals).then_some(s.se);
                (x_of(s.volume_nl), s.value, bar)
            })
            .collect();
        series.push(figures::Series::points(label(&i.packing), k + 2, pts));
    }
    // Fig. 2a is the cohesion's, 4a the torque's.
    let (fig, number, what) = match y.as_str() {
        "c" => ("fig2a", "2a", "band cohesion c"),
        "c*" => (
            "fig2a_common_mu",
            "2a",
            "band cohesion c* (one mu for every run)",
        ),
        _ => ("fig4a", "4a", "steady torque T"),
    };
    let mut out = vec![(
        format!("{fig}_pool.svg"),
        figures::xy_figure(&xy(
            &format!("Fig. {number}, pooled: {what} against V_b^(1/3)"),
            "V_b^(1/3) (mm)",
            &format!("{y} ({u})"),
            series,
        ))?,
    )];
    if !p.paired.is_empty() {
        let mut series = vec![
            figures::Series::dashed_line(
                format!("paper: {n1} = {paper_b} {su}"),
                0,
                &line(0.0, paper_b),
            ),
            figures::Series::line(
                format!("pooled: {n1} = {} +- {} {su}", sig4(b), sig4(se_b)),
                1,
                &line(0.0, b),
            ),
        ];
        for (k, q) in p.paired.iter().enumerate() {
            let pts: Vec<figures::Point> = q
                .diffs
                .iter()
                .map(|d| (x_of(d.volume_nl), d.diff, Some(d.se)))
                .collect();
            series.push(figures::Series::points(
                format!(
                    "{} ({}): {n1} = {} +- {} {su}",
                    q.replica,
                    short(&q.packing),
                    sig4(q.slope),
                    sig4(q.se_slope)
                ),
                k + 2,
                pts,
            ));
        }
        out.push((
            format!("{fig}_pool_paired.svg"),
            figures::xy_figure(&xy(
                &format!(
                    "{} increase over the dry continuation at the same times (+- SE)",
                    if y == "c" { "Cohesion" } else { "Torque" }
                ),
                "V_b^(1/3) (mm)",
                &format!("{y} - {y}_dry ({u})"),
                series,
            ))?,
        ));
    }
    // Each packing's slope against each covariate of the meta-regression
    // (`analysis/moderators.rs`), with its fitted line, the pool's mean and
    // the paper's.
    for m in &p.moderators {
        let (lo, hi) = m.range();
        let flat = |v: f64| [(lo, v), (hi, v)];
        let series = vec![
            figures::Series::dashed_line(
                format!("paper: {n1} = {paper_b} {su}"),
                0,
                &flat(paper_b),
            ),
            figures::Series::line(
                format!("pooled: {n1} = {} +- {} {su}", sig4(b), sig4(se_b)),
                1,
                &flat(b),
            ),
            figures::Series::line(
                format!(
                    "meta-regression: {} +- {} {su} per {}, p = {:.3}",
                    sig4(m.slope),
                    sig4(m.se),
                    m.unit,
                    m.p
                ),
                2,
                &[
                    (lo, m.intercept + m.slope * lo),
                    (hi, m.intercept + m.slope * hi),
                ],
            ),
            figures::Series::points(
                format!("each packing's {n1} (+- SE)"),
                3,
                m.points.iter().map(|q| (q.x, q.y, Some(q.se))).collect(),
            ),
        ];
        out.push((
            format!("{fig}_pool_{n1}_vs_{}.svg", m.key),
            figures::xy_figure(&xy(
                &format!("Each packing's {n1} against the {}", m.covariate),
                &format!("{} ({})", m.covariate, m.unit),
                &format!("{n1} ({su})"),
                series,
            ))?,
        ));
    }
    // Each packing's slope in pool order, with where one packing of ours
    // falls and our mean's interval: the paper's value as one packing's
    // (`analysis/one_packing.rs`).
    if let Some(o) = p.one_packing.iter().find(|o| o.name == *n1) {
        let c = &p.coefficients[1].comparison;
        let k = p.slope.packings.len();
        let ext = Some((0.5, k as f64 + 0.5));
        let flat = |v: f64| [(0.5, v), (k as f64 + 0.5, v)];
        let (lo, hi) = o.prediction90;
        let series = vec![
            figures::Series::band(
                format!(
                    "one packing of ours, 90 %: {} to {} {su}",
                    sig4(lo),
                    sig4(hi)
                ),
                3,
                lo,
                hi,
                ext,
            ),
            figures::Series::band(
                format!(
                    "our mean's 90 % CI: {} to {} {su}",
                    sig4(c.ci90_low * c.published),
                    sig4(c.ci90_high * c.published)
                ),
                1,
                c.ci90_low * c.published,
                c.ci90_high * c.published,
                ext,
            ),
            figures::Series::dashed_line(
                format!(
                    "paper (one packing): {n1} = {paper_b} {su}, p = {:.2}",
                    o.p_value
                ),
                0,
                &flat(paper_b),
            ),
            figures::Series::line(
                format!(
                    "our mean over packings: {} +- {} {su}, tau {} {su}",
                    sig4(b),
                    sig4(se_b),
                    sig4(o.tau)
                ),
                1,
                &flat(b),
            ),
            figures::Series::points(
                format!("each packing's {n1} (+- SE)"),
                2,
                p.slope
                    .packings
                    .iter()
                    .enumerate()
                    .map(|(i, q)| ((i + 1) as f64, q.slope, Some(q.se)))
                    .collect(),
            ),
        ];
        out.push((
            format!("{fig}_pool_{n1}_one_packing.svg"),
            figures::xy_figure(&xy(
                &format!("Each packing's {n1}, where one packing of ours falls, and the paper's"),
                "packing (pool order)",
                &format!("{n1} ({su})"),
                series,
            ))?,
        ));
    }
    Ok(out)
}

/// One run's point of eq. 12, T = c' M (mu P_avg + c), in a pool.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eq12Run {
    /// Rupture distance S_c of its bridges (eq. 4), m.
    pub rupture_distance_m: f64,
    /// Its torque, band fit and cell as the eq. 12 fit takes them.
    pub run: fit::TorqueRun,
}

/// Fig. 5 of pooled runs: each run's torque T (eq. 8) and T_macro = c' M
/// (mu P_avg + c) (eq. 12) with the pooled fit `f` of `runs` and with the
/// paper's c', against S_c, and the paper's T = T0 + b' S_c. (file name,
/// SVG).
pub fn pool_fig5(
    runs: &[Eq12Run],
    f: &fit::CPrimeFit,
    paper_c_prime: f64,
    paper_t0: f64,
    paper_b_prime: f64,
) -> Result<(String, String)> {
    let sc_max = runs
        .iter()
        .map(|r| r.rupture_distance_m)
        .fold(0.0f64, f64::max)
        .max(1e-6);
    let c_prime = f.fit.k;
    let pts = |g: &dyn Fn(&Eq12Run, f64) -> figures::Point| {
        runs.iter().zip(&f.x).map(|(r, x)| g(r, *x)).collect()
    };
    let series = vec![
        figures::Series::dashed_line(
            format!("paper: T = {paper_t0} N m + {paper_b_prime} N S_c"),
            0,
            &[
                (0.0, paper_t0),
                (sc_max * 1e3, paper_t0 + paper_b_prime * sc_max),
            ],
        ),
        figures::Series::points(
            "T (eq. 8), each run (+- SE)",
            1,
            pts(&|r, _| (r.rupture_distance_m * 1e3, r.run.torque, r.run.torque_se)),
        ),
        figures::Series::points(
            format!("T_macro (eq. 12), pooled c' = {}", sig4(c_prime)),
            2,
            pts(&|r, x| (r.rupture_distance_m * 1e3, c_prime * x, None)),
        ),
        figures::Series::points(
            format!("T_macro (eq. 12), the paper's c' = {paper_c_prime}"),
            3,
            pts(&|r, x| (r.rupture_distance_m * 1e3, paper_c_prime * x, None)),
        ),
    ];
    Ok((
        "fig5_pool.svg".into(),
        figures::xy_figure(&xy(
            "Fig. 5, pooled: torque T (eq. 8) and T_macro = c' M (mu P_avg + c) (eq. 12) against S_c",
            "S_c (mm)",
            "T (N m)",
            series,
        ))?,
    ))
}

/// The paper's figures redrawn with every code's points: (file name, SVG).
pub fn law_figures(report: &Report) -> Result<Vec<(String, String)>> {
    let paper = crate::reference::paper()?;
    let p = |n: &str| paper.coefficient(n).map(|c| c.value).unwrap_or(f64::NAN);
    let mut out = Vec::new();
    // Fig. 1: the bridge force laws against the gap (20 nl, r = 1.1 mm).
    {
        let (gamma, theta, v, r) = (0.020, 20f64.to_radians(), 20e-12, 1.1e-3);
        let w = wetcell_engine::WillettLaw {
            surface_tension: gamma,
            contact_angle: theta,
            volume: v,
            radius: wetcell_engine::BridgeRadius::Harmonic,
        };
        let e = wetcell_engine::EasoLaw {
            surface_tension: gamma,
            contact_angle: theta,
            volume: v,
        };
        let yl = wetcell_engine::WillettYadeLaw {
            surface_tension: gamma,
            contact_angle: theta,
            volume: v,
            min_radius: r,
        };
        let s_max = 1.1 * yl.rupture_gap(r);
        let gaps: Vec<f64> = (0..=200)
            .map(|k| -0.2 * s_max + 1.2 * s_max * k as f64 / 200.0)
            .collect();
        let curve = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
            gaps.iter().map(|&s| (s * 1e3, f(s) * 1e6)).collect()
        };
        out.push((
            "fig1_bridge_force.svg".into(),
            figures::xy_figure(
                &xy(
                    "Fig. 1: liquid bridge force, 20 nl, r = 1.1 mm (overlap < 0, gap > 0)",
                    "gap s (mm)",
                    "bridge force (uN)",
                    vec![
                        figures::Series::line(
                            "paper eq. 2 (Willett; f0 in contact)",
                            0,
                            &curve(&|s| w.force(r, s)),
                        ),
                        figures::Series::dashed_line(
                            "LIGGGHTS easo (native and LIGGGHTS)",
                            1,
                            &curve(&|s| e.force(r, r, s)),
                        ),
                        figures::Series::dashed_line(
                            "YADE Willett_analytic (native and YADE)",
                            2,
                            &curve(&|s| yl.force(r, s)),
                        ),
                    ],
                )
                .with_legend(figures::LegendPosition::UpperRight),
            )?,
        ));
    }
    // Figs. 2 and 4 (and 5): every code's points with error bars, the paper's lines.
    let mut by_code: BTreeMap<String, Vec<&RunResult>> = BTreeMap::new();
    for r in &report.runs {
        by_code
            .entry(format!("{} ({} laws, {})", r.code, r.laws, r.case))
            .or_default()
            .push(r);
    }
    let theta_factor = 1.0 + 0.5 * 20f64.to_radians();
    let xmax_vb = report
        .runs
        .iter()
        .map(|r| (r.volume_nl * 1e-12).cbrt())
        .fold(6e-4, f64::max);
    let panels: [(&str, &str, bool, bool); 4] = [
        (
            "fig2a_c_vs_vb.svg",
            "Fig. 2a: bulk cohesion c against V_b^(1/3)",
            false,
            false,
        ),
        (
            "fig2b_c_vs_sc.svg",
            "Fig. 2b: bulk cohesion c against S_c",
            true,
            false,
        ),
        (
            "fig4a_t_vs_vb.svg",
            "Fig. 4a: torque T against V_b^(1/3)",
            false,
            true,
        ),
        (
            "fig4b_t_vs_sc.svg",
            "Fig. 4b: torque T against S_c",
            true,
            true,
        ),
    ];
    for (file, title, vs_sc, torque) in panels {
        let mut series = Vec::new();
        let (i0, s) = match (torque, vs_sc) {
            (false, false) => (p("c0"), p("a")),
            (false, true) => (p("c0"), p("a_prime")),
            (true, false) => (p("T0"), p("b")),
            (true, true) => (p("T0"), p("b_prime")),
        };
        let xmax = if vs_sc {
            xmax_vb * theta_factor
        } else {
            xmax_vb
        };
        // The paper's torque line belongs to its cell (T scales with the
        // lever M of eq. 12): drawn only when a run is in that cell, so that
        // another cell's torques get their own axis. Cohesion is a property
        // of the material: its line is always drawn.
        let title = if torque && !report.runs.iter().any(|r| r.paper_cell) {
            format!("{title} (no run in the paper's cell: its line left out)")
        } else {
            series.push(figures::Series::dashed_line(
                "paper fit (paper's cell)",
                0,
                &[(0.0, i0), (xmax * 1e3, i0 + s * xmax)],
            ));
            title.to_string()
        };
        for (k, (name, rs)) in by_code.iter().enumerate() {
            let pts: Vec<figures::Point> = rs
                .iter()
                .filter_map(|r| {
                    let x = if vs_sc {
                        r.rupture_distance_m
                    } else {
                        (r.volume_nl * 1e-12).cbrt()
                    } * 1e3;
                    if torque {
                        Some((x, r.torque.mean_nm, Some(r.torque.se_nm)))
                    } else {
                        r.band.as_ref().map(|b| (x, b.c_pa, Some(b.se_c_pa)))
                    }
                })
                .collect();
            series.push(figures::Series::points(name.clone(), k + 1, pts));
        }
        let xl = if vs_sc { "S_c (mm)" } else { "V_b^(1/3) (mm)" };
        let yl = if torque { "T (N m)" } else { "c (Pa)" };
        out.push((
            file.into(),
            figures::xy_figure(&xy(&title, xl, yl, series))?,
        ));
    }
    // Fig. 5: T and T_macro = c' M (mu P_avg + c) (eq. 12) against S_c.
    let mut series = Vec::new();
    for (k, (name, rs)) in by_code.iter().enumerate() {
        let t: Vec<figures::Point> = rs
            .iter()
            .map(|r| {
                (
                    r.rupture_distance_m * 1e3,
                    r.torque.mean_nm,
                    Some(r.torque.se_nm),
                )
            })
            .collect();
        series.push(figures::Series::points(format!("T, {name}"), k + 1, t));
    }
    for (k, l) in report.laws.iter().enumerate() {
        let sc_of = |v: f64| {
            report
                .runs
                .iter()
                .find(|r| {
                    r.code == l.code && r.laws == l.laws && r.case == l.case && r.volume_nl == v
                })
                .map(|r| r.rupture_distance_m * 1e3)
                .unwrap_or(f64::NAN)
        };
        let pts: Vec<figures::Point> = l
            .t_macro
            .iter()
            .map(|&(v, t)| (sc_of(v), t, None))
            .collect();
        if !pts.is_empty() {
            series.push(figures::Series::points(
                format!("T_macro (eq. 12), {} ({} laws, {})", l.code, l.laws, l.case),
                k + 4,
                pts,
            ));
        }
    }
    series.push(figures::Series::dashed_line(
        "paper T = T0 + b' S_c",
        0,
        &[
            (0.0, p("T0")),
            (
                xmax_vb * theta_factor * 1e3,
                p("T0") + p("b_prime") * xmax_vb * theta_factor,
            ),
        ],
    ));
    out.push((
        "fig5_t_and_tmacro.svg".into(),
        figures::xy_figure(&xy(
            "Fig. 5: torque T (eq. 8) and T_macro = c' M (mu P_avg + c) (eq. 12) against S_c",
            "S_c (mm)",
            "T (N m)",
            series,
        ))?,
    ));
    Ok(out)
}

/// The (r, z) maps of one analysed run: strain rate and pressure, with the
/// band points marked.
pub fn maps(a: &Analysed, name: &str) -> Result<Vec<(String, String)>> {
    let Some(f) = &a.fields else {
        return Ok(Vec::new());
    };
    let g = &f.grid;
    let edges = |lo: f64, d: f64, n: usize| -> Vec<f64> {
        (0..=n).map(|k| lo - 0.5 * d + k as f64 * d).collect()
    };
    let (re, ze) = (edges(g.r_min, g.dr(), g.nr), edges(g.z_min, g.dz(), g.nz));
    let field = |v: &[f64]| -> Vec<Vec<f64>> {
        (0..g.nz)
            .map(|iz| (0..g.nr).map(|ir| v[g.index(ir, iz)]).collect())
            .collect()
    };
    let dense: Vec<bool> = f.packing_fraction.iter().map(|&p| p > 0.3).collect();
    let masked = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&dense)
            .map(|(&x, &d)| if d && x.is_finite() { x } else { f64::NAN })
            .collect()
    };
    let overlay = vec![figures::Overlay {
        name: "shear band (80 % of the row maximum)".into(),
        points: a.band_points.clone(),
    }];
    let sr = masked(&f.strain_rate);
    let pr = masked(&f.pressure);
    let mut out = Vec::new();
    for (file, title, label, unit, v, log) in [
        (
            format!("map_strain_rate_{name}.svg"),
            format!("strain rate, {name}"),
            "strain rate",
            "1/s",
            sr,
            true,
        ),
        (
            format!("map_pressure_{name}.svg"),
            format!("pressure P, {name}"),
            "P",
            "Pa",
            pr,
            false,
        ),
    ] {
        let positive = v.iter().any(|x| x.is_finite() && *x > 0.0);
        let m = figures::RzMap {
            title,
            r_edges: re.clone(),
            z_edges: ze.clone(),
            values: field(&v),
            colour_label: label.into(),
            colour_unit: unit.into(),
            log_colour: log && positive,
            overlays: overlay.clone(),
            ..Default::default()
        };
        out.push((file, figures::rz_map(&m)?));
    }
    Ok(out)
}

fn fmt(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4e}")
    } else {
        "-".into()
    }
}

fn line_md(l: &Option<Line>) -> String {
    match l {
        Some(l) => format!(
            "{} +- {} | {} +- {} | [{}, {}] | {:.2}",
            fmt(l.intercept),
            fmt(l.se_intercept),
            fmt(l.slope),
            fmt(l.se_slope),
            fmt(l.ci90_slope[0]),
            fmt(l.ci90_slope[1]),
            l.chi2_per_dof
        ),
        None => "- | - | - | -".into(),
    }
}

/// The report as Markdown (figures linked from `figures/`).
pub fn markdown(r: &Report, figure_files: &[String]) -> String {
    let mut s = String::new();
    s.push_str("# wetcell report\n\n");
    s.push_str(&format!(
        "wetcell {} (commit {}), {}.\n\n",
        r.wetcell_version,
        r.commit.as_deref().unwrap_or("unknown"),
        r.machine
    ));
    s.push_str("## Runs\n\n| code | laws | case | V_b (nl) | S_c (m) | T (N m) | s.e. (N m) | window (s) | mu | c (Pa) | simulated (s) | wall (s) | version |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for x in &r.runs {
        let (mu, c) = match &x.band {
            Some(b) => (
                format!("{:.3} +- {:.3}", b.mu, b.se_mu),
                format!("{:.3} +- {:.3}", b.c_pa, b.se_c_pa),
            ),
            None => ("-".into(), "-".into()),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.3}-{:.3} | {mu} | {c} | {:.3} | {:.1} | {} |\n",
            x.code,
            x.laws,
            x.case,
            x.volume_nl,
            fmt(x.rupture_distance_m),
            fmt(x.torque.mean_nm),
            fmt(x.torque.se_nm),
            x.torque.window_start_s,
            x.torque.window_end_s,
            x.simulated_s,
            x.wall_s,
            x.code_version
        ));
    }
    s.push_str("\nTorque: full-cell torque of the walls on the material (eq. 8), mean over the steady window (MSER-5, White 1997) with the block-averaged standard error (Flyvbjerg and Petersen 1989). c and mu: fit of tau = mu P + c over the shear band (strain rate above 80 % of its row maximum, P >= 100 Pa scaled by the fill height / 39 mm) of the coarse-grained fields (Gaussian kernel, width 0.5 d) averaged over the window's snapshots, leaving out the nodes within 2 d of the side walls and of the bottom (at most H / 3; their wall particles raise tau/P and pull the straight line's intercept negative); their errors are the larger of the fit residuals' and the spread of the fits over up to 8 time blocks of the snapshots at the same nodes. Each run's fields are in `fields/` as CSV.\n\n");
    s.push_str("## Laws (weighted least squares; 90 % CI from Student t)\n\n| code | laws | case | law | intercept | slope | slope 90 % CI | chi2/dof |\n|---|---|---|---|---|---|---|---|\n");
    for l in &r.laws {
        for (name, fit) in [
            ("c = c0 + a V_b^(1/3) (eq. 6)", &l.c_vs_vb),
            ("c = c0 + a' S_c (eq. 7)", &l.c_vs_sc),
            ("T = T0 + b V_b^(1/3) (eq. 9)", &l.t_vs_vb),
            ("T = T0 + b' S_c (eq. 10)", &l.t_vs_sc),
        ] {
            s.push_str(&format!(
                "| {} | {} | {} | {name} | {} |\n",
                l.code,
                l.laws,
                l.case,
                line_md(fit)
            ));
        }
        if let Some((r, e)) = l.b_ratio {
            s.push_str(&format!(
                "| {} | {} | {} | b/b' (must be 1 + theta/2 = {e:.4}) | - | {r:.4} | - | - |\n",
                l.code, l.laws, l.case
            ));
        }
        if let Some((r, e)) = l.a_ratio {
            s.push_str(&format!(
                "| {} | {} | {} | a/a' (must be 1 + theta/2 = {e:.4}) | - | {r:.4} | - | - |\n",
                l.code, l.laws, l.case
            ));
        }
        if let Some((c, se)) = l.c_prime {
            s.push_str(&format!(
                "| {} | {} | {} | eq. 12: T = c' M (mu P_avg + c), M = {:.4e} m^3 | - | c' = {c:.4} +- {se:.4} | - | - |\n",
                l.code, l.laws, l.case, l.lever_m3
            ));
        }
        for n in &l.notes {
            s.push_str(&format!("\n- {} {}: {n}\n", l.code, l.case));
        }
    }
    for (title, rows, none) in [
        (
            "Codes against each other (TOST on the relative torque difference)",
            &r.code_comparisons,
            "none (no pair of codes ran the same case, volume and laws)",
        ),
        (
            "Against the paper (TOST on the ratio; runs in the paper's cell only)",
            &r.paper_comparisons,
            "none (no law fit of runs in the paper's cell: R_i, R_o, R_s and the contact angle of reference/paper.toml)",
        ),
    ] {
        s.push_str(&format!("\n## {title}\n\n"));
        if rows.is_empty() {
            s.push_str(none);
            s.push('\n');
            continue;
        }
        s.push_str("| what | estimate | reference | ratio / rel. diff. | 90 % CI | margin | verdict | grow by |\n|---|---|---|---|---|---|---|---|\n");
        for v in rows.iter() {
            s.push_str(&format!(
                "| {} | {} | {} | {:.4} | [{:.4}, {:.4}] | {} | {} | {} |\n",
                v.what,
                fmt(v.estimate),
                fmt(v.reference),
                v.ratio,
                v.ci90[0],
                v.ci90[1],
                v.margin,
                v.verdict,
                v.grow_factor
                    .map(|g| format!("{g:.1}"))
                    .unwrap_or_else(|| "-".into())
            ));
        }
    }
    if !r.sensitivity.is_empty() {
        s.push_str("\n## Sensitivity to the analysis choices\n\nEach row changes one choice of the analysis and fits the laws again (eqs. 6 and 9; +- one standard error). Case parameters (radius convention, k_t, mu_p) are compared by running cases that differ in them: each case has its own rows in the law table.\n\n| variant | code | laws | case | c0 (Pa) | a (Pa/m) | T0 (N m) | b (N) | mean mu |\n|---|---|---|---|---|---|---|---|---|\n");
        for x in &r.sensitivity {
            let pair = |v: &Option<[f64; 4]>, k: usize| match v {
                Some(a) => format!("{:.4e} +- {:.1e}", a[2 * k], a[2 * k + 1]),
                None => "-".into(),
            };
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {:.4} |\n",
                x.variant,
                x.code,
                x.laws,
                x.case,
                pair(&x.c0_a, 0),
                pair(&x.c0_a, 1),
                pair(&x.t0_b, 0),
                pair(&x.t0_b, 1),
                x.mu_mean
            ));
        }
    }
    if !r.notes.is_empty() {
        s.push_str("\n## Notes\n\n");
        for n in &r.notes {
            s.push_str(&format!("- {n}\n"));
        }
    }
    s.push_str("\n## Figures\n\n");
    for f in figure_files {
        s.push_str(&format!("![{f}](figures/{f})\n\n"));
    }
    s
}

/// HTML text and attribute values: `& < > " '` escaped.
fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// Files a run directory holds (any of them marks one).
const RUN_FILES: [&str; 3] = ["run.json", "timeseries.csv", "checkpoint.bin"];

/// A report never goes into a run directory (or below one).
pub fn refuse_run_dir(out: &Path) -> Result<()> {
    let abs = std::path::absolute(out).unwrap_or_else(|_| out.to_path_buf());
    for d in abs.ancestors() {
        if let Some(f) = RUN_FILES.iter().find(|f| d.join(f).is_file()) {
            bail!(
                "report --out {}: {} holds a run ({f}); a report is never written into a run directory: choose another --out",
                out.display(),
                d.display()
            );
        }
    }
    Ok(())
}

/// What a report directory holds.
const REPORT_FILES: [&str; 4] = ["index.html", "report.md", "summary.json", "figures"];

/// `wetcell report --out`: a new or empty directory, or an earlier report
/// (which is replaced); a directory holding anything else is refused.
pub fn check_out_dir(out: &Path) -> Result<()> {
    refuse_run_dir(out)?;
    if let Ok(rd) = std::fs::read_dir(out) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if !REPORT_FILES.contains(&name.as_str()) {
                bail!(
                    "report --out {}: the directory holds `{name}`, which is not part of a report: choose a new directory (an earlier report there would be replaced, anything else is never overwritten)",
                    out.display()
                );
            }
        }
    }
    Ok(())
}

/// Write `summary.json`, `report.md`, `index.html` (self-contained: the
/// figures inline) and `figures/*.svg` into `out`.
pub fn write(out: &Path, report: &Report, analysed: &[Analysed]) -> Result<()> {
    write_with(out, report, analysed, &[])
}

/// [`write()`], with extra figures (name, SVG) after the report's own: the
/// nightly trend figures.
pub fn write_with(
    out: &Path,
    report: &Report,
    analysed: &[Analysed],
    extra: &[(String, String)],
) -> Result<()> {
    refuse_run_dir(out)?;
    let fd = out.join("figures");
    std::fs::create_dir_all(&fd).with_context(|| format!("cannot create {}", fd.display()))?;
    let mut figs = law_figures(report)?;
    figs.extend_from_slice(extra);
    for (k, a) in analysed.iter().enumerate() {
        let name = format!(
            "{}-{}-{}nl-{k}",
            a.result.code, a.result.laws, a.result.volume_nl
        );
        figs.extend(maps(a, &name)?);
    }
    // The coarse-grained fields of each run, for replotting.
    let cd = out.join("fields");
    for (k, a) in analysed.iter().enumerate() {
        if let Some(f) = &a.fields {
            std::fs::create_dir_all(&cd)
                .with_context(|| format!("cannot create {}", cd.display()))?;
            let name = format!(
                "{}-{}-{}nl-{k}.csv",
                a.result.code, a.result.laws, a.result.volume_nl
            );
            fields::write(&cd.join(name), f, &a.band_nodes)?;
        }
    }
    let mut names = Vec::new();
    for (name, svg) in &figs {
        crate::files::output::write_atomic(&fd.join(name), svg.as_bytes())?;
        names.push(name.clone());
    }
    let md = markdown(report, &names);
    crate::files::output::write_atomic(&out.join("report.md"), md.as_bytes())?;
    crate::files::output::write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(report)?.as_bytes(),
    )?;
    let mut html = String::from("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>wetcell report</title><style>body{font-family:sans-serif;max-width:1200px;margin:auto} table{border-collapse:collapse;font-size:13px} td,th{border:1px solid #aaa;padding:2px 5px} .fig{margin:1em 0}</style></head><body>\n");
    // The Markdown tables as HTML, minimal: one <pre> per section would lose
    // the tables, so convert the table lines.
    let mut in_table = false;
    for line in md.lines() {
        if line.starts_with("![") {
            continue;
        }
        if line.starts_with('|') {
            if line.starts_with("|---") {
                continue;
            }
            if !in_table {
                html.push_str("<table>\n");
                in_table = true;
            }
            let cells: Vec<&str> = line.trim_matches('|').split('|').collect();
            html.push_str("<tr>");
            for c in cells {
                html.push_str(&format!("<td>{}</td>", html_escape(c.trim())));
            }
            html.push_str("</tr>\n");
            continue;
        }
        if in_table {
            html.push_str("</table>\n");
            in_table = false;
        }
        if let Some(h) = line.strip_prefix("## ") {
            html.push_str(&format!("<h2>{}</h2>\n", html_escape(h)));
        } else if let Some(h) = line.strip_prefix("# ") {
            html.push_str(&format!("<h1>{}</h1>\n", html_escape(h)));
        } else if !line.trim().is_empty() {
            html.push_str(&format!("<p>{}</p>\n", html_escape(line)));
        }
    }
    if in_table {
        html.push_str("</table>\n");
    }
    for (name, svg) in &figs {
        let body = svg.find("<svg").map(|k| &svg[k..]).unwrap_or(svg);
        html.push_str(&format!(
            "<div class=\"fig\" id=\"{}\">{body}</div>\n",
            html_escape(name)
        ));
    }
    html.push_str("</body></html>\n");
    crate::files::output::write_atomic(&out.join("index.html"), html.as_bytes())
}

/// Reports built in code, for the unit tests of the modules that read them.
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// A native run of the `paper` case with the given torque (SE 1 %).
    pub fn run_at(volume_nl: f64, torque: f64, paper_cell: bool) -> RunResult {
        RunResult {
            dir: PathBuf::from("r"),
            code: "native".into(),
            code_version: "v".into(),
            laws: "profile".into(),
            case: "paper".into(),
            volume_nl,
            rupture_distance_m: 1.17 * (volume_nl * 1e-12).cbrt(),
            contact_angle_deg: 20.0,
            lever_m3: 1e-5,
            simulated_s: 1.0,
            wall_s: 1.0,
            torque: TorqueResult {
                mean_nm: torque,
                se_nm: 0.01 * torque,
                window_start_s: 0.0,
                window_end_s: 1.0,
                samples: 100,
                n_eff: 50.0,
                warning: None,
            },
            band: None,
            band_error: None,
            paper_cell,
        }
    }

    /// A report of these runs with nothing else.
    pub fn report_of(runs: Vec<RunResult>) -> Report {
        Report {
            wetcell_version: "0".into(),
            commit: None,
            machine: "m".into(),
            options: Options::default(),
            runs,
            laws: Vec::new(),
            code_comparisons: Vec::new(),
            paper_comparisons: Vec::new(),
            notes: Vec::new(),
            sensitivity: Vec::new(),
        }
    }

    /// A verdict row.
    pub fn verdict(what: &str, verdict: &str, ratio: f64, ci90: [f64; 2]) -> VerdictRow {
        VerdictRow {
            what: what.into(),
            estimate: ratio,
            reference: 1.0,
            ratio,
            ci90,
            margin: 0.15,
            verdict: verdict.into(),
            grow_factor: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_particle_contacts_enter_as_pairs_on_the_mobile_side_or_not_at_all() {
        use crate::files::snapshot::{self, ContactRow, ParticleRow};
        let d = tempfile::tempdir().unwrap();
        let p = |id: i64, group: &str, r: f64, z: f64| ParticleRow {
            id,
            group: group.into(),
            radius_m: r,
            x_m: 0.02,
            y_m: 0.0,
            z_m: z,
            vx_m_s: 0.0,
            vy_m_s: 0.0,
            vz_m_s: 0.0,
            wx_rad_s: 0.0,
            wy_rad_s: 0.0,
            wz_rad_s: 0.0,
            t_s: 1.0,
        };
        let c = |i: i64, j: i64, fz: f64, bz: f64| ContactRow {
            id_i: i,
            id_j: j,
            cx_m: None,
            cy_m: None,
            cz_m: None,
            nx: None,
            ny: None,
            nz: None,
            fn_N: None,
            fb_N: None,
            ftx_N: None,
            fty_N: None,
            ftz_N: None,
            fx_N: 0.0,
            fy_N: 0.0,
            fz_N: fz,
            bx_m: 0.0,
            by_m: 0.0,
            bz_m: bz,
            overlap_m: 0.0,
            bridge: None,
        };
        // Mobile 1 (r 1 mm) on wall particle 2 (r 2 mm) below it, listed
        // once with the mobile particle as i and once (3 on 4) with the wall
        // particle as i; 1 and 3 touch each other.
        let parts = [
            p(1, "mobile", 1e-3, 0.003),
            p(2, "inner", 2e-3, 0.0),
            p(3, "mobile", 1e-3, 0.005),
            p(4, "inner", 2e-3, 0.008),
        ];
        let contacts = [
            c(1, 2, 1.0, -3e-3),
            c(4, 3, 2.0, -3e-3),
            c(1, 3, -0.5, 2e-3),
        ];
        snapshot::write(d.path(), 0, &parts, &contacts).unwrap();
        let cell = CellInfo {
            inner_radius_m: 0.0147,
            outer_radius_m: 0.11,
            split_radius_m: 0.085,
            fill_height_m: 0.04,
            sector_deg: 30.0,
            density_kg_m3: 2000.0,
            d_mean_m: 2e-3,
            contact_angle_deg: 20.0,
            snapshot_interval_s: 1.0,
        };
        let read = |w| read_snapshot(d.path(), 0, &cell, w).unwrap().contacts;
        let pair = read(WallContacts::Pair);
        assert_eq!(pair.len(), 3);
        assert_eq!(pair[0].branch[2], -3e-3);
        let side = read(WallContacts::MobileSide);
        assert_eq!(side.len(), 3);
        // 1 on 2: a third of the branch (r_m / (r_m + r_w)), force as is.
        assert_eq!((side[0].id_i, side[0].id_j), (1, None));
        assert!((side[0].branch[2] + 1e-3).abs() < 1e-18);
        assert_eq!(side[0].force[2], 1.0);
        // 4 on 3: turned round, mobile 3 as i with the force on it.
        assert_eq!((side[1].id_i, side[1].id_j), (3, None));
        assert!((side[1].branch[2] - 1e-3).abs() < 1e-18);
        assert_eq!(side[1].force[2], -2.0);
        assert_eq!(side[1].centre_i[2], 0.005);
        // The same dyad sign as the pair: f (x) b = (-2)(1e-3) = 2 x (-3e-3) / 3.
        assert!((side[1].force[2] * side[1].branch[2] - 2.0 * -3e-3 / 3.0).abs() < 1e-15);
        assert_eq!(side[2], pair[2]);
        let out = read(WallContacts::LeftOut);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0], pair[2]);
    }

    #[test]
    fn legend_numbers_keep_four_significant_digits() {
        for (x, want) in [
            (39.0918, "39.09"),
            (15764.079, "1.576e4"),
            (0.12001, "0.1200"),
            (1.8804, "1.880"),
            (-0.86219, "-0.8622"),
            (0.0, "0.000"),
            (4.1e-4, "4.100e-4"),
        ] {
            assert_eq!(sig4(x), want, "{x}");
        }
    }

    #[test]
    fn html_escape_leaves_no_markup_in_text_or_attributes() {
        for hostile in [
            "<script>alert(1)</script>",
            "\" onmouseover=\"x",
            "' onload='x",
            "a & b; $(rm -rf ~) `id`",
            "../../etc/passwd\n<img src=x>",
            "nul\0byte",
        ] {
            let e = html_escape(hostile);
            assert!(!e.contains('<') && !e.contains('>'), "{e}");
            assert!(!e.contains('"') && !e.contains('\''), "{e}");
            // Every `&` starts an entity this function wrote.
            for (k, _) in e.match_indices('&') {
                let rest = &e[k..];
                assert!(
                    ["&amp;", "&lt;", "&gt;", "&quot;", "&#39;"]
                        .iter()
                        .any(|x| rest.starts_with(x)),
                    "{e}"
                );
            }
        }
    }

    #[test]
    fn the_paper_comparison_follows_the_cell_not_the_case_name() {
        use crate::cell::shearcell::CellInfo;
        let paper = crate::case::profiles::profile("paper").unwrap().unwrap();
        let mut renamed = paper.clone();
        renamed.spec.name = "my-copy".into();
        assert!(is_paper_cell(&CellInfo::of(&paper).unwrap(), true));
        assert!(is_paper_cell(&CellInfo::of(&renamed).unwrap(), true));
        let mut smoke = crate::case::profiles::profile("smoke").unwrap().unwrap();
        smoke.spec.name = "paper".into();
        assert!(!is_paper_cell(&CellInfo::of(&smoke).unwrap(), true));
        // Another contact angle is another law: compared only when dry.
        let mut cell = CellInfo::of(&paper).unwrap();
        cell.contact_angle_deg = 30.0;
        assert!(!is_paper_cell(&cell, true) && is_paper_cell(&cell, false));
    }

    /// Figs. 4a and 4b of a cell other than the paper's (torques of 1e-3
    /// N m in smoke, 0.12 N m in the paper's line) leave the paper's line
    /// out and say so; with a run in the paper's cell it is drawn.
    #[test]
    fn torque_figures_draw_the_papers_line_only_for_its_cell() {
        for paper_cell in [false, true] {
            let report = testing::report_of(vec![
                testing::run_at(0.0, 6e-4, paper_cell),
                testing::run_at(200.0, 1.2e-3, paper_cell),
            ]);
            let figs = law_figures(&report).unwrap();
            for name in [
                "fig4a_t_vs_vb.svg",
                "fig4b_t_vs_sc.svg",
                "fig2a_c_vs_vb.svg",
            ] {
                let svg = &figs.iter().find(|f| f.0 == name).unwrap().1;
                let line = svg.contains("paper fit");
                let cohesion = name.starts_with("fig2");
                assert_eq!(
                    line,
                    paper_cell || cohesion,
                    "{name}, paper cell {paper_cell}"
                );
                assert_eq!(
                    svg.contains("its line left out"),
                    !paper_cell && !cohesion,
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn sensitivity_variants_change_one_choice_each() {
        let base = Options::default();
        let v = variants(&base);
        assert_eq!(v[0].1, base, "the first row is the report's own analysis");
        // The base, 11 analysis choices and the two other treatments of
        // contacts with wall particles.
        assert_eq!(v.len(), 14);
        for (name, o) in &v[1..] {
            let changed = [
                o.cg_width_d != base.cg_width_d,
                o.band_fraction != base.band_fraction,
                o.p_min_factor != base.p_min_factor,
                o.window_start_fraction != base.window_start_fraction,
                o.bottom_gap_d != base.bottom_gap_d,
                o.shear_stress != base.shear_stress,
                o.contact_stress_only != base.contact_stress_only,
                o.wall_contacts != base.wall_contacts,
            ];
            assert_eq!(
                changed.iter().filter(|c| **c).count(),
                1,
                "{name}: exactly one choice changed"
            );
        }
    }
}

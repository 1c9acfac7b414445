//! One run directory analysed: its torque over the steady window, its
//! snapshots coarse-grained, the shear band and its `tau = mu P + c` fit.

use super::options::{Options, WallContacts};
use crate::analysis::{band, cg, fit, steady};
use crate::cell::shearcell::{CellInfo, ShearSummary};
use crate::files::snapshot;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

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
}

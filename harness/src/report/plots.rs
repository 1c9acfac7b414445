//! The report's figures, drawn with [`super::figures`]: the paper's
//! figures with every code's points, the pooled figures of a campaign
//! pool, and the (r, z) maps of each run.

use super::run::{Analysed, RunResult};
use super::{figures, Report};
use crate::analysis::fit;
use crate::units::sig4;
use anyhow::Result;
use std::collections::BTreeMap;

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

#[cfg(test)]
mod tests {
    use super::super::testing;
    use super::*;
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
}

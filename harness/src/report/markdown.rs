//! The report as Markdown: `report.md`.

use super::laws::Line;
use super::Report;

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

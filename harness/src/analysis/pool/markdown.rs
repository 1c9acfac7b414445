//! The pool as Markdown: `pool.md`'s sections, each coefficient's verdict
//! row, the packings' table, and the tables of the moderators and of the
//! paper as one packing.

use super::Pool;
use crate::analysis::verdict::PublishedComparison;
use crate::analysis::{moderators, one_packing};
use std::fmt::Write;

/// A comparison's table cells: estimate, SE, dof, paper, ratio, 90 % CI,
/// margin, verdict.
pub fn comparison_cells(v: &PublishedComparison) -> String {
    format!(
        "{:.5} | {:.5} | {:.1} | {} | {:.3} | [{:.3}, {:.3}] | {} | {:?}",
        v.estimate, v.se, v.dof, v.published, v.ratio, v.ci90_low, v.ci90_high, v.margin, v.verdict
    )
}

/// The pool as Markdown.
pub fn markdown(p: &Pool) -> String {
    let mut s = String::new();
    let q = &p.quantity;
    let (y, u, su) = (&q.symbol, &q.unit, &q.slope_unit);
    let [n0, n1, n2] = &q.coefficients;
    let _ = write!(
        s,
        "## Samples ({y} in {u}: {})\n\n| replica | runs | V_b [nl] | window [s] | {y} | SE | n_eff | steady | core h |\n|---|---|---:|---|---:|---:|---:|---|---:|\n",
        q.estimator
    );
    // Samples without SEs of their own (equal weights) print none.
    let se_of = |v: f64| {
        if q.se_from_residuals {
            "-".to_string()
        } else {
            format!("{v:.5}")
        }
    };
    for x in &p.samples {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2}-{:.2} | {:.5} | {} | {:.1} | {} | {:.2} |",
            x.replica,
            x.runs,
            x.volume_nl,
            x.window_s[0],
            x.window_s[1],
            x.value,
            se_of(x.se),
            x.n_eff,
            if x.steady { "yes" } else { "no (left out)" },
            x.core_s / 3600.0
        );
    }
    let _ = write!(s, "\n## Pooled per volume ({} weights)\n\n| V_b [nl] | samples | window [s] | {y} [{u}] | SE [{u}] |\n|---:|---:|---:|---:|---:|\n", if q.se_from_residuals { "equal" } else { "inverse-variance" });
    for x in &p.pooled {
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.5} | {} |",
            x.volume_nl,
            x.samples,
            x.window_s,
            x.value,
            se_of(x.se)
        );
    }
    let f = &p.fit;
    let pf = &p.packings;
    let _ = write!(
        s,
        "\n## {y} = {n0}_i + {n1} V_b^(1/3): one intercept per packing, one slope\n\n\
         {} steady samples of {} packing(s), {} of them with two or more volumes (only those inform {n1}). \
         Within residuals: chi^2/dof = {:.3} on {} dof, SEs {}. Degrees of freedom: {}. \
         {n2} = {n1} / (1 + theta/2) = {n1} / {:.5}.\n\n\
         | packing | replicas | samples | V_b [nl] | {n0}_i [{u}] | SE [{u}] |\n|---|---|---:|---|---:|---:|\n",
        pf.n,
        pf.intercepts.len(),
        pf.informing_b,
        pf.chi2_per_dof,
        pf.dof,
        if q.se_from_residuals {
            "from the residuals (equal weights: chi^2/dof is their variance)"
        } else if pf.scaled {
            "scaled by the Birge ratio"
        } else {
            "as stated"
        },
        p.dof_rule,
        p.rupture_factor
    );
    for i in &pf.intercepts {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.5} | {:.5} |",
            i.packing,
            i.replicas.join(", "),
            i.samples,
            i.volumes_nl
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            i.intercept,
            i.se
        );
    }
    let _ = write!(
        s,
        "\n{n0} = {:.5} +- {:.5} {u} (random-effects mean of the intercepts, tau = {:.5} {u}), \
         within slope {n1} = {:.2} +- {:.2} {su}. Cross-check, one intercept for every sample: {n0} = {:.5} +- {:.5} {u}, \
         {n1} = {:.2} +- {:.2} {su} (chi^2/dof = {:.3}{}).\n\n",
        pf.intercept,
        pf.se_intercept,
        pf.tau,
        pf.slope,
        pf.se_slope,
        f.a,
        f.se_a,
        f.b,
        f.se_b,
        f.chi2_per_dof,
        if f.scaled {
            ", SEs scaled by the Birge ratio"
        } else {
            ""
        }
    );
    if !p.paired.is_empty() {
        let _ = write!(s, "### {n1} from paired differences: each wet branch minus the dry continuation of its packing at the same times (the window: the branch's steady times that the dry continuation has too)\n\n| packing | V_b [nl] | window [s] | stamps paired | {y} wet [{u}] | {y} dry, same times [{u}] | difference [{u}] | SE [{u}] | n_eff | corr(wet, dry) | {n1} of this volume [{su}] |\n|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
        for q in &p.paired {
            for d in &q.diffs {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2}-{:.2} | {} | {:.5} | {:.5} | {:+.5} | {:.5} | {:.1} | {:.2} | {:.1} |",
                    q.packing,
                    d.volume_nl,
                    d.window_s[0],
                    d.window_s[1],
                    if d.of > 0 {
                        format!("{} of {}", d.n, d.of)
                    } else {
                        d.n.to_string()
                    },
                    d.wet,
                    d.dry,
                    d.diff,
                    d.se,
                    d.n_eff,
                    d.correlation,
                    d.slope
                );
            }
            let _ = writeln!(
                s,
                "\n{}: {n1} = {:.2} +- {:.2} {su} (line through the origin weighted by 1/SE^2, its SE from the differences' covariances{}; chi^2/dof = {:.3}{}, {:.1} dof){}\n",
                q.packing,
                q.slope,
                q.se_slope,
                if q.shrunk > 0 {
                    format!(", off-diagonal part halved {} time(s) to be positive definite", q.shrunk)
                } else {
                    String::new()
                },
                q.chi2_per_dof,
                if q.scaled { ", SE scaled" } else { "" },
                q.dof,
                if q.unpaired.is_empty() {
                    String::new()
                } else {
                    format!("; not paired: {}", q.unpaired.join("; "))
                }
            );
        }
    }
    if q.se_from_residuals {
        let _ = write!(
            s,
            "{n1} = {:.2} +- {:.2} {su} on {:.1} dof: the within fit, equal weights, the SE from the residuals.\n\n",
            p.slope.slope, p.slope.se, p.slope.dof
        );
    } else {
        let _ = write!(s, "### {n1} per packing, combined\n\n| packing | replicas | method | {n1} [{su}] | SE [{su}] | dof |\n|---|---|---|---:|---:|---:|\n");
        for q in &p.slope.packings {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.2} | {:.2} | {:.1} |",
                q.packing,
                q.replicas.join(", "),
                q.method,
                q.slope,
                q.se,
                q.dof
            );
        }
        let _ = write!(
            s,
            "\nCombined (inverse-variance weights): {n1} = {:.2} +- {:.2} {su} on {:.1} dof{}.\n\n",
            p.slope.slope,
            p.slope.se,
            p.slope.dof,
            if p.slope.scaled {
                format!(
                    ", SE scaled by the spread of the packings' slopes (chi^2/dof = {:.3})",
                    p.slope.chi2_per_dof
                )
            } else if p.slope.packings.len() > 1 {
                format!(
                    ", the packings' slopes consistent (chi^2/dof = {:.3})",
                    p.slope.chi2_per_dof
                )
            } else {
                String::new()
            }
        );
        if let Some(r) = &p.slope.random {
            let _ = write!(
                s,
                "Random-effects mean (DerSimonian-Laird, Q = {:.2} on {} dof, tau = {:.2} {su}; \
                 the larger of its SE and the Hartung-Knapp one, here the {}): \
                 {n1} = {:.2} +- {:.2} {su} on {:.0} dof. The verdicts take this mean, the \
                 estimate of the mean over packings that the paper's one number is compared \
                 with; the row `{n1}, inverse variance` below shows the verdict of the \
                 inverse-variance mean above{}.\n\n",
                r.q,
                p.slope.packings.len() - 1,
                r.tau,
                r.se_rule,
                r.slope,
                r.se,
                r.dof,
                match p.coefficients.get(1).and_then(|c| c.packings_to_decide.zip(c.decide_core_h)) {
                    Some((n, h)) => format!(
                        "; if its estimate and a packing's scatter about it ({:.2} {su}, tau in it) stay, \
                         it decides with {n} packings, {} more: its `core h to decide` is theirs, \
                         {h:.0} core hours at the {:.1} a packing took here on average \
                         (more packings, not longer runs: the spread between packings is what \
                         longer runs of the same packings cannot shrink)",
                        r.variance_per_packing.sqrt(),
                        n - p.slope.packings.len(),
                        h / (n - p.slope.packings.len()) as f64
                    ),
                    None => String::new(),
                }
            );
        }
        if !p.slope_decision_chances.is_empty() {
            let k = p.slope.packings.len();
            let _ = write!(
                s,
                "The chance that more packings decide {n1} (the assurance of a planned sample, O'Hagan, Stevens and Campbell 2005: each verdict's probability over the random-effects mean's uncertainty today and the new packings' scatter, a packing's variance held; `RandomEffects::decision_chance`). It does not swing with each packing as the count to decide does, which assumes that the estimate stays:\n\n\
                 | packings in all | more | core h of the new ones | P(agrees) | P(differs) | P(still inconclusive) |\n|---:|---:|---:|---:|---:|---:|\n"
            );
            for c in &p.slope_decision_chances {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.0} | {:.2} | {:.2} | {:.2} |",
                    c.packings,
                    c.packings - k,
                    c.core_h,
                    c.agrees,
                    c.differs,
                    (1.0 - c.agrees - c.differs).max(0.0)
                );
            }
            s.push('\n');
        }
        s.push_str(&one_packing::markdown(&p.one_packing));
        let m = moderators::markdown(&p.moderators, n1, su, &p.moderators_left_out);
        if !m.is_empty() {
            s.push_str(&m);
            s.push('\n');
        }
    }
    s.push_str("| coefficient | estimate | SE | dof | paper | ratio | 90 % CI | margin | verdict | grow by | core h to decide |\n|---|---:|---:|---:|---:|---:|---|---:|---|---:|---:|\n");
    for c in p.coefficients.iter().chain(&p.slope_inverse_variance) {
        let v = &c.comparison;
        let _ = writeln!(
            s,
            "| {} [{}] | {} | {} | {} |",
            c.name,
            c.unit,
            comparison_cells(v),
            v.grow_factor.map_or("-".into(), |g| format!("{g:.2}")),
            match (c.decide_core_h, c.packings_to_decide) {
                (None, _) => "-".to_string(),
                (Some(h), None) => format!("{h:.0}"),
                (Some(h), Some(n)) => format!(
                    "{h:.0} ({} more packings)",
                    n.saturating_sub(p.slope.packings.len())
                ),
            },
        );
    }
    let _ = write!(
        s,
        "\nThe steady samples took {:.1} core hours (one thread per run; CPU time of each run's \
         threads where its campaign measured it, else its wall time, which counts the waits \
         for cores shared with other work too). \
         {n1} to +-10 % (a 90 % interval of +-10 % of the paper's {n1}) would take {}.\n",
        p.core_h,
        match p.slope_random_effects_to_10_percent {
            Some((n, h)) => format!(
                "{n} packings, with a packing's scatter as it is ({} more, about {h:.0} core \
                 hours; the verdicts' random-effects {n1}); the inverse-variance {n1} about \
                 {:.0} core hours of the same runs in all",
                n.saturating_sub(p.slope.packings.len()),
                p.slope_to_10_percent_core_h
            ),
            None => format!(
                "about {:.0} core hours of the same runs in all",
                p.slope_to_10_percent_core_h
            ),
        }
    );
    s
}

//! The shear run for any code: the engine-level job the adapters run, and
//! their outputs written into the common tables.

use super::*;

/// Write what a cross-code run produced into its directory in the common
/// tables: `timeseries.csv` (torques of the wall groups on the material, the
/// full-cell torque of eq. 8, the mobile angular momentum), `snapshots/`
/// and `summary.json` (the native run's summary fields, with the code and
/// its version). Returns the summary.
pub fn write_crosscode_outputs(
    dir: &Path,
    case: &Case,
    st: &State,
    volume: f64,
    code: &str,
    laws: crate::codes::Laws,
    outcome: &wetcell_adapters::Outcome,
) -> Result<ShearSummary> {
    let table = outcome
        .outputs
        .torques
        .as_ref()
        .context("the job named torque groups, the code returned none")?;
    let cell = Cell::of(case)?;
    let f = 2.0 * std::f64::consts::PI / cell.sector;
    let mut text = format!("{}\n", timeseries::HEADER);
    for (k, (t, row)) in table.t.iter().zip(&table.values).enumerate() {
        let (to, ti) = (-row[0], -row[1]);
        timeseries::push_row(
            &mut text,
            &timeseries::Row {
                t: *t,
                torque_outer: to,
                torque_inner: ti,
                torque_full: f * (to - ti),
                counts: None,
                kinetic: None,
                angular_momentum: table.angular_momentum.get(k).copied().unwrap_or(f64::NAN),
            },
        );
    }
    output::write_atomic(&dir.join("timeseries.csv"), text.as_bytes())?;
    for (k, s) in outcome.outputs.snapshots.iter().enumerate() {
        let (pr, cr) = snapshot::rows_of_snapshot(s, Some(&st.groups));
        snapshot::write(dir, k as u64 + 1, &pr, &cr)?;
    }
    let full: Vec<f64> = table
        .values
        .iter()
        .map(|row| f * (-row[0] + row[1]))
        .collect();
    let est = TorqueEstimate::of(&table.t, &full);
    let (mean, se, n) = (est.mean, est.se, est.samples);
    let count = |g: Group| st.groups.iter().filter(|&&x| x == g).count();
    let steps = table
        .t
        .last()
        .map(|t| (t / case.dt).round() as u64)
        .unwrap_or(0);
    let summary = ShearSummary {
        code: code.to_string(),
        code_version: outcome.version.clone(),
        laws: Some(laws.as_str().to_string()),
        case: case.spec.name.clone(),
        volume_nl: volume * 1e12,
        rupture_distance_m: laws_with_volume(case, volume)?.bridge.rupture_distance(),
        simulated_s: table.t.last().copied().unwrap_or(0.0),
        steps,
        wall_s: outcome.wall_s,
        steps_per_s: steps as f64 / outcome.wall_s.max(1e-12),
        particles: [
            count(Group::Mobile),
            count(Group::Inner),
            count(Group::Outer),
        ],
        torque_mean_nm: mean,
        torque_se_nm: se,
        samples: n,
        contacts_mean: f64::NAN,
        bridges_mean: f64::NAN,
        stages: Vec::new(),
        stages_s: Default::default(),
        cell: Some(CellInfo::of(case)?),
        run_id: String::new(),
        parent: None,
        window_s: Some(est.window).filter(|w| w.0.is_finite() && w.1.is_finite()),
        steady: None,
        stopped: "duration reached".into(),
    };
    output::write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    Ok(summary)
}

/// The engine-level job of a shear run for any code: the state's particles
/// (inner group fixed, outer group rotating), the case's laws with the
/// bridge volume, torque groups `outer` and `inner`, the configuration of
/// [`shear_config`] (a 360 degree cell without backing walls).
pub fn crosscode_job(
    case: &Case,
    st: &State,
    volume: f64,
    duration: f64,
) -> Result<wetcell_adapters::Job> {
    let cell = Cell::of(case)?;
    let sim_particles: Vec<ParticleInit> = st
        .particles
        .iter()
        .zip(&st.groups)
        .map(|(p, g)| {
            let mut p = p.clone();
            p.motion = match g {
                Group::Inner => Motion::Fixed,
                Group::Outer => Motion::Prescribed {
                    velocity: DVec3::ZERO,
                    omega_z: cell.omega,
                },
                _ => p.motion,
            };
            p
        })
        .collect();
    let cfg = shear_config(case, &cell, laws_with_volume(case, volume)?, 1);
    let members = |want: Group| -> Vec<usize> {
        (0..st.groups.len())
            .filter(|&i| st.groups[i] == want)
            .collect()
    };
    Ok(wetcell_adapters::Job {
        name: format!("{} {} nl", case.spec.name, volume * 1e12),
        config: cfg,
        particles: sim_particles,
        steps: (duration / case.dt).round() as u64,
        every: ((case.spec.output.interval / case.dt).round() as u64).max(1),
        trajectory: false,
        torque_groups: vec![
            ("outer".into(), members(Group::Outer)),
            ("inner".into(), members(Group::Inner)),
        ],
        momentum_group: members(Group::Mobile),
        snapshot_every: snapshot_steps(case),
    })
}

//! Shared set-up of the cross-code shear tests: the tiny cell as a full 360
//! degree cell and the `crosscode-smoke` profile, each prepared once by the
//! native engine and shared by the LIGGGHTS and YADE tests.

use std::sync::OnceLock;
use wetcell::case::Case;
use wetcell::files::state::State;
use wetcell_adapters::TorqueTable;

/// The tiny cell as a full 360 degree cell with the cross-code choices:
/// equal 2.2 mm spheres (easo needs them), the Coulomb limit on the spring
/// only (LIGGGHTS and YADE), `law` as the bridge law.
pub fn tiny360_text(law: &str) -> String {
    std::fs::read_to_string(crate::root().join("tests/data/tiny-cell.toml"))
        .unwrap()
        .replace("sector_angle_deg = 90.0", "sector_angle_deg = 360.0")
        .replace("d_min = 1.5556349186104046e-3", "d_min = 2.2e-3")
        .replace("d_max = 3.111269837220809e-3", "d_max = 2.2e-3")
        .replace(
            "friction = 0.01 ",
            "coulomb_limit = \"spring\"\nfriction = 0.01 ",
        )
        .replace("law = \"willett\"", &format!("law = \"{law}\""))
        .replace("radius = \"harmonic\"", "")
}

fn prepared(text: String) -> (Case, State) {
    let c = wetcell::case::parse("tiny360", &text).unwrap();
    let (st, _) = wetcell::cell::shearcell::prepare(&c, 2, &mut |_, _, _| {}).unwrap();
    (c, st)
}

/// The prepared tiny 360 degree cell with easo bridges (a dry job takes
/// volume 0 from it).
pub fn tiny360_easo() -> &'static (Case, State) {
    static P: OnceLock<(Case, State)> = OnceLock::new();
    P.get_or_init(|| prepared(tiny360_text("easo")))
}

/// The prepared `crosscode-smoke` profile.
pub fn crosscode_smoke() -> &'static (Case, State) {
    static P: OnceLock<(Case, State)> = OnceLock::new();
    P.get_or_init(|| {
        let c = wetcell::case::profiles::load("crosscode-smoke").unwrap();
        let (st, _) = wetcell::cell::shearcell::prepare(&c, 2, &mut |_, _, _| {}).unwrap();
        (c, st)
    })
}

/// Torque of the material on itself from the walls: `-(T_outer + T_inner)`
/// on the wall groups is the torque on the mobile particles (N m).
pub fn torque_on_mobile(t: &TorqueTable, k: usize) -> f64 {
    -(t.values[k][0] + t.values[k][1])
}

/// The largest violation of the discrete angular momentum balance of
/// velocity Verlet, `L(n+1) - L(n) = dt/2 (T(n) + T(n+1))`, relative to the
/// largest `|dt/2 (T(n) + T(n+1))|`, over a table written at every step.
pub fn verlet_balance_error(t: &TorqueTable, dt: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for k in 0..t.t.len() - 1 {
        let rhs = 0.5 * dt * (torque_on_mobile(t, k) + torque_on_mobile(t, k + 1));
        let lhs = t.angular_momentum[k + 1] - t.angular_momentum[k];
        worst = worst.max((lhs - rhs).abs());
        scale = scale.max(rhs.abs());
    }
    worst / scale
}

/// Mean full-cell torques of two runs agree within `k` combined standard
/// errors `sqrt(se_a^2 + se_b^2)` (each over the steady window by MSER-5,
/// the larger of the Flyvbjerg-Petersen block and autocorrelation errors:
/// [`wetcell::cell::shearcell::TorqueEstimate`]); prints both.
pub fn assert_torques_agree(
    label: &str,
    names: (&str, &str),
    a: &TorqueTable,
    b: &TorqueTable,
    k: f64,
) {
    // The one torque estimator of every run summary and report.
    let est = |t: &TorqueTable| {
        let full: Vec<f64> = t.values.iter().map(|row| -row[0] + row[1]).collect();
        let e = wetcell::cell::shearcell::TorqueEstimate::of(&t.t, &full);
        (e.mean, e.se)
    };
    let (ma, sa) = est(a);
    let (mb, sb) = est(b);
    let allowed = k * (sa * sa + sb * sb).sqrt();
    eprintln!(
        "{label}: {} {ma:e} +- {sa:e} N m, {} {mb:e} +- {sb:e} N m, difference {:e}, allowed {allowed:e}",
        names.0,
        names.1,
        (ma - mb).abs()
    );
    assert!(ma > 0.0 && mb > 0.0 && sa > 0.0 && sb > 0.0);
    assert!(
        (ma - mb).abs() < allowed,
        "{label}: {} {ma:e} +- {sa:e}, {} {mb:e} +- {sb:e}",
        names.0,
        names.1
    );
}

/// Run the micro cases whose name contains `filter` in `code`: each of the
/// `rows` rows must pass, and each measured value must equal the native
/// engine's to `tol` relative. Returns the largest relative difference.
pub fn assert_micro_matches_native(
    code: &dyn wetcell_adapters::Code,
    filter: &str,
    rows: usize,
    tol: f64,
) -> f64 {
    use wetcell::micro;
    let (got, skipped) = micro::run_all_external(code, Some(filter)).unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(got.len(), rows);
    let native = micro::run_all_native(Some(filter)).unwrap();
    let mut worst = 0.0f64;
    for r in &got {
        assert!(r.pass, "{}", micro::format_table(&got));
        let n = native
            .iter()
            .find(|x| x.case == r.case && x.quantity == r.quantity)
            .unwrap();
        let d = ((r.measured - n.measured) / n.measured).abs();
        worst = worst.max(d);
        assert!(d < tol, "{r:?} vs {n:?}");
    }
    eprintln!(
        "{filter}: largest relative difference native vs {}: {worst:e}",
        code.name()
    );
    worst
}

#[test]
fn codes_that_bound_only_the_spring_refuse_a_total_coulomb_limit_naming_the_setting() {
    // LIGGGHTS and YADE bound only the tangential spring: a job that bounds
    // spring plus dashpot (and has a dashpot) is refused with the setting
    // to use; the deck and script are written once the job says "spring".
    let (c, st) = tiny360_easo();
    let mut job = wetcell::cell::shearcell::crosscode_job(c, st, 0.0, 10.0 * c.dt).unwrap();
    job.config.laws.tangential.limit = wetcell_engine::CoulombLimit::Total;
    let l = wetcell_adapters::liggghts::deck(&job)
        .unwrap_err()
        .to_string();
    let y = wetcell_adapters::yade::script(&job)
        .unwrap_err()
        .to_string();
    for e in [&l, &y] {
        assert!(e.contains("coulomb_limit = \"spring\""), "{e}");
    }
    job.config.laws.tangential.limit = wetcell_engine::CoulombLimit::Spring;
    assert!(wetcell_adapters::liggghts::deck(&job).is_ok());
    job.config.laws.normal.clip_at_zero = true;
    assert!(wetcell_adapters::yade::script(&job).is_ok());
}

/// The code, whose program must be installed: the tests that call this are
/// `#[ignore]`d with the reason (a plain `cargo test` lists them as
/// ignored), and scripts/test.sh installs every code and runs them with
/// `--include-ignored`, where a missing program fails the test.
pub fn installed<C: wetcell_adapters::Code>(code: C) -> C {
    if let Err(e) = code.version() {
        panic!(
            "{} is not installed ({e}): scripts/test.sh installs it (apt-get install -y liggghts yade lammps)",
            code.name()
        );
    }
    code
}

/// The job of the micro case `name` (`impact-equal-coarse`: one impact of
/// two equal spheres, the job of the crash and truncation tests).
pub fn micro_job(name: &str) -> wetcell_adapters::Job {
    let mc = wetcell::micro::cases()
        .into_iter()
        .find(|c| c.name() == name)
        .unwrap_or_else(|| panic!("no micro case `{name}`"));
    wetcell::micro::job(&mc)
}

/// What a run of `code` on a broken input gives back: the exit status and
/// the screen's last lines of the failure, the folder it names, and the
/// run's folder (kept until dropped).
pub struct Broken {
    /// The failure's exit status, as the error writes it.
    pub status: String,
    /// The last lines of the screen output.
    pub tail: String,
    /// The folder the error names.
    pub dir: std::path::PathBuf,
    /// The run's folder.
    pub run: tempfile::TempDir,
}

/// Write `code`'s input for the impact job, put the line `bad` before the
/// first `before` of its file `input`, and run it: the failure, which must
/// be an [`wetcell_adapters::AdapterError::Failed`].
pub fn run_broken(
    code: &dyn wetcell_adapters::Code,
    input: &str,
    before: &str,
    bad: &str,
) -> Broken {
    let job = micro_job("impact-equal-coarse");
    let run = tempfile::tempdir().unwrap();
    code.write_input(&job, run.path()).unwrap();
    let p = run.path().join(input);
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains(before), "{input} has no `{before}`");
    std::fs::write(&p, text.replacen(before, &format!("{bad}\n{before}"), 1)).unwrap();
    match code.run(&job, run.path()) {
        Err(wetcell_adapters::AdapterError::Failed {
            status, tail, dir, ..
        }) => Broken {
            status,
            tail,
            dir,
            run,
        },
        other => panic!("{}: expected a failure, got {other:?}", code.name()),
    }
}

//! Every micro case is a test: the rows of its comparison table must pass.
//! Tolerances and their reasons are in the rows (see `wetcell micro`).

use wetcell::micro::{self, Row};

fn check(filter: &str) -> Vec<Row> {
    let rows = micro::run_all_native(Some(filter)).unwrap();
    assert!(!rows.is_empty(), "no rows for {filter}");
    let failed: Vec<&Row> = rows.iter().filter(|r| !r.pass).collect();
    assert!(
        failed.is_empty(),
        "failed rows:\n{}",
        micro::format_table(&rows)
    );
    rows
}

#[test]
fn impact_equal_spheres() {
    assert_eq!(check("impact-equal").len(), 4);
}

#[test]
fn impact_unequal_spheres() {
    assert_eq!(check("impact-unequal").len(), 4);
}

#[test]
fn impact_on_wall_particle() {
    assert_eq!(check("impact-wall-particle").len(), 4);
}

#[test]
fn oblique_impacts_chung_ooi_tests_4_to_6() {
    let rows = check("oblique");
    assert_eq!(rows.len(), 24);
    assert!(rows.iter().any(|r| r.note.contains("gross sliding")));
    assert!(rows.iter().any(|r| r.note.contains("sticking")));
}

#[test]
fn undamped_frictionless_collision_conserves_energy() {
    assert_eq!(check("energy").len(), 1);
}

#[test]
fn capillary_pull_off_follows_willett() {
    let rows = check("pulloff");
    let willett = |r: &&micro::Row| !r.case.contains("easo") && !r.case.contains("yade");
    assert_eq!(rows.iter().filter(willett).count(), 36);
}

#[test]
fn yade_compatible_pull_off_follows_yade_willett_analytic() {
    // 5 rows per volume: the force, none in contact, the rupture gap, and
    // the two measured differences from the paper's law.
    assert_eq!(check("pulloff-yade").len(), 10);
}

#[test]
fn easo_pull_off_follows_the_easo_formula() {
    // 2 criteria and 3 measured differences from the paper, per volume.
    assert_eq!(check("pulloff-easo").len(), 10);
}

#[test]
fn collision_across_seam_equals_collision_away_from_it() {
    assert_eq!(check("seam").len(), 3);
}

#[test]
fn micro_table_has_one_row_per_quantity_and_writes_csv_and_json() {
    let rows = micro::run_all_native(Some("energy")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    micro::write_csv(&rows, &dir.path().join("m.csv")).unwrap();
    micro::write_json(&rows, &dir.path().join("m.json")).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("m.csv")).unwrap();
    assert!(
        csv.starts_with("case,code,quantity,unit,analytic,measured,rel_error,tolerance,pass,note")
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("m.json")).unwrap()).unwrap();
    assert_eq!(json["rows"][0]["case"], "energy-elastic");
}

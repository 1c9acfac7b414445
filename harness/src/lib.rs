//! wetcell harness: case files, set-up of the native engine, validation
//! cases, benchmarks. The `wetcell` binary is a thin layer over this crate.
#![warn(missing_docs)]

/// The git commit this build came from (`unknown` outside git).
pub const COMMIT: &str = env!("WETCELL_COMMIT");

/// The physics version of the native engine, its laws and the shear-cell
/// preparation: it names the results, not the code. Every change of a
/// result (a prepared state's bits, a run's positions, forces or torques)
/// must bump it; commits that change no result keep it, so that run-store
/// keys of native runs (which hold it instead of the commit) stay valid and
/// a campaign of many hours survives them. The integration test
/// `physics_version_pins_the_bits` holds the digest of a reference run and
/// fails when the bits change without a bump here.
///
/// History: 1, the first; 2, a 360 degree cell's native shear run has no
/// backing walls and has the common box (the job every code runs), so that
/// `run`, `sweep` and `store exec` give the same native numbers (sector
/// cells, the smoke and paper profiles among them, are unchanged).
pub const PHYSICS_VERSION: &str = "2";

pub mod analysis;
pub mod bench;
pub mod case;
pub mod cell;
pub mod codes;
pub mod files;
pub mod host;
pub mod json;
pub mod micro;
pub mod orchestrate;
pub mod reference;
pub mod report;
pub mod run;
pub mod stats;
pub mod units;

//! wetcell harness: case files, set-up of the native engine, validation
//! cases, benchmarks. The `wetcell` binary is a thin layer over this crate.
#![warn(missing_docs)]

/// The git commit this build came from (`unknown` outside git).
pub const COMMIT: &str = env!("WETCELL_COMMIT");

pub mod analysis;
pub mod bench;
pub mod case;
pub mod checkpoint;
pub mod figures;
pub mod gate;
pub mod history;
pub mod junit;
pub mod micro;
pub mod native;
pub mod output;
pub mod profiles;
pub mod reference;
pub mod report;
pub mod setup;
pub mod shearcell;
pub mod slurm;
pub mod state;
pub mod stats;
pub mod store;
pub mod sweep;
pub mod units;

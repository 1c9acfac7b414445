//! wetcell harness: case files, set-up of the native engine, validation
//! cases, benchmarks. The `wetcell` binary is a thin layer over this crate.
#![warn(missing_docs)]

pub mod bench;
pub mod case;
pub mod micro;
pub mod profiles;
pub mod setup;
pub mod state;
pub mod units;

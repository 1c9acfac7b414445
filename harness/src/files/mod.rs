//! wetcell's own file formats: the state file that hands a prepared packing
//! to every code (`state`), a run's particle and contact snapshots
//! (`snapshot`: one schema, writer and reader for every code), the atomic
//! writer and the ParaView file (`output`), the time series with one header
//! for every code (`timeseries`) and the engine's checkpoint
//! (`checkpoint`).

pub mod checkpoint;
pub mod output;
pub mod snapshot;
pub mod state;
pub mod timeseries;

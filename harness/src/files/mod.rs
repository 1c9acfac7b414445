//! wetcell's own file formats: the state file that hands a prepared packing
//! to every code (`state`), a run's particle and contact snapshots
//! (`output`) and the engine's checkpoint (`checkpoint`).

pub mod checkpoint;
pub mod output;
pub mod state;

//! The split-bottom shear cell on the native engine: from a validated case to
//! an engine simulation (`setup`), and the cell's walls, preparation and
//! shear runs with the torque of eq. 8 (`shearcell`).

pub mod setup;
pub mod shearcell;

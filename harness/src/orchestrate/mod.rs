//! Many runs: the run store (keys, states, locks, resume), sweeps over codes
//! and volumes with local workers or Slurm job arrays, the paper campaign
//! (pre-shear, branches, runs until steady) and the nightly history.

pub mod campaign;
pub mod history;
pub mod slurm;
pub mod store;
pub mod sweep;

//! The analysis of any code's outputs (the common tables): coarse graining
//! of snapshots onto an axisymmetric (r, z) grid ([`cg`]), the shear band and
//! the `tau = mu P + c` fit ([`band`]), straight-line fits of the paper's
//! laws with confidence intervals ([`fit`]), steady-state detection and
//! block-averaged errors of time series ([`steady`]), and equivalence
//! verdicts against the paper and between codes ([`verdict`]).

pub mod band;
pub mod cg;
pub mod fit;
pub mod steady;
pub mod verdict;

//! Adapters that run external DEM codes (LIGGGHTS, YADE) on wetcell cases.
//!
//! Nothing is implemented here yet: the external-code trait and the LIGGGHTS
//! and YADE adapters are the work of the adapter issues. The crate exists so
//! that the workspace has its final shape.
#![warn(missing_docs)]

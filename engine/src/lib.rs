//! wetcell's native DEM engine.
//!
//! Spheres with linear spring-dashpot contacts, a tangential spring with a
//! Coulomb limit and the Willett liquid bridge of the paper, fixed and
//! prescribed (rotating) particles, flat walls, translational and angular
//! periodicity. Physics only: no file formats, no command line.
//!
//! - [`laws`]: every contact law, with its formula, units and equation number.
//! - [`particles`]: the particle arrays (one array per field).
//! - [`domain`]: periodic boundaries and image transforms.
//! - [`neighbour`]: cell search into a flat half list carrying contact history.
//! - [`sim`]: the simulation and its step stages.
#![warn(missing_docs)]

pub mod domain;
pub mod laws;
pub mod neighbour;
pub mod particles;
pub mod sim;

pub use domain::{Boundary, Transform};
pub use glam::DVec3;
pub use laws::{
    BridgeConstants, BridgeLaw, BridgeRadius, ContactLaws, CoulombLimit, EasoCoefficients, EasoLaw,
    Lever, NormalInLimit, NormalLaw, PreparedBridge, TangentialLaw, WillettLaw, WillettYadeLaw,
};
pub use particles::{Motion, ParticleInit, Particles};
pub use sim::{
    Checkpoint, Config, ContactRecord, EngineError, Kernel, Partner, Simulation, StageTimings, Wall,
};

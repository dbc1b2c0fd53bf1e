//! # ftc — sliding-mode FDI/FTC controller of the EGR/VGT diesel air path
//!
//! Pure-Rust implementation of the controller of `shared/spec/controller.md` (the corrected,
//! implementation-ready version of Ch. 4.5–4.6, 5 and 6 of the thesis
//! `shared/thesis-sliding-mode-ftc-diesel-airpath.md`): the reduced control-oriented model,
//! the set-point map and transform, super-twisting (STA), variable-gain STA (VGSTA), certainty
//! equivalence STA (CESTA, thesis 6.13, and the Lyapunov-2 law of §6.3.1.2), integral sliding
//! mode with and without adaptive part (ISM, ISMA) and a decoupled PI baseline, with
//! normalised MIMO fault estimation, fault detection (incl. an additive EGR leak estimate) and
//! directional anti-windup. [`fmu`] is the FMI 2.0 binding `AirPathFTC`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![allow(rustdoc::broken_intra_doc_links)]

pub mod adaptation;
pub mod antiwindup;
pub mod controller;
pub mod diagnosis;
pub mod fdi;
pub mod fmu;
pub mod inversion;
pub mod model;
pub mod params;
pub mod setpoint;
pub mod smoke;
pub mod sta;
#[cfg(test)]
mod test_rng;

pub use controller::{Controller, Measurements, Output};

/// The crate README (structure and sources), also used for the FMU documentation.
pub const README: &str = include_str!("../README.md");
pub use params::{Algorithm, Discretisation, Params, SetpointSource};

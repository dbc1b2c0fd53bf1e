//! # ftc-design — offline design tools of the AirPathFTC controller
//!
//! What the controller needs at design time but the FMU does not ship: full-model steady states
//! of the plant ([`steady`]), the set-point optimisation ([`optimize`]) from which the
//! `gen_setpoints` tool generates the runtime map `ftc::setpoint::table`, and the pure-Rust
//! closed-loop simulator ([`sim`]: the controller coupled with `airpath::Plant` as the
//! co-simulation couples the FMUs, the evaluation scenarios, the seeded fast drive cycle and the
//! metrics) used by the tests, the examples and the benchmarks. The dependency runs one way:
//! `ftc-design` → `ftc` → `airpath`; nothing in `ftc` depends on this crate. Sources of the
//! equations: `docs/controller.md`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![allow(rustdoc::broken_intra_doc_links)]

pub mod cli;
pub mod diag_bench;
pub mod optimize;
pub mod sim;
pub mod steady;

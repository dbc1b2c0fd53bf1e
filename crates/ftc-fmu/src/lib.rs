//! `AirPathFTC.fmu`: exports the FMI 2.0 co-simulation functions of
//! [`ftc::fmu::AirPathFTC`]. Nothing else lives here.
#![forbid(unsafe_code)]

fmi2::export_fmi2!(ftc::fmu::AirPathFTC);

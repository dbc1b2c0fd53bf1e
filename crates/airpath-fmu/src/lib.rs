//! `DieselAirPath.fmu`: exports the FMI 2.0 co-simulation functions of
//! [`airpath::fmu::DieselAirPath`]. Nothing else lives here.
#![forbid(unsafe_code)]

fmi2::export_fmi2!(airpath::fmu::DieselAirPath);

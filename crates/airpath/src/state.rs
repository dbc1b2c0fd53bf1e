//! The 8 continuous states (docs/plant-model.md#states) and their integrator limits.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::params::Params;

/// Number of continuous states.
pub const N_STATES: usize = 8;

/// Continuous state of the plant (docs/plant-model.md#states). The same struct also carries the time
/// derivatives returned by [`crate::dynamics::evaluate`].
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Intake manifold pressure p_im [Pa], limits [0.5 p_amb, 10 p_amb].
    pub p_im: f64,
    /// Exhaust manifold pressure p_em [Pa], limits [0.5 p_amb, 20 p_amb].
    pub p_em: f64,
    /// Oxygen mass fraction in the intake manifold X_Oim [-], limits [0, 1].
    pub x_oim: f64,
    /// Oxygen mass fraction in the exhaust manifold X_Oem [-], limits [0, 1].
    pub x_oem: f64,
    /// Turbocharger speed ω_t [rad/s], limits [100, 200000]·π/30.
    pub omega_t: f64,
    /// First EGR actuator lag ũ_egr1 [%], no limits.
    pub u_egr1: f64,
    /// Second EGR actuator lag ũ_egr2 [%], no limits.
    pub u_egr2: f64,
    /// VGT actuator position ũ_vgt [%], no limits.
    pub u_vgt_act: f64,
}

/// Scaling used in the steady-state criterion of docs/plant-model.md#initialisation step 3.
pub const STEADY_STATE_SCALE: [f64; N_STATES] = [1e5, 1e5, 0.2, 0.2, 1e4, 100.0, 100.0, 100.0];

/// Lower and upper integrator limits of the five limited states (docs/plant-model.md#states), in state
/// order (p_im, p_em, X_Oim, X_Oem, ω_t).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Lower limits.
    pub lo: [f64; 5],
    /// Upper limits.
    pub hi: [f64; 5],
}

impl Limits {
    /// Table 1.2 limits for the given ambient pressure.
    pub fn new(p: &Params) -> Self {
        let w = std::f64::consts::PI / 30.0;
        Limits {
            lo: [0.5 * p.p_amb, 0.5 * p.p_amb, 0.0, 0.0, 100.0 * w],
            hi: [10.0 * p.p_amb, 20.0 * p.p_amb, 1.0, 1.0, 200000.0 * w],
        }
    }
}

impl State {
    /// All zeros (also the "zero derivative").
    pub const ZERO: State =
        State { p_im: 0.0, p_em: 0.0, x_oim: 0.0, x_oem: 0.0, omega_t: 0.0, u_egr1: 0.0, u_egr2: 0.0, u_vgt_act: 0.0 };

    /// The Simulink initial conditions of docs/plant-model.md#states (X_Oim = X_Oem = 0, the integrator
    /// default), with the actuator states at `uInit_egr` / `uInit_vgt`.
    pub fn simulink_initial(p: &Params) -> Self {
        State {
            p_im: p.p_im_Init,
            p_em: p.p_em_Init,
            x_oim: 0.0,
            x_oem: 0.0,
            omega_t: p.omega_t_Init,
            u_egr1: p.uInit_egr,
            u_egr2: p.uInit_egr,
            u_vgt_act: p.uInit_vgt,
        }
    }

    /// The state as a vector, in table 1.2 order.
    pub fn to_vector(&self) -> SVector<f64, N_STATES> {
        SVector::<f64, N_STATES>::from([
            self.p_im,
            self.p_em,
            self.x_oim,
            self.x_oem,
            self.omega_t,
            self.u_egr1,
            self.u_egr2,
            self.u_vgt_act,
        ])
    }

    /// Inverse of [`State::to_vector`].
    pub fn from_vector(v: &SVector<f64, N_STATES>) -> Self {
        State {
            p_im: v[0],
            p_em: v[1],
            x_oim: v[2],
            x_oem: v[3],
            omega_t: v[4],
            u_egr1: v[5],
            u_egr2: v[6],
            u_vgt_act: v[7],
        }
    }

    /// The state clamped to the integrator limits of docs/plant-model.md#states.
    pub fn clamped(&self, p: &Params) -> Self {
        self.clamped_to(&Limits::new(p))
    }

    /// The state clamped to precomputed limits (same as [`State::clamped`]).
    #[inline]
    pub fn clamped_to(&self, l: &Limits) -> Self {
        State {
            p_im: self.p_im.clamp(l.lo[0], l.hi[0]),
            p_em: self.p_em.clamp(l.lo[1], l.hi[1]),
            x_oim: self.x_oim.clamp(l.lo[2], l.hi[2]),
            x_oem: self.x_oem.clamp(l.lo[3], l.hi[3]),
            omega_t: self.omega_t.clamp(l.lo[4], l.hi[4]),
            ..*self
        }
    }

    /// True if all 8 components are finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// The state as an array, in table 1.2 order.
    pub fn to_array(&self) -> [f64; N_STATES] {
        [self.p_im, self.p_em, self.x_oim, self.x_oem, self.omega_t, self.u_egr1, self.u_egr2, self.u_vgt_act]
    }

    /// The first non-finite component, by its name, if any.
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        STATE_NAMES.iter().zip(self.to_array()).find(|(_, v)| !v.is_finite()).map(|(n, v)| (*n, v))
    }

    /// max_i |self_i| / s_i with the scaling of docs/plant-model.md#initialisation (used on derivatives).
    pub fn scaled_max_abs(&self) -> f64 {
        self.to_array().iter().zip(STEADY_STATE_SCALE).fold(0.0, |acc, (v, s)| acc.max(v.abs() / s))
    }
}

/// FMI names of the states, in table 1.2 order.
pub const STATE_NAMES: [&str; N_STATES] =
    ["p_im", "p_em", "X_Oim", "X_Oem", "omega_t", "u_egr1", "u_egr2", "u_vgt_act"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_round_trip_and_order() {
        let s = State {
            p_im: 1.0,
            p_em: 2.0,
            x_oim: 3.0,
            x_oem: 4.0,
            omega_t: 5.0,
            u_egr1: 6.0,
            u_egr2: 7.0,
            u_vgt_act: 8.0,
        };
        let v = s.to_vector();
        for i in 0..8 {
            assert_eq!(v[i], (i + 1) as f64);
        }
        assert_eq!(State::from_vector(&v), s);
    }

    #[test]
    fn clamp_limits_of_table_1_2() {
        let p = Params::default();
        let lo = State {
            p_im: 0.0,
            p_em: 0.0,
            x_oim: -1.0,
            x_oem: -1.0,
            omega_t: 0.0,
            u_egr1: -50.0,
            u_egr2: -60.0,
            u_vgt_act: -70.0,
        }
        .clamped(&p);
        assert_eq!(lo.p_im, 0.5 * p.p_amb);
        assert_eq!(lo.p_em, 0.5 * p.p_amb);
        assert_eq!((lo.x_oim, lo.x_oem), (0.0, 0.0));
        assert!((lo.omega_t - 10.471975511965978).abs() < 1e-12);
        assert_eq!((lo.u_egr1, lo.u_egr2, lo.u_vgt_act), (-50.0, -60.0, -70.0));
        let hi = State {
            p_im: 1e9,
            p_em: 1e9,
            x_oim: 2.0,
            x_oem: 2.0,
            omega_t: 1e6,
            u_egr1: 150.0,
            u_egr2: 160.0,
            u_vgt_act: 170.0,
        }
        .clamped(&p);
        assert_eq!(hi.p_im, 10.0 * p.p_amb);
        assert_eq!(hi.p_em, 20.0 * p.p_amb);
        assert_eq!((hi.x_oim, hi.x_oem), (1.0, 1.0));
        assert!((hi.omega_t - 20943.951023931954).abs() < 1e-9);
        assert_eq!((hi.u_egr1, hi.u_egr2, hi.u_vgt_act), (150.0, 160.0, 170.0));
    }

    #[test]
    fn finiteness() {
        let p = Params::default();
        let mut s = State::simulink_initial(&p);
        assert!(s.is_finite());
        s.omega_t = f64::NAN;
        assert!(!s.is_finite());
        assert_eq!(s.first_non_finite().unwrap().0, "omega_t");
    }
}

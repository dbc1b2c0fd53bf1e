//! Replica of the plant's VGT actuator (dead time τ_dvgt, first-order lag τ_vgt; plant
//! `docs/plant-model.md` V1, D8) driven by the controller's own commands: the VGT position that
//! acts now, for the nominal turbine flow of the VGT residual. The EGR counterpart is
//! [`crate::fdi::EgrReplica`].

use serde::{Deserialize, Serialize};

/// Largest VGT dead time the replica accepts [s] (the plant's is 0.04 s).
pub const TAU_DVGT_MAX: f64 = 0.5;

/// VGT actuator replica.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VgtReplica {
    hist: Vec<f64>,
    head: usize,
    x: f64,
    delay: f64,
    tau: f64,
}

impl VgtReplica {
    /// History length for the dead time `delay` at sample period `h`, bounded like the EGR
    /// replica's ([`crate::fdi::HIST_MAX`]).
    pub fn hist_len(delay: f64, h: f64) -> Result<usize, String> {
        if !(delay.is_finite() && (0.0..=TAU_DVGT_MAX).contains(&delay)) {
            return Err(format!("the VGT dead time tau_dvgt must be in [0, {TAU_DVGT_MAX}] s, got {delay}"));
        }
        let (lo, hi) = crate::params::range::SAMPLE_PERIOD;
        if !(h.is_finite() && h >= lo && h <= hi) {
            return Err(format!("the sample period must be in [{lo}, {hi}] s, got {h}"));
        }
        let n = ((delay / h).ceil() as usize + 3).max(4);
        if n > crate::fdi::HIST_MAX {
            return Err(format!("VGT replica history of {n} samples exceeds {}", crate::fdi::HIST_MAX));
        }
        Ok(n)
    }

    /// A replica at rest at `u0` for sample period `h`.
    pub fn new(p: &airpath::Params, u0: f64, h: f64) -> Result<Self, String> {
        let n = Self::hist_len(p.tau_dvgt, h)?;
        if !(p.tau_vgt.is_finite() && p.tau_vgt > 0.0) {
            return Err(format!("the VGT actuator time constant tau_vgt must be finite and > 0, got {}", p.tau_vgt));
        }
        Ok(VgtReplica { hist: vec![u0; n], head: 0, x: u0, delay: p.tau_dvgt, tau: p.tau_vgt })
    }

    /// Checks a deserialized replica against the plant parameters and the sample period.
    pub fn check(&self, p: &airpath::Params, h: f64) -> Result<(), String> {
        let n = Self::hist_len(p.tau_dvgt, h)?;
        if self.hist.len() != n {
            return Err(format!("VGT replica history has {} entries, expected {n}", self.hist.len()));
        }
        if self.head >= n {
            return Err(format!("VGT replica head {} is outside its history of {n}", self.head));
        }
        if (self.delay, self.tau) != (p.tau_dvgt, p.tau_vgt) {
            return Err("VGT replica constants differ from the plant parameters".to_string());
        }
        if !self.hist.iter().chain([&self.x]).all(|v| v.is_finite()) {
            return Err("VGT replica state is not finite".to_string());
        }
        Ok(())
    }

    /// Records the command of this sample and advances the lag over one sample (same delay
    /// rounding as [`crate::fdi::EgrReplica::step`]); returns the position at the next sample.
    pub fn step(&mut self, cmd: f64, h: f64) -> f64 {
        let n = self.hist.len();
        if n == 0 {
            return self.x;
        }
        self.head = (self.head + 1) % n;
        self.hist[self.head] = cmd;
        let back = ((self.delay / h) - 0.5).ceil().max(0.0) as usize;
        let ud = self.hist[(self.head + n - back.min(n - 1)) % n];
        self.x += (1.0 - (-h / self.tau).exp()) * (ud - self.x);
        self.x
    }

    /// Effective position [%].
    pub fn position(&self) -> f64 {
        self.x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_and_lags() {
        let p = airpath::Params::default();
        let mut r = VgtReplica::new(&p, 30.0, 0.01).unwrap();
        let pos: Vec<f64> = (0..60).map(|_| r.step(60.0, 0.01)).collect();
        assert_eq!(pos[2], 30.0, "dead time");
        assert!(pos[5] > 30.0 && pos[5] < 60.0);
        assert!((pos[59] - 60.0).abs() < 0.01);
        assert!(r.check(&p, 0.01).is_ok());
        assert!(r.check(&p, 0.02).is_err());
    }
}

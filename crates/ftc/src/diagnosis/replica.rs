//! Replicas of the plant's actuators driven by the controller's own commands: the positions
//! that act now, for the nominal valve and turbine flows of the residuals and of the leak
//! estimator. One generic replica: a dead time (a bounded ring buffer of commands) and two
//! first-order lags combined as K·x1 − (K − 1)·x2. The EGR valve is plant
//! `docs/plant-model.md` D6–D7 with the overshoot K_egr of E1 ([`EgrReplica`]); the VGT is D8
//! with one lag (K = 1, both lags equal; [`VgtReplica`]).

use std::marker::PhantomData;

use serde::{Deserialize, Serialize};

/// Largest dead time a replica accepts [s] (the plant's are 0.065 s and 0.04 s).
pub const TAU_D_MAX: f64 = 0.5;

/// Largest command history of a replica: ceil(τ_d,max / Ts,min) + 3 entries (with the declared
/// minimum sample period of [`crate::params::range::SAMPLE_PERIOD`]).
pub const HIST_MAX: usize = 5003;

/// The actuator a replica reproduces: its name and its constants in the plant parameters.
pub trait Actuator {
    /// "EGR" or "VGT" (for messages).
    const NAME: &'static str;
    /// Name of the dead-time parameter.
    const DELAY: &'static str;
    /// Dead time [s].
    fn delay(p: &airpath::Params) -> f64;
    /// The time constants of the two lags with their parameter names, and the gain K of
    /// K·x1 − (K − 1)·x2; Err if a constant is not usable.
    fn lags(p: &airpath::Params) -> Result<([f64; 2], f64), String>;
}

fn time_constant(actuator: &str, name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("the {actuator} actuator time constant {name} must be finite and > 0, got {v}"))
    }
}

/// The EGR valve (plant D6–D7, E1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Egr;

impl Actuator for Egr {
    const NAME: &'static str = "EGR";
    const DELAY: &'static str = "tau_degr";
    fn delay(p: &airpath::Params) -> f64 {
        p.tau_degr
    }
    fn lags(p: &airpath::Params) -> Result<([f64; 2], f64), String> {
        let t1 = time_constant("EGR", "tau_egr1", p.tau_egr1)?;
        let t2 = time_constant("EGR", "tau_egr2", p.tau_egr2)?;
        if !p.K_egr.is_finite() {
            return Err(format!("K_egr must be finite, got {}", p.K_egr));
        }
        Ok(([t1, t2], p.K_egr))
    }
}

/// The VGT (plant D8): one lag.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vgt;

impl Actuator for Vgt {
    const NAME: &'static str = "VGT";
    const DELAY: &'static str = "tau_dvgt";
    fn delay(p: &airpath::Params) -> f64 {
        p.tau_dvgt
    }
    fn lags(p: &airpath::Params) -> Result<([f64; 2], f64), String> {
        let t = time_constant("VGT", "tau_vgt", p.tau_vgt)?;
        Ok(([t, t], 1.0))
    }
}

/// Actuator replica: dead time and two lags.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Replica<A: Actuator> {
    /// Command history (ring buffer, one entry per sample).
    hist: Vec<f64>,
    head: usize,
    x: [f64; 2],
    delay: f64,
    tau: [f64; 2],
    k: f64,
    #[serde(skip)]
    actuator: PhantomData<A>,
}

/// The EGR valve replica.
pub type EgrReplica = Replica<Egr>;
/// The VGT replica.
pub type VgtReplica = Replica<Vgt>;

impl<A: Actuator> Replica<A> {
    /// History length for the dead time `delay` at sample period `h`, or `Err` if it is
    /// outside the bounds ([`TAU_D_MAX`], [`HIST_MAX`]) — never an allocation in proportion to
    /// an unchecked parameter.
    pub fn hist_len(delay: f64, h: f64) -> Result<usize, String> {
        if !(delay.is_finite() && (0.0..=TAU_D_MAX).contains(&delay)) {
            return Err(format!("the {} dead time {} must be in [0, {TAU_D_MAX}] s, got {delay}", A::NAME, A::DELAY));
        }
        let (lo, hi) = crate::params::range::SAMPLE_PERIOD;
        if !(h.is_finite() && h >= lo && h <= hi) {
            return Err(format!("the sample period must be in [{lo}, {hi}] s, got {h}"));
        }
        let n = ((delay / h).ceil() as usize + 3).max(4);
        if n > HIST_MAX {
            return Err(format!("{} replica history of {n} samples exceeds {HIST_MAX}", A::NAME));
        }
        Ok(n)
    }

    /// A replica at rest at `u0` for sample period `h` (history bounded by [`HIST_MAX`]).
    pub fn new(p: &airpath::Params, u0: f64, h: f64) -> Result<Self, String> {
        let n = Self::hist_len(A::delay(p), h)?;
        let (tau, k) = A::lags(p)?;
        Ok(Replica { hist: vec![u0; n], head: 0, x: [u0; 2], delay: A::delay(p), tau, k, actuator: PhantomData })
    }

    /// Checks a deserialized replica against the plant parameters and sample period it must
    /// have been made for: history length and head in range, constants equal, values finite.
    pub fn check(&self, p: &airpath::Params, h: f64) -> Result<(), String> {
        let n = Self::hist_len(A::delay(p), h)?;
        if self.hist.len() != n {
            return Err(format!("{} replica history has {} entries, expected {n}", A::NAME, self.hist.len()));
        }
        if self.head >= n {
            return Err(format!("{} replica head {} is outside its history of {n}", A::NAME, self.head));
        }
        let (tau, k) = A::lags(p)?;
        if (self.delay, self.tau, self.k) != (A::delay(p), tau, k) {
            return Err(format!("{} replica constants differ from the plant parameters", A::NAME));
        }
        if !self.hist.iter().chain(&self.x).all(|v| v.is_finite()) {
            return Err(format!("{} replica state is not finite", A::NAME));
        }
        Ok(())
    }

    /// Records the command of this sample and advances the lags over one sample; returns the
    /// effective position at the start of the next sample.
    pub fn step(&mut self, cmd: f64, h: f64) -> f64 {
        let n = self.hist.len();
        if n == 0 {
            // Unreachable after `new` / `check`; never a division by zero.
            return self.position();
        }
        self.head = (self.head + 1) % n;
        self.hist[self.head] = cmd;
        // Delayed input at the middle of the coming interval: the command of sample
        // k − ceil(d − 0.5).
        let back = ((self.delay / h) - 0.5).ceil().max(0.0) as usize;
        let ud = self.hist[(self.head + n - back.min(n - 1)) % n];
        for (x, tau) in self.x.iter_mut().zip(self.tau) {
            *x += (1.0 - (-h / tau).exp()) * (ud - *x);
        }
        self.position()
    }

    /// Effective position K·x1 − (K − 1)·x2 [%] (x1 for the VGT: K = 1).
    pub fn position(&self) -> f64 {
        self.k * self.x[0] - (self.k - 1.0) * self.x[1]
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
        let mut e = EgrReplica::new(&p, 20.0, 0.01).unwrap();
        let pos: Vec<f64> = (0..100).map(|_| e.step(40.0, 0.01)).collect();
        assert_eq!(pos[4], 20.0, "dead time");
        assert!(pos[8] > 20.0);
        assert!((pos[99] - 40.0).abs() < 0.5);
        assert!(pos.iter().any(|&x| x > 40.0), "overshoot of K_egr");
        let bad = airpath::Params { tau_dvgt: 0.6, ..p.clone() };
        assert!(VgtReplica::new(&bad, 30.0, 0.01).unwrap_err().contains("tau_dvgt"));
        let bad = airpath::Params { tau_egr2: 0.0, ..p };
        assert!(EgrReplica::new(&bad, 30.0, 0.01).unwrap_err().contains("tau_egr2"));
    }

    /// The generic replica reproduces, bit for bit, the two separate replicas it replaced (their
    /// update formulas restated here): EGR with two lags and K_egr, VGT with one lag.
    #[test]
    fn bit_identical_to_the_former_egr_and_vgt_replicas() {
        let p = airpath::Params::default();
        for h in [0.01, 0.005, 0.023] {
            let back = |d: f64| ((d / h) - 0.5).ceil().max(0.0) as usize;
            let mut e = EgrReplica::new(&p, 20.0, h).unwrap();
            let mut v = VgtReplica::new(&p, 30.0, h).unwrap();
            let (ne, nv) = (EgrReplica::hist_len(p.tau_degr, h).unwrap(), VgtReplica::hist_len(p.tau_dvgt, h).unwrap());
            let (mut he, mut hv) = (vec![20.0; ne], vec![30.0; nv]);
            let (mut ke, mut kv) = (0usize, 0usize);
            let (mut x1, mut x2, mut xv) = (20.0f64, 20.0f64, 30.0f64);
            let mut seed = 12345u64;
            for _ in 0..2000 {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let cmd = (seed >> 11) as f64 / (1u64 << 53) as f64 * 100.0;
                ke = (ke + 1) % ne;
                he[ke] = cmd;
                let ud = he[(ke + ne - back(p.tau_degr).min(ne - 1)) % ne];
                x1 += (1.0 - (-h / p.tau_egr1).exp()) * (ud - x1);
                x2 += (1.0 - (-h / p.tau_egr2).exp()) * (ud - x2);
                let want_e = p.K_egr * x1 - (p.K_egr - 1.0) * x2;
                kv = (kv + 1) % nv;
                hv[kv] = cmd;
                let ud = hv[(kv + nv - back(p.tau_dvgt).min(nv - 1)) % nv];
                xv += (1.0 - (-h / p.tau_vgt).exp()) * (ud - xv);
                assert_eq!(e.step(cmd, h).to_bits(), want_e.to_bits());
                assert_eq!(v.step(cmd, h).to_bits(), xv.to_bits());
            }
        }
    }
}

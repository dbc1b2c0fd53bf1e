//! Two-sided CUSUM change detector (Page, "Continuous inspection schemes", Biometrika 41,
//! 1954; the form used is that of `docs/diagnosis.md#change-detection`):
//! g⁺ ← min(g_max, max(0, g⁺ + (r − ν)·h)), g⁻ ← min(g_max, max(0, g⁻ − (r + ν)·h)),
//! alarm while max(g⁺, g⁻) > H. ν (the drift) is the largest residual magnitude accepted as
//! fault-free, H (in residual units × s) how long an excess must last.

use serde::{Deserialize, Serialize};

/// CUSUM state of one residual.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Cusum {
    /// Upper statistic g⁺.
    pub up: f64,
    /// Lower statistic g⁻.
    pub down: f64,
}

impl Cusum {
    /// One sample of residual `r` with drift `nu`, threshold `alarm`, sample period `h`; the
    /// statistics are capped at 2·`alarm` so that an alarm ends within 2·alarm/ν after the
    /// residual returns below ν. Returns whether the alarm is on.
    pub fn update(&mut self, r: f64, nu: f64, alarm: f64, h: f64) -> bool {
        let cap = 2.0 * alarm;
        self.up = (self.up + (r - nu) * h).clamp(0.0, cap);
        self.down = (self.down - (r + nu) * h).clamp(0.0, cap);
        self.alarm(alarm)
    }

    /// Whether the alarm is on for threshold `alarm`.
    pub fn alarm(&self, alarm: f64) -> bool {
        self.up.max(self.down) > alarm
    }

    /// Whether both statistics are zero (no evidence of a change).
    pub fn idle(&self) -> bool {
        self.up == 0.0 && self.down == 0.0
    }

    /// Checks a deserialized state: finite, in [0, 2·alarm].
    pub fn check(&self, alarm: f64) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && (0.0..=2.0 * alarm).contains(&v);
        if ok(self.up) && ok(self.down) {
            Ok(())
        } else {
            Err(format!("CUSUM statistics ({}, {}) outside [0, {}]", self.up, self.down, 2.0 * alarm))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step of 1.5 ν is detected after H/(0.5 ν); a residual at ν never alarms; the alarm
    /// ends after the residual returns to zero.
    #[test]
    fn detects_steps_and_ignores_the_drift() {
        let (nu, hh, h) = (1.0, 0.25, 0.01);
        let mut c = Cusum::default();
        for _ in 0..10_000 {
            assert!(!c.update(0.999, nu, hh, h));
            assert!(!c.update(-0.999, nu, hh, h));
        }
        let mut c = Cusum::default();
        let k = (0..1000).position(|_| c.update(-1.5, nu, hh, h)).unwrap();
        let t = (k + 1) as f64 * h;
        assert!((t - 0.5).abs() < 0.02, "{t}");
        assert!(c.down > 0.0 && c.up == 0.0);
        let k = (0..1000).position(|_| !c.update(0.0, nu, hh, h)).unwrap();
        assert!((k as f64 * h) < 2.0 * hh / nu + 0.02);
        assert!(c.check(hh).is_ok());
        assert!(Cusum { up: f64::NAN, down: 0.0 }.check(hh).is_err());
        assert!(Cusum { up: 1.0, down: 0.0 }.check(hh).is_err());
    }
}

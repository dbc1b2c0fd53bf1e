//! Active test of the actuator paths (docs/diagnosis.md#active-test): a short, bounded command
//! doublet (+A for `half`, −A for `half`) added to an actuator's command when the data cannot
//! tell the path's fault models apart. By docs/diagnosis.md#isolability the flow-gain, leak and
//! stuck models of a path are separable only through a change of the nominal valve flow, and
//! a stuck actuator is not even detectable while its command stays at the stuck position; the
//! doublet is that change, made by the controller itself instead of waited for.
//!
//! A path is probed (i) while it is detected but not isolated (UNKNOWN): a doublet every
//! 2·`half` + `pause`; and, if `still` is finite, (ii) when its acting position (replica) has not
//! moved by `amp` for `still` seconds (a stuck actuator cannot be excluded then). Never while a
//! class of the path or a sensor fault is isolated. The controller clamps the offset into its
//! position and slew-rate limits and never applies it to a held (stuck) actuator.
//!
//! Defaults, by measurement (docs/diagnosis.md#active-test): both paths, 3 % for 1 s each way,
//! only while UNKNOWN, at most two doublets per episode; on the EGR path the doublet is widened
//! (up to 8 %, shifted into the range) where the valve's area function is flat, so that f_egr
//! changes by at least 4 % between its halves (`area_change`: a valve stuck far from the 80 %
//! limit, whose command sits at the limit, is told from a flow-gain fault). Sizing by the
//! information still missing (`info`, [`information_target`]: the smallest amplitude in
//! [`amp`, `info_max`] whose expected likelihood-ratio gain covers what the decision still
//! lacks) isolates the leak faster, but the law answers the larger doublet with a command move
//! of its own (thesis F1 S2 RMS 1.55 % under a Jacobi master, limit 1.5), so it is off. A VGT test of a resting actuator (the
//! `still` trigger), large enough to show a stuck VGT (≈ 5 %), drove the x_egr error to 0.16
//! under PI in fault-free runs, so it stays off; the UNKNOWN-only test never runs without an
//! alarm.

use serde::{Deserialize, Serialize};

/// The shift that keeps a doublet ±`a` around `pos` inside `range` (at a limit: +2A, then 0).
fn shift(a: f64, pos: f64, range: [f64; 2]) -> f64 {
    let c = (range[0] + a - pos).max(0.0) - (pos + a - range[1]).max(0.0);
    if c.is_finite() { c.clamp(-a, a) } else { 0.0 }
}

/// The change of the path residual [kg/s] that a doublet of path `k` must cause to supply the
/// likelihood ratio the decision still lacks, `deficit` = `fit_lr` − the best model's current
/// lead (docs/diagnosis.md#active-test), times the margin `info`: each half of duration T moves
/// the flow-gain model's prediction by ±δ from the leak model's constant, which adds
/// 2(T/h)·δ²/σ² to the difference of the fit errors over both halves; the decision's ratio
/// counts one independent sample per 2τ/h (docs/diagnosis.md#isolation-logic), so the doublet
/// gains (T/τ)·(δ/σ)², and δ = σ·√(deficit·τ/T). NaN without sizing by information on that path
/// or with a non-finite input; 0 once nothing is missing.
pub fn information_target(t: &ProbeTuning, k: usize, deficit: f64, sigma: f64, tau: f64) -> f64 {
    let m = t.info[k.min(1)];
    if m <= 0.0 || !(deficit.is_finite() && sigma.is_finite() && tau.is_finite()) || t.half <= 0.0 {
        return f64::NAN;
    }
    m * sigma * (deficit.max(0.0) * tau / t.half).sqrt()
}

/// The smallest doublet amplitude [%] in [`amp`, `amp_max`] (steps of 0.25 %) whose halves'
/// mean area differs, at the acting position `pos` of path `k` (0 EGR, 1 VGT), (i) by at least
/// `area_change` relative to f(pos) (E2 for the EGR valve, V6 for the VGT): a doublet at a flat
/// part of the area function (the EGR valve at its vertex, 80 %) is widened until the nominal
/// flow really changes; and (ii) with `info` > 0 on the path, so that it changes the residual `r`
/// by `target` ([`information_target`]). A flow-gain fault gives r = Δ·W_nom with W_nom = f(u)·g
/// (E5; V7), so the doublet, shifted into the range, changes it by
/// r·(f(u + A + c) − f(u − A + c))/(2 f(u)); a leak's and a stuck valve's residual are told from
/// the flow-gain model by the same change of W_nom (docs/diagnosis.md#isolability). `amp_max` if
/// none does; NaN without sizing (`info` ≤ 0 and `area_change` ≤ 0 on the path) or with a
/// non-finite position.
pub fn sized_amplitude(plant: &airpath::Params, t: &ProbeTuning, k: usize, pos: f64, r: f64, target: f64) -> f64 {
    let k = k.min(1);
    let by_area = t.area_change[k] > 0.0;
    if !(t.info[k] > 0.0 || by_area) || !pos.is_finite() {
        return f64::NAN;
    }
    // Nothing missing (or no usable residual): the information does not ask for more.
    let by_info = t.info[k] > 0.0 && r.is_finite() && target.is_finite() && target > 0.0;
    let f = |u: f64| if k == 0 { super::residuals::f_egr(plant, u) } else { super::residuals::f_vgt(plant, u) };
    let (lo, hi) = (t.amp[k], t.amp_max[k].max(t.amp[k]));
    let f0 = f(pos).max(1e-9);
    let steps = ((hi - lo) / 0.25).ceil().clamp(0.0, 400.0) as u32;
    for i in 0..=steps {
        let a = (lo + 0.25 * f64::from(i)).min(hi);
        let c = shift(a, pos, t.range[k]);
        let rel = (f(pos + a + c) - f(pos - a + c)).abs() / f0;
        let info_ok = !by_info || a >= t.info_max[k] || r.abs() * rel / 2.0 >= target;
        let area_ok = !by_area || rel >= t.area_change[k];
        if info_ok && area_ok {
            return a;
        }
    }
    hi
}

/// Tuning of the active test (per path: EGR, VGT).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeTuning {
    /// Doublet amplitude [%] (0: no active test on that path).
    pub amp: [f64; 2],
    /// Duration of each half of the doublet [s].
    pub half: f64,
    /// Pause between two doublets while a path is UNKNOWN [s].
    pub pause: f64,
    /// A path whose acting position has stayed within ±`amp` this long is probed [s]
    /// (∞: only when UNKNOWN).
    pub still: [f64; 2],
    /// Most doublets per path and episode (the command settles afterwards even if the path
    /// stays UNKNOWN at a constant operating point).
    pub max_tests: u32,
    /// Sizing by the information still missing, per path (0: off): at the start of each doublet
    /// the amplitude is chosen so that its expected likelihood-ratio gain covers what the
    /// decision still lacks, with this margin on the residual change ([`information_target`],
    /// docs/diagnosis.md#active-test), within [`amp`, `amp_max`].
    pub info: [f64; 2],
    /// Sizing by the valve's area function (0: off): the least relative change of f (E2, V6)
    /// between the doublet's halves, per path; a doublet sized this way is shifted into the
    /// range at a limit.
    pub area_change: [f64; 2],
    /// The first doublet of an episode that is sized (1: every one; 2: the first is `amp`).
    pub sized_from: u32,
    /// Largest amplitude of a sized doublet [%].
    pub amp_max: [f64; 2],
    /// Largest amplitude the information sizing asks for [%] (within `amp_max`, which bounds the
    /// widening by the area change): the law answers a larger doublet with a large command move
    /// of its own (docs/diagnosis.md#active-test).
    pub info_max: [f64; 2],
    /// Command ranges (EGR, VGT) [%]: a doublet that would leave the range is shifted into it
    /// (at a limit: +2A, then 0).
    pub range: [[f64; 2]; 2],
}

impl ProbeTuning {
    /// The defaults (measured: docs/diagnosis.md#active-test): EGR and VGT 3 %, 1 s halves,
    /// 1 s pause, no test of a resting actuator, no sizing by information (its measured variant:
    /// margin 1 within 3–5 % on the EGR path), the EGR doublet widened to a 4 % change of f_egr
    /// (within 3–8 %); `range` is replaced by the controller's command limits
    /// (`Params::diag_tuning`).
    pub const DEFAULT: ProbeTuning = ProbeTuning {
        amp: [3.0, 3.0],
        half: 1.0,
        pause: 1.0,
        still: [f64::INFINITY; 2],
        max_tests: 2,
        info: [0.0, 0.0],
        area_change: [0.04, 0.0],
        sized_from: 1,
        amp_max: [8.0, 8.0],
        info_max: [5.0, 5.0],
        range: [[0.0, 100.0]; 2],
    };

    /// The largest offset a doublet can ask for on path `k` [%] (2 × the largest amplitude:
    /// a doublet shifted into the range at a limit).
    pub fn max_offset(&self, k: usize) -> f64 {
        if self.sized(k) { 2.0 * self.amp[k].max(self.amp_max[k]) } else { self.amp[k] }
    }

    /// Whether the doublets of path `k` are sized (by information or by the area change) and
    /// shifted into the range.
    pub fn sized(&self, k: usize) -> bool {
        self.info[k.min(1)] > 0.0 || self.area_change[k.min(1)] > 0.0
    }
}

/// State of the active test.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// Acting position at the last move of at least `amp` [%].
    anchor: [f64; 2],
    /// Time since that move [s].
    still: [f64; 2],
    /// Time into the running doublet and pause [s] (negative: idle).
    phase: [f64; 2],
    /// Offset to add to the next commands [%].
    offset: [f64; 2],
    /// Doublets started in this episode.
    tests: [u32; 2],
    /// Amplitude and shift of the running doublet [%].
    amp: [f64; 2],
    shift: [f64; 2],
    /// Offset the controller applied to its last commands, after its range and slew-rate
    /// limits [%].
    applied: [f64; 2],
}

impl Probe {
    /// An idle probe with the actuators at `pos`.
    pub fn new(pos: [f64; 2]) -> Self {
        Probe {
            anchor: pos,
            still: [0.0; 2],
            phase: [-1.0; 2],
            offset: [0.0; 2],
            tests: [0; 2],
            amp: [0.0; 2],
            shift: [0.0; 2],
            applied: [0.0; 2],
        }
    }

    /// The offsets the controller applied to its last commands [%].
    pub fn applied(&self) -> [f64; 2] {
        self.applied
    }

    /// Records the offsets applied to this sample's commands (non-finite values count as 0).
    pub fn set_applied(&mut self, a: [f64; 2]) {
        self.applied = a.map(|v| if v.is_finite() { v.clamp(-100.0, 100.0) } else { 0.0 });
    }

    /// The offsets for the next commands (EGR, VGT) [%].
    pub fn offset(&self) -> [f64; 2] {
        self.offset
    }

    /// Checks a deserialized state: finite, timers bounded, offsets within the amplitudes.
    pub fn check(&self, t: &ProbeTuning) -> Result<(), String> {
        let period = 2.0 * t.half + t.pause;
        for k in 0..2 {
            let ok = self.anchor[k].is_finite()
                && self.still[k].is_finite()
                && self.still[k] >= 0.0
                && self.phase[k].is_finite()
                && self.phase[k] <= period + 1.0
                && self.offset[k].is_finite()
                && self.offset[k].abs() <= t.max_offset(k)
                && self.amp[k].is_finite()
                && self.amp[k].abs() <= t.max_offset(k)
                && self.shift[k].is_finite()
                && self.shift[k].abs() <= t.max_offset(k)
                && self.applied[k].is_finite()
                && self.applied[k].abs() <= 100.0
                && self.tests[k] <= t.max_tests;
            if !ok {
                return Err("the diagnosis active-test state is inconsistent".to_string());
            }
        }
        Ok(())
    }

    /// A new episode: the doublet count starts again.
    pub fn new_episode(&mut self) {
        self.tests = [0; 2];
    }

    /// Stops every test (start-up, end of an episode).
    pub fn idle(&mut self, pos: [f64; 2]) {
        *self = Probe { applied: self.applied, ..Probe::new(pos) };
    }

    /// One sample: `pos` the acting positions (replicas), `unknown` whether a path is detected
    /// but not isolated, `allowed` whether a path may be probed at all, `want(k)` the amplitude
    /// that sizing asks for on path `k` (evaluated when a doublet starts, used where the path
    /// is sized; NaN: `amp`). Sets the offsets of the next sample.
    pub fn update(
        &mut self,
        t: &ProbeTuning,
        pos: [f64; 2],
        unknown: [bool; 2],
        allowed: [bool; 2],
        want: impl Fn(usize) -> f64,
        h: f64,
    ) {
        for k in 0..2 {
            if (pos[k] - self.anchor[k]).abs() >= t.amp[k] {
                self.anchor[k] = pos[k];
                self.still[k] = 0.0;
            } else {
                self.still[k] = (self.still[k] + h).min(1e6);
            }
            if !allowed[k] || t.amp[k] <= 0.0 {
                self.phase[k] = -1.0;
                self.offset[k] = 0.0;
                continue;
            }
            if self.phase[k] < 0.0 && self.tests[k] < t.max_tests && (unknown[k] || self.still[k] >= t.still[k]) {
                self.phase[k] = 0.0;
                self.tests[k] += 1;
                let w = if t.sized(k) && self.tests[k] >= t.sized_from { want(k) } else { f64::NAN };
                let a = if !w.is_nan() { w.clamp(t.amp[k], t.amp_max[k].max(t.amp[k])) } else { t.amp[k] };
                // Shifted into the range: at a limit the test moves into the range only.
                self.amp[k] = a;
                self.shift[k] = if t.sized(k) { shift(a, pos[k], t.range[k]) } else { 0.0 };
            }
            if self.phase[k] >= 0.0 {
                let ph = self.phase[k];
                let (a, c) = (self.amp[k], self.shift[k]);
                self.offset[k] = if ph < t.half {
                    a + c
                } else if ph < 2.0 * t.half {
                    -a + c
                } else {
                    0.0
                };
                self.phase[k] += h;
                if self.phase[k] >= 2.0 * t.half + t.pause - 1e-9 {
                    self.phase[k] = -1.0;
                    self.still[k] = 0.0;
                    self.anchor[k] = pos[k];
                }
            } else {
                self.offset[k] = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAN2: fn(usize) -> f64 = |_| f64::NAN;

    #[test]
    fn doublet_when_still_or_unknown_and_never_when_not_allowed() {
        let h = 0.01;
        // The mechanism, with a still trigger on the VGT.
        let t = ProbeTuning {
            amp: [3.0, 5.0],
            half: 0.5,
            pause: 0.5,
            still: [f64::INFINITY, 2.0],
            max_tests: 10,
            ..ProbeTuning::DEFAULT
        };
        let mut p = Probe::new([30.0, 40.0]);
        let mut offs = vec![];
        for _ in 0..400 {
            p.update(&t, [30.0, 40.0], [false, false], [true, true], NAN2, h);
            offs.push(p.offset());
            p.check(&t).unwrap();
        }
        // EGR: only when UNKNOWN; VGT: a doublet after 2 s at rest, zero mean.
        assert!(offs.iter().all(|o| o[0] == 0.0));
        assert!(offs[..199].iter().all(|o| o[1] == 0.0));
        assert_eq!(offs[200][1], 5.0);
        assert_eq!(offs[260][1], -5.0);
        let sum: f64 = offs.iter().map(|o| o[1]).sum();
        assert!(sum.abs() < 5.0 + 1e-9, "{sum}");
        let mut q = Probe::new([30.0, 40.0]);
        q.update(&t, [30.0, 40.0], [true, true], [true, false], NAN2, h);
        assert_eq!(q.offset(), [3.0, 0.0]);
        let mut bad = q;
        bad.offset[0] = 2.0 * t.max_offset(0) + 1.0;
        assert!(bad.check(&t).is_err());
        // The defaults: both paths, only while UNKNOWN.
        let d = ProbeTuning::DEFAULT;
        let mut q = Probe::new([30.0, 40.0]);
        let mut seen = [false; 2];
        for k in 0..1000 {
            q.update(&d, [30.0, 40.0], [k >= 500, k >= 500], [true, true], NAN2, h);
            let o = q.offset();
            assert!(k >= 500 || o == [0.0, 0.0]);
            seen[0] |= o[0] != 0.0;
            seen[1] |= o[1] != 0.0;
        }
        assert_eq!(seen, [true, true]);
        // At most two doublets of 3 s per episode: 2 s of +A in 500 samples of UNKNOWN.
        let mut q = Probe::new([30.0, 40.0]);
        let plus = (0..2000)
            .filter(|_| {
                q.update(&d, [30.0, 40.0], [true, true], [true, true], NAN2, h);
                q.offset()[0] > 0.0
            })
            .count();
        assert_eq!(plus, 200);
        q.new_episode();
        q.update(&d, [30.0, 40.0], [true, true], [true, true], NAN2, h);
        assert_eq!(q.offset()[0], 3.0);
        q.set_applied([f64::NAN, 1e9]);
        assert_eq!(q.applied(), [0.0, 100.0]);
    }

    /// Sizing by the area function: at the EGR valve's vertex (the 80 % limit, where f_egr is
    /// flat) the doublet grows until f changes by `area_change` and is shifted into the range
    /// (0, then −2A); on the slope of f the fixed amplitude already does (3 %).
    #[test]
    fn doublet_widened_where_the_area_function_is_flat() {
        let plant = airpath::Params::default();
        let t = ProbeTuning { area_change: [0.04, 0.0], range: [[0.0, 80.0], [20.0, 100.0]], ..ProbeTuning::DEFAULT };
        let f = |u: f64| crate::diagnosis::residuals::f_egr(&plant, u);
        assert_eq!(sized_amplitude(&plant, &t, 0, 30.0, f64::NAN, f64::NAN), 3.0);
        let a = sized_amplitude(&plant, &t, 0, 80.0, f64::NAN, f64::NAN);
        assert!(a > 3.0 && a <= 8.0, "{a}");
        assert!((f(80.0) - f(80.0 - 2.0 * a)) / f(80.0) >= 0.04, "{a}");
        assert!((f(80.0) - f(80.0 - 2.0 * (a - 0.25))) / f(80.0) < 0.04, "{a}");
        // Not sized on the VGT path (area_change 0 there) and not without a position.
        assert!(sized_amplitude(&plant, &t, 1, 50.0, 0.01, 0.001).is_nan());
        assert!(sized_amplitude(&plant, &t, 0, f64::NAN, 0.01, 0.001).is_nan());
        // The doublet at the limit: 0 (the +A half shifted to the limit), then −2A; never above.
        let mut p = Probe::new([80.0, 40.0]);
        let mut offs = vec![];
        for _ in 0..300 {
            p.update(&t, [80.0, 40.0], [true, false], [true, false], |_| a, 0.01);
            p.check(&t).unwrap();
            offs.push(p.offset()[0]);
        }
        assert!(offs.iter().all(|o| (-2.0 * a - 1e-12..=1e-12).contains(o)), "{offs:?}");
        assert_eq!(offs[150], -2.0 * a);
    }

    /// Sizing by information: a small residual asks for a larger doublet than a large one,
    /// within [amp, amp_max]; the chosen amplitude meets the target where it can; off without
    /// `info` on the path; the target is the residual change whose likelihood-ratio gain
    /// (T/τ)(δ/σ)² covers the deficit, and 0 (the fixed amplitude) once nothing is missing; a
    /// doublet at a range limit is shifted into the range (+2A, then 0).
    #[test]
    fn doublet_sized_by_information_and_shifted_into_the_range() {
        let plant = airpath::Params::default();
        let t = ProbeTuning {
            info: [1.0, 1.0],
            area_change: [0.0; 2],
            amp_max: [8.0, 8.0],
            info_max: [8.0, 8.0],
            range: [[0.0, 80.0], [20.0, 100.0]],
            ..ProbeTuning::DEFAULT
        };
        let (sigma, tau) = (0.0008, 0.2);
        // A deficit of 20 with T = 1 s, τ = 0.2 s: δ = σ √(20 · 0.2) = 2σ.
        let target = information_target(&t, 0, 20.0, sigma, tau);
        assert!((target - 2.0 * sigma).abs() < 1e-15, "{target}");
        let gain = t.half / tau * (target / sigma).powi(2);
        assert!((gain - 20.0).abs() < 1e-9, "{gain}");
        assert_eq!(information_target(&t, 0, -3.0, sigma, tau), 0.0, "nothing missing");
        assert!(information_target(&ProbeTuning { info: [0.0, 1.0], ..t }, 0, 20.0, sigma, tau).is_nan());
        assert!(information_target(&t, 0, f64::NAN, sigma, tau).is_nan());
        let small = sized_amplitude(&plant, &t, 0, 30.0, 0.004, target);
        let large = sized_amplitude(&plant, &t, 0, 30.0, 0.04, target);
        assert!(small > large && (3.0..=8.0).contains(&small) && (3.0..=8.0).contains(&large), "{small} {large}");
        let f = |u: f64| crate::diagnosis::residuals::f_egr(&plant, u);
        let change = |a: f64, r: f64| r * (f(30.0 + a) - f(30.0 - a)).abs() / (2.0 * f(30.0));
        if large > 3.0 {
            assert!(change(large, 0.04) >= target && change(large - 0.25, 0.04) < target);
        }
        if small < 8.0 {
            assert!(change(small, 0.004) >= target);
        }
        // Less missing, a smaller doublet; nothing missing, the fixed amplitude.
        let more = sized_amplitude(&plant, &t, 0, 30.0, 0.02, target);
        let less = sized_amplitude(&plant, &t, 0, 30.0, 0.02, information_target(&t, 0, 5.0, sigma, tau));
        assert!(less < more && more < 8.0, "{less} {more}");
        assert_eq!(sized_amplitude(&plant, &t, 0, 30.0, 0.004, 0.0), 3.0);
        // The information sizing asks for at most `info_max`.
        let capped = ProbeTuning { info_max: [5.0, 5.0], ..t };
        assert_eq!(sized_amplitude(&plant, &capped, 0, 30.0, 0.004, target), small.min(5.0));
        assert_eq!(sized_amplitude(&plant, &capped, 0, 30.0, 0.04, target), large.min(5.0));
        let off = ProbeTuning { info: [0.0; 2], ..t };
        assert!(sized_amplitude(&plant, &off, 0, 30.0, 0.004, target).is_nan());
        assert!(sized_amplitude(&plant, &t, 1, f64::NAN, 0.004, target).is_nan());
        // The VGT at its lower limit (20 %): the doublet is +2A, then 0, never below the range.
        let mut p = Probe::new([30.0, 20.0]);
        let mut offs = vec![];
        for _ in 0..300 {
            p.update(&t, [30.0, 20.0], [false, true], [false, true], |_| 4.0, 0.01);
            p.check(&t).unwrap();
            offs.push(p.offset()[1]);
        }
        assert!(offs.iter().all(|o| (0.0..=8.0).contains(o)), "{offs:?}");
        assert_eq!(offs[0], 8.0);
        assert_eq!(offs[150], 0.0);
    }
}

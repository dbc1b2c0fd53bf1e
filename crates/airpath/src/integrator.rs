//! Classical fixed-step Runge–Kutta 4 (docs/plant-model.md#integration; Hairer, Nørsett & Wanner, *Solving
//! Ordinary Differential Equations I*, §II.1, the "classical Runge–Kutta method").

use nalgebra::SVector;

/// One classical RK4 step of size `h` for ẋ = f(x) (autonomous: time-varying inputs are held
/// constant over the step by the caller).
pub fn rk4_step<const N: usize>(
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let k1 = f(x);
    rk4_step_from_k1(f, x, &k1, h)
}

/// RK4 step when the first stage k1 = f(x) is already known (the plant evaluates it itself,
/// since that evaluation also yields the outputs and the next memory, docs/plant-model.md#memory-semantics).
pub fn rk4_step_from_k1<const N: usize>(
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let h2 = 0.5 * h;
    let k2 = f(&(x + k1 * h2));
    let k3 = f(&(x + k2 * h2));
    let k4 = f(&(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn error(h: f64) -> f64 {
        // dx/dt = -k x on [0, 1], exact solution exp(-k t).
        let k = 1.0;
        let n = (1.0 / h).round() as usize;
        let mut x = SVector::<f64, 1>::new(1.0);
        for _ in 0..n {
            x = rk4_step(|v| v * -k, &x, h);
        }
        (x[0] - (-k).exp()).abs()
    }

    #[test]
    fn fourth_order_convergence() {
        let (e1, e2, e3) = (error(0.1), error(0.05), error(0.025));
        let (r1, r2) = (e1 / e2, e2 / e3);
        assert!((14.0..18.0).contains(&r1), "ratio {r1}");
        assert!((15.0..17.0).contains(&r2), "ratio {r2}");
    }

    #[test]
    fn harmonic_oscillator_and_k1_variant_agree() {
        let f = |v: &Vector2<f64>| Vector2::new(v[1], -v[0]);
        let x = Vector2::new(1.0, 0.0);
        let a = rk4_step(f, &x, 0.01);
        let b = rk4_step_from_k1(f, &x, &f(&x), 0.01);
        assert_eq!(a, b);
        let mut y = x;
        for _ in 0..500 {
            y = rk4_step(f, &y, 0.01);
        }
        assert!((y[0] - 5.0f64.cos()).abs() < 1e-9 && (y[1] + 5.0f64.sin()).abs() < 1e-9);
    }
}

//! Stage 1, measurement conditioning: the safety clamps of
//! docs/controller.md#measurement-clamps and the virtual sensor of an isolated sensor bias
//! (docs/diagnosis.md#fault-tolerant-control).

use airpath::Params as PlantParams;

use super::{Controller, Measurements};
use crate::model::{N_E_RANGE, Operating, P_EM_MIN_REL, P_IM_MIN_REL};

/// Measured signals after the safety clamps of docs/controller.md#measurement-clamps.
pub(super) fn sanitise(pp: &PlantParams, y: &Measurements) -> Operating {
    Operating {
        n_e: y.n_e.clamp(N_E_RANGE.0, N_E_RANGE.1),
        u_delta: y.u_delta.clamp(1.0, 250.0),
        p_im: y.p_im.max(P_IM_MIN_REL * pp.p_amb),
        p_em: y.p_em.max(P_EM_MIN_REL * pp.p_amb),
        W_c: y.W_c.max(1e-3),
        omega_t: y.omega_t.max(500.0),
        T_em: y.T_em.clamp(300.0, 1500.0),
    }
}

impl Controller {
    /// The clamped raw measurements (what the diagnosis sees), the operating point of the
    /// control law: with `diag_ftc`, an isolated sensor bias is removed from that measurement
    /// (virtual sensor, docs/diagnosis.md#fault-tolerant-control), and the law's p_im without the
    /// ambient clamp (bounded to [0.2 p_amb, the clamped value]) for the smoke limit's cylinder
    /// flow: below ambient (after a speed step at low boost) the clamp would overstate the air.
    pub(super) fn condition(&self, y: &Measurements) -> (Operating, Operating, f64) {
        let pp = &self.plant;
        let op_raw = sanitise(pp, y);
        let (op, p_im) = if self.p.diag_ftc {
            let v = crate::diagnosis::virtual_sensor(self.diag.output(), y);
            (sanitise(pp, &v), v.p_im)
        } else {
            (op_raw, y.p_im)
        };
        let p_im_air = if p_im.is_finite() { p_im.clamp(0.2 * pp.p_amb, op.p_im) } else { op.p_im };
        (op_raw, op, p_im_air)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every signal is clamped into the range the model formulas accept, NaN-free inputs stay
    /// inside, and values inside the ranges pass unchanged.
    #[test]
    fn sanitise_clamps_to_the_model_ranges() {
        let pp = PlantParams::default();
        let y = Measurements::default();
        let op = sanitise(&pp, &y);
        assert_eq!((op.n_e, op.u_delta, op.p_im, op.p_em, op.W_c), (y.n_e, y.u_delta, y.p_im, y.p_em, y.W_c));
        assert_eq!((op.omega_t, op.T_em), (y.omega_t, y.T_em));
        let low =
            Measurements { n_e: 0.0, u_delta: -5.0, p_im: 0.0, p_em: 0.0, W_c: -1.0, omega_t: 0.0, T_em: 0.0, ..y };
        let op = sanitise(&pp, &low);
        assert_eq!((op.n_e, op.u_delta, op.W_c, op.omega_t, op.T_em), (500.0, 1.0, 1e-3, 500.0, 300.0));
        assert_eq!((op.p_im, op.p_em), (1.005 * pp.p_amb, 1.001 * pp.p_amb));
        let high = Measurements { n_e: 9e3, u_delta: 900.0, T_em: 9e3, ..y };
        let op = sanitise(&pp, &high);
        assert_eq!((op.n_e, op.u_delta, op.T_em), (2000.0, 250.0, 1500.0));
    }

    /// Without an isolated sensor fault the control law sees the raw measurements; with
    /// `diag_ftc` off it always does.
    #[test]
    fn condition_is_the_raw_operating_point_without_an_isolated_sensor_fault() {
        for diag_ftc in [true, false] {
            let p = crate::params::Params { diag_ftc, ..Default::default() };
            let c = Controller::new(p, PlantParams::default()).unwrap();
            let (raw, op, _) = c.condition(&Measurements::default());
            assert_eq!(raw, op);
        }
    }
}

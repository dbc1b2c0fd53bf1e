//! Directional anti-windup (docs/controller.md#anti-windup).
//!
//! * **Priority reallocation**: if the EGR saturates, the VGT serves the p_em row alone (with
//!   the EGR flow that the saturated valve really gives); if only the VGT saturates, the EGR
//!   serves the W_c row (done in [`crate::controller`]).
//! * **Directional conditional integration**: the integrator of a saturated actuator's row may
//!   only move in the direction that brings the actuator out of saturation. With
//!   Gn⁻¹ = (1/det)[[−k2, −b], [k2, −a]]/… both diagonal sensitivities ∂U_i/∂v_i are negative, so
//!   leaving an upper limit needs v_i to increase and leaving a lower limit needs v_i to
//!   decrease. Plain freezing and back-calculation of both rows dead-locked in the prototype.

/// The integrator rate allowed for row `i`: `zdot` if it moves v_i towards leaving saturation
/// (or the actuator is not saturated), else 0. `sat` is −1/0/+1 (low/none/high) and
/// `dv_dz` the sign of ∂v_i/∂z_i of the law (+1 for STA/VGSTA/PI, −1 for the ISM integral).
#[inline]
pub fn directional(zdot: f64, sat: i8, dv_dz: f64) -> f64 {
    if sat == 0 || zdot * dv_dz * sat as f64 >= 0.0 { zdot } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_direction_out_of_saturation_integrates() {
        // EGR demand above the upper limit: v1 must increase (z up for STA).
        assert_eq!(directional(1.0, 1, 1.0), 1.0);
        assert_eq!(directional(-1.0, 1, 1.0), 0.0);
        // Lower limit: only decreasing v.
        assert_eq!(directional(-1.0, -1, 1.0), -1.0);
        assert_eq!(directional(1.0, -1, 1.0), 0.0);
        // ISM: v decreases with z_I.
        assert_eq!(directional(1.0, 1, -1.0), 0.0);
        assert_eq!(directional(-1.0, 1, -1.0), -1.0);
        // Not saturated: anything.
        assert_eq!(directional(-5.0, 0, 1.0), -5.0);
    }
}

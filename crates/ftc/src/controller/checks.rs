//! The checks around the samples: the plant parameters the controller is built on
//! ([`check_plant`]), the re-validation of a deserialized state ([`Controller::revalidate`]) and
//! the post-sample finiteness check ([`Controller::check_finite`]).

use airpath::Params as PlantParams;

use super::Controller;
use crate::model::ModelConsts;
use crate::setpoint::Transform;

/// Checks the plant parameters the controller is built on: [`PlantParams::validate`] and
/// what the controller's own formulas need beyond it (BSR_opt > 0 for the η_tm clamp of
/// plant V3, an EGR dead time of at most [`crate::fdi::TAU_DEGR_MAX`] for the bounded replica).
pub fn check_plant(plant: &PlantParams) -> Result<(), String> {
    plant.validate()?;
    if plant.BSR_opt.is_nan() || plant.BSR_opt <= 0.0 {
        return Err(format!("plant parameter BSR_opt must be > 0, got {}", plant.BSR_opt));
    }
    crate::fdi::EgrReplica::hist_len(plant.tau_degr, crate::params::range::SAMPLE_PERIOD.1)?;
    crate::diagnosis::replica::VgtReplica::hist_len(plant.tau_dvgt, crate::params::range::SAMPLE_PERIOD.1).map(|_| ())
}

impl Controller {
    /// Re-checks a controller deserialized from outside bytes (an FMU state) as completely as
    /// parameters are checked: the parameters by [`crate::params::Params::validate`], the plant parameters by
    /// [`check_plant`], the constants derived from them recomputed instead of trusted, and every
    /// invariant the sample relies on: the replica history length and head, every float
    /// finite, Δ̂ inside its projection, timers ≥ 0, saturation sides in {−1, 0, 1}, positive
    /// warm-start values and previous targets (divisors).
    pub fn revalidate(&mut self) -> Result<(), String> {
        self.p.validate()?;
        check_plant(&self.plant)?;
        self.consts = ModelConsts::new(&self.plant);
        self.transform = Transform::new(&self.plant);
        self.replica.check(&self.plant, self.p.sample_period)?;
        self.leak.check()?;
        self.det.check()?;
        self.diag.check(&self.plant, self.p.sample_period, &self.p.diag_tuning())?;
        self.check_finite()?;
        if self.out.diagnosis_code != fmi2::FmiEnum::code(self.out.diagnosis) {
            return Err(format!(
                "diagnosis_code {} does not match diagnosis {:?}",
                self.out.diagnosis_code, self.out.diagnosis
            ));
        }
        for d in self.delta {
            if !(self.p.delta_min..=self.p.delta_max).contains(&d) {
                return Err(format!(
                    "fault estimate {d} is outside its projection [{}, {}]",
                    self.p.delta_min, self.p.delta_max
                ));
            }
        }
        if !self.prev_sat.iter().all(|s| (-1..=1).contains(s)) {
            return Err(format!("saturation sides {:?} are not in {{-1, 0, 1}}", self.prev_sat));
        }
        let w = &self.warm;
        if !(w.p_im > 0.0 && w.p_em > 0.0 && w.omega_t > 0.0 && (0.0..=1.0).contains(&w.x_r) && w.t_1 > 0.0) {
            return Err(format!("the set-point warm start {w:?} is not physical"));
        }
        if self.started
            && !(self.prev_raw.W_c > 0.0
                && self.prev_raw.p_em > 0.0
                && self.filt.y[0] > 0.0
                && self.filt.y[1] > 0.0
                && self.omega_f > 0.0)
        {
            return Err("the previous set-points are not positive".to_string());
        }
        if self.started != (self.out.samples > 0) {
            return Err(format!("started = {} does not match {} samples taken", self.started, self.out.samples));
        }
        if self.adapting && !self.started {
            return Err("the estimates adapt before the first sample".to_string());
        }
        self.o2.check(&self.plant, self.started)?;
        self.est.check(self.started, super::estimate::hold_samples(&self.p))?;
        if !(0.0..=crate::smoke::U_DELTA_MAX_CAP).contains(&self.out.u_delta_max) {
            return Err(format!(
                "smoke limit u_delta_max = {} is outside [0, {}]",
                self.out.u_delta_max,
                crate::smoke::U_DELTA_MAX_CAP
            ));
        }
        Ok(())
    }

    /// `Err` naming the first internal value (state or output) that is not finite; checked by
    /// the FMU after every sample, so that a non-finite state never hides behind finite
    /// (clamped) commands.
    pub fn check_finite(&self) -> Result<(), String> {
        let o = &self.out;
        let f = &self.filt;
        let r = &self.prev_raw;
        let named: [(&str, f64); 54] = [
            ("u_egr", o.u_egr),
            ("u_vgt", o.u_vgt),
            ("lambda_O_ref", o.lambda_O_ref),
            ("x_egr_ref", o.x_egr_ref),
            ("W_c_ref", o.W_c_ref),
            ("p_im_ref", o.p_im_ref),
            ("p_em_ref", o.p_em_ref),
            ("W_c_ref_raw", o.W_c_ref_raw),
            ("p_em_ref_raw", o.p_em_ref_raw),
            ("S_1", o.S_1),
            ("S_2", o.S_2),
            ("s1", o.s1),
            ("s2", o.s2),
            ("W_egr_dem", o.W_egr_dem),
            ("W_t_dem", o.W_t_dem),
            ("W_egr_cmd", o.W_egr_cmd),
            ("W_t_cmd", o.W_t_cmd),
            ("Delta_hat_egr", o.Delta_hat_egr),
            ("Delta_hat_vgt", o.Delta_hat_vgt),
            ("leak_hat_egr", o.leak_hat_egr),
            ("W_egr_meas", o.W_egr_meas),
            ("W_egr_nom_act", o.W_egr_nom_act),
            ("leak_delta_ls", o.leak_delta_ls),
            ("z1", o.z1),
            ("z2", o.z2),
            ("v1", o.v1),
            ("v2", o.v2),
            ("eta_cmt", o.eta_cmt),
            ("eta_cmt_ref", o.eta_cmt_ref),
            ("a", o.a),
            ("b", o.b),
            ("k1_1", o.k1_1),
            ("k1_2", o.k1_2),
            ("integrator z[0]", self.z[0]),
            ("integrator z[1]", self.z[1]),
            ("estimate Delta[0]", self.delta[0]),
            ("estimate Delta[1]", self.delta[1]),
            ("operating-point filter n_e", self.op_f[0]),
            ("operating-point filter u_delta", self.op_f[1]),
            ("prefiltered turbo speed", self.omega_f),
            ("last set-point step time", self.last_step),
            ("previous EGR position", self.prev_egr_pos),
            ("previous n_e", self.prev_n_e),
            ("previous u_delta", self.prev_u_delta),
            ("EGR replica position", self.replica.position()),
            ("u_delta_max", o.u_delta_max),
            ("oxygen observer X_Oim", self.o2.x_oim),
            ("oxygen observer X_Oem", self.o2.x_oem),
            ("oxygen observer X_Oim one sample ahead", self.o2.x_oim_next),
            ("air priority lowest deficit", self.air.d_min),
            ("air priority time of the lowest deficit", self.air.t_min),
            ("air priority start", self.air.t_arm),
            ("air priority release", self.air.t_rel),
            ("air priority landing EGR flow", self.air.w_land),
        ];
        if let Some((n, v)) = named.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("{n} = {v} is not finite"));
        }
        let w = &self.warm;
        let rest = f.y.iter().chain(f.dy.iter()).chain([
            &r.lambda_O,
            &r.x_egr,
            &r.W_c,
            &r.W_egr,
            &r.W_t,
            &r.p_im,
            &r.p_em,
            &r.eta_cmt,
            &r.T_em,
            &r.omega_t,
        ]);
        if !rest.chain([&w.p_im, &w.p_em, &w.omega_t, &w.x_r, &w.t_1]).all(|v| v.is_finite()) {
            return Err("a set-point prefilter, target or warm-start value is not finite".to_string());
        }
        if !(o.sensor_bias_hat.is_finite() && o.diag_r.iter().all(|v| v.is_finite())) {
            return Err("a diagnosis output is not finite".to_string());
        }
        self.diag.check(&self.plant, self.p.sample_period, &self.p.diag_tuning())?;
        self.est.check_finite()?;
        self.leak.check()
    }

    /// Test hook: makes the row-2 integrator non-finite (as denormal scales did, issue 7).
    #[cfg(test)]
    pub(crate) fn poison_integrator(&mut self) {
        self.z[1] = f64::NAN;
    }
}

#[cfg(test)]
mod tests {
    use super::super::Measurements;
    use super::*;
    use crate::diagnosis::Class;
    use crate::params::Params;

    /// A controller after 50 samples on the default measurements.
    fn sampled() -> Controller {
        let mut c = Controller::new(Params::default(), PlantParams::default()).unwrap();
        let y = Measurements::default();
        for k in 0..50 {
            c.step(k as f64 * 0.01, &y);
        }
        c.revalidate().unwrap();
        c
    }

    /// The fields of the smoke limit and start-up adaptation (issue 9) are checked like the
    /// others when a state is restored.
    #[test]
    fn revalidate_checks_the_smoke_observer_and_adaptation_fields() {
        type Corrupt = fn(&mut Controller);
        let cases: [(&str, Corrupt); 7] = [
            ("X_Oim", |c| c.o2.x_oim = f64::NAN),
            ("X_Oem", |c| c.o2.x_oem = 0.9),
            ("one sample ahead", |c| c.o2.x_oim_next = -0.1),
            ("primed", |c| c.o2.primed = false),
            ("u_delta_max", |c| c.out.u_delta_max = 1e300),
            ("u_delta_max", |c| c.out.u_delta_max = f64::NAN),
            ("adapt", |c| {
                c.started = false;
                c.out.samples = 0;
                c.o2.primed = false;
                c.adapting = true;
            }),
        ];
        for (want, corrupt) in cases {
            let mut c = sampled();
            corrupt(&mut c);
            let e = c.revalidate().unwrap_err();
            assert!(e.contains(want), "{want}: {e}");
        }
        // A fresh controller (nothing sampled, observer not primed) is valid.
        Controller::new(Params::default(), PlantParams::default()).unwrap().revalidate().unwrap();
    }

    /// The law-path observer's state (docs/controller.md#law-path-observer) is checked when a
    /// state is restored and after every sample.
    #[test]
    fn revalidate_checks_the_law_path_observer() {
        type Corrupt = fn(&mut Controller);
        let cases: [(&str, Corrupt); 6] = [
            ("not finite", |c| c.est.x[2] = f64::NAN),
            ("bound", |c| c.est.b[2] = 1e3),
            ("not finite", |c| c.est.b[1] = f64::INFINITY),
            ("not finite", |c| c.est.rate[0] = f64::NAN),
            ("not positive", |c| c.est.x[0] = -1.0),
            ("primed", |c| c.est.primed = false),
        ];
        for (want, corrupt) in cases {
            let mut c = sampled();
            corrupt(&mut c);
            let e = c.revalidate().unwrap_err();
            assert!(e.contains(want), "{want}: {e}");
        }
        let mut c = sampled();
        c.est.b[0] = f64::NAN;
        assert!(c.check_finite().unwrap_err().contains("law-path observer"));
    }

    /// The diagnosis Enumeration is an item (1 = NONE) already before the first sample, and a
    /// restored state with an inconsistent code is refused.
    #[test]
    fn diagnosis_code_is_an_item_before_the_first_sample() {
        let c = Controller::new(Params::default(), PlantParams::default()).unwrap();
        assert_eq!(c.output().diagnosis_code, 1);
        let mut c = sampled();
        assert_eq!(c.output().diagnosis, Class::NONE);
        c.out.diagnosis_code = 0;
        assert!(c.revalidate().unwrap_err().contains("diagnosis_code"));
    }

    /// A non-finite observer state after a sample is reported by the post-sample check.
    #[test]
    fn check_finite_covers_the_smoke_observer() {
        let mut c = sampled();
        c.o2.x_oem = f64::INFINITY;
        assert!(c.check_finite().unwrap_err().contains("X_Oem"));
    }
}

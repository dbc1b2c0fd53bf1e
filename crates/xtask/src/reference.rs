//! Reference results of the FMUs (FMI-LS-REF, `extra/org.fmi-standard.fmi-ls-ref/`), computed at
//! packaging time through the safe FMI state machine of the plumbing (`fmi2::Instance`, the same
//! code the exported C functions call), with the call sequence and recording convention of
//! fmpy's co-simulation loop: inputs of t_k set, `doStep(t_k, h)`, outputs recorded at t_k+1.
//!
//! * `DieselAirPath`: the first VGT step test of the simulation protocol that comes with the
//!   authors' Simulink model (`runSimEngine.m`, Wahlström & Eriksson 2011): n_e 1500 rpm,
//!   u_δ 110 mg/cycle, u_egr 80 %, u_vgt 75 → 65 % at t = 1 s, from the steady state;
//! * `AirPathFTC`: an excerpt of a closed loop with the plant (controller first, 10 ms): the
//!   controller's inputs as it received them and its outputs, with an EGR flow fault of +10 % at
//!   t = 4 s and a fuel step 120 → 160 mg/cycle at t = 10 s.

use fmi2::{Causality, Instance, Kind, Logger, Slave};

/// A time series: column names (the first is `time`) and rows.
pub struct Series {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Series {
    fn new(names: &[&str]) -> Self {
        let mut v = vec!["time".to_string()];
        v.extend(names.iter().map(|s| s.to_string()));
        Series { names: v, rows: Vec::new() }
    }

    /// CSV in the convention of the FMI cross-check and fmpy: comma separated, a header of quoted
    /// variable names, one row per instant; numbers in the shortest form that reads back exactly.
    pub fn csv(&self) -> String {
        let mut s = self.names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(",");
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(","));
            s.push('\n');
        }
        s
    }

    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// Shortest text that reads back to the same f64 (exponent form outside 1e-4 ..= 1e16).
fn fmt(x: f64) -> String {
    format!("{x:?}")
}

/// One FMU instance driven like an importer would, through the plumbing's safe API.
struct Sim<T: Slave> {
    inst: Instance<T>,
}

impl<T: Slave> Sim<T> {
    fn new(stop: f64) -> Result<Self, String> {
        let guid = fmi2::guid::<T>();
        let mut inst = Instance::<T>::new(Logger::silent(), Some(&guid), None)?;
        inst.setup_experiment(None, 0.0, Some(stop)).map_err(|e| format!("setupExperiment: {e:?}"))?;
        Ok(Sim { inst })
    }

    fn set(&mut self, values: &[(&str, f64)]) -> Result<(), String> {
        for (name, x) in values {
            let v = T::variables().iter().find(|v| v.name == *name).ok_or_else(|| format!("no variable {name}"))?;
            let r = match v.kind {
                Kind::Real { .. } => self.inst.set_real(&[v.vr], &[*x]),
                Kind::Boolean { .. } => self.inst.set_boolean(&[v.vr], &[*x != 0.0]),
                _ => self.inst.set_integer(&[v.vr], &[*x as i32]),
            };
            r.map_err(|e| format!("setting {name} = {x}: {e:?}"))?;
        }
        Ok(())
    }

    fn get(&mut self, names: &[&str]) -> Result<Vec<f64>, String> {
        let mut out = Vec::with_capacity(names.len());
        for name in names {
            let v = T::variables().iter().find(|v| v.name == *name).ok_or_else(|| format!("no variable {name}"))?;
            let x = match v.kind {
                Kind::Real { .. } => {
                    let mut x = [0.0];
                    self.inst.get_real(&[v.vr], &mut x).map_err(|e| format!("getReal {name}: {e:?}"))?;
                    x[0]
                }
                Kind::Boolean { .. } => {
                    let mut b = [false];
                    self.inst.get_boolean(&[v.vr], &mut b).map_err(|e| format!("getBoolean {name}: {e:?}"))?;
                    f64::from(u8::from(b[0]))
                }
                _ => {
                    let mut k = [0];
                    self.inst.get_integer(&[v.vr], &mut k).map_err(|e| format!("getInteger {name}: {e:?}"))?;
                    f64::from(k[0])
                }
            };
            if !x.is_finite() {
                return Err(format!("{name} = {x}"));
            }
            out.push(x);
        }
        Ok(out)
    }

    fn enter_init(&mut self) -> Result<(), String> {
        self.inst.enter_initialization_mode().map(|_| ()).map_err(|e| format!("enterInitializationMode: {e:?}"))
    }

    fn exit_init(&mut self) -> Result<(), String> {
        self.inst.exit_initialization_mode().map(|_| ()).map_err(|e| format!("exitInitializationMode: {e:?}"))
    }

    fn step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.inst.do_step(t, h).map(|_| ()).map_err(|e| format!("doStep at t = {t}: {e:?}"))
    }
}

/// One experiment of an FMU: its inputs (stimuli) and its reference outputs.
pub struct Experiment {
    pub name: &'static str,
    pub description: &'static str,
    pub stop: f64,
    pub step: f64,
    pub stimuli: Series,
    pub reference: Series,
}

pub const PLANT_INPUTS: [&str; 4] = ["n_e", "u_delta", "u_egr", "u_vgt"];
/// The outputs of an FMU, in table order: the columns of its reference results.
pub fn outputs<T: Slave>() -> Vec<&'static str> {
    T::variables().iter().filter(|v| v.causality == Causality::Output).map(|v| v.name).collect()
}
const H: f64 = 0.01;

/// The plant's published VGT step test (case 1 of the authors' `runSimEngine.m`).
pub fn plant_vgt_step() -> Result<Experiment, String> {
    use airpath::fmu::DieselAirPath;
    let (stop, t_step) = (10.0, 1.0);
    let n = (stop / H).round() as usize;
    let k_step = (t_step / H).round() as usize;
    let u = |k: usize| [1500.0, 110.0, 80.0, if k >= k_step { 65.0 } else { 75.0 }];
    let mut stimuli = Series::new(&PLANT_INPUTS);
    for (t, k) in [(0.0, 0), (t_step, 0), (t_step, k_step), (stop, n)] {
        stimuli.rows.push([vec![t], u(k).to_vec()].concat());
    }
    let mut sim = Sim::<DieselAirPath>::new(stop)?;
    let inputs = |k| PLANT_INPUTS.iter().copied().zip(u(k)).collect::<Vec<_>>();
    sim.set(&inputs(0))?;
    sim.enter_init()?;
    sim.exit_init()?;
    let plant_outputs = outputs::<DieselAirPath>();
    let mut reference = Series::new(&plant_outputs);
    reference.rows.push([vec![0.0], sim.get(&plant_outputs)?].concat());
    for k in 0..n {
        let t = k as f64 * H;
        sim.set(&inputs(k))?;
        sim.step(t, H)?;
        reference.rows.push([vec![(k + 1) as f64 * H], sim.get(&plant_outputs)?].concat());
    }
    Ok(Experiment {
        name: "VGT step",
        description: "VGT step test of the Wahlstrom & Eriksson (2011) model's simulation protocol (runSimEngine.m, case 1): n_e 1500 rpm, u_delta 110 mg/cycle, u_egr 80 %, u_vgt 75 -> 65 % at t = 1 s",
        stop,
        step: H,
        stimuli,
        reference,
    })
}

pub const CTRL_INPUTS: [&str; 7] = ["n_e", "u_delta", "p_im", "p_em", "W_c", "omega_t", "T_em"];
const PLANT_TO_CTRL: [&str; 5] = ["p_im", "p_em", "W_c", "omega_t", "T_em"];

/// The controller (default algorithm) in closed loop with the plant, controller first.
pub fn controller_closed_loop() -> Result<Experiment, String> {
    use airpath::fmu::DieselAirPath;
    use ftc::fmu::AirPathFTC;
    let stop = 20.0;
    let n = (stop / H).round() as usize;
    let drive = |k: usize| (1500.0, if k >= 1000 { 160.0 } else { 120.0 });
    let mut ctrl = Sim::<AirPathFTC>::new(stop)?;
    let mut plant = Sim::<DieselAirPath>::new(stop)?;
    let (ne, ud) = drive(0);
    ctrl.set(&[("n_e", ne), ("u_delta", ud)])?;
    ctrl.enter_init()?;
    let u0 = ctrl.get(&["u_egr", "u_vgt"])?;
    plant.set(&[
        ("n_e", ne),
        ("u_delta", ud),
        ("u_egr", u0[0]),
        ("u_vgt", u0[1]),
        ("fault_egr_flow", 0.10),
        ("fault_egr_flow_time", 4.0),
    ])?;
    plant.enter_init()?;
    plant.exit_init()?;
    let mut y = plant.get(&PLANT_TO_CTRL)?;
    let ctrl_inputs = |k: usize, y: &[f64]| {
        let (ne, ud) = drive(k);
        [ne, ud, y[0], y[1], y[2], y[3], y[4]]
    };
    let named = |x: [f64; 7]| CTRL_INPUTS.iter().copied().zip(x).collect::<Vec<_>>();
    ctrl.set(&named(ctrl_inputs(0, &y)))?;
    ctrl.exit_init()?;
    let mut stimuli = Series::new(&CTRL_INPUTS);
    let ctrl_outputs = outputs::<AirPathFTC>();
    if ctrl_outputs[..2] != ["u_egr", "u_vgt"] {
        return Err(format!("the controller's first outputs are {:?}, not the commands", &ctrl_outputs[..2]));
    }
    let mut reference = Series::new(&ctrl_outputs);
    reference.rows.push([vec![0.0], ctrl.get(&ctrl_outputs)?].concat());
    for k in 0..n {
        let t = k as f64 * H;
        let x = ctrl_inputs(k, &y);
        stimuli.rows.push([vec![t], x.to_vec()].concat());
        ctrl.set(&named(x))?;
        ctrl.step(t, H)?;
        let out = ctrl.get(&ctrl_outputs)?;
        let (ne, ud) = drive(k);
        plant.set(&[("n_e", ne), ("u_delta", ud), ("u_egr", out[0]), ("u_vgt", out[1])])?;
        plant.step(t, H)?;
        y = plant.get(&PLANT_TO_CTRL)?;
        reference.rows.push([vec![(k + 1) as f64 * H], out].concat());
    }
    // the last instant's inputs (not used by a step, but the stimuli cover the whole experiment)
    stimuli.rows.push([vec![stop], ctrl_inputs(n, &y).to_vec()].concat());
    Ok(Experiment {
        name: "closed loop",
        description: "Closed-loop excerpt with DieselAirPath (controller first, 10 ms): EGR flow fault +10 % at t = 4 s, u_delta 120 -> 160 mg/cycle at t = 10 s; the controller's inputs as received and its outputs",
        stop,
        step: H,
        stimuli,
        reference,
    })
}

/// `fmi-ls-manifest.xml` and `experiments.xml` of FMI-LS-REF (1.0.0-alpha.1) with MA-HS-Experiments.
pub fn ls_ref_files(id: &str, e: &Experiment) -> Vec<(String, Vec<u8>)> {
    let dir = "extra/org.fmi-standard.fmi-ls-ref";
    let manifest = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiReferences xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest" fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-ref" fmi-ls:fmi-ls-version="1.0.0-alpha.1" fmi-ls:fmi-ls-description="Layered Standard providing information on related files included in an FMU.">
  <Related type="application/x-ma-hs-experiments" source="experiments.xml" role="experiment/validation" description="{desc}"/>
  <Related type="text/csv" source="{id}_in.csv" role="other" description="Inputs of the experiment (stimuli), columns named after the FMU's inputs"/>
  <Related type="text/csv" source="{id}_ref.csv" role="other" description="Reference outputs of the experiment, recorded at every communication point"/>
</fmiReferences>
"#,
        desc = xml_attr(e.description)
    );
    let experiments = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<Experiments xmlns="http://modelica.org/HSExperiments1/HSExperiments" name="{id}">
  <TransientExperiment name="{name}" description="{desc}" startTime="0" stopTime="{stop}" stepSize="{step}">
    <Stimuli source="{id}_in.csv" type="text/csv"/>
    <References source="{id}_ref.csv" type="text/csv"/>
  </TransientExperiment>
</Experiments>
"#,
        name = xml_attr(e.name),
        desc = xml_attr(e.description),
        stop = e.stop,
        step = e.step
    );
    vec![
        (format!("{dir}/fmi-ls-manifest.xml"), manifest.into_bytes()),
        (format!("{dir}/experiments.xml"), experiments.into_bytes()),
        (format!("{dir}/{id}_in.csv"), e.stimuli.csv().into_bytes()),
        (format!("{dir}/{id}_ref.csv"), e.reference.csv().into_bytes()),
    ]
}

fn xml_attr(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

//! Loads each FMU given on the command line with the `fmi` crate (an importer written
//! independently of this project), runs instantiate → setupExperiment → initialization →
//! 500 doSteps of 10 ms → getReal of every Real output (finite) → reset → the same run again
//! (identical) → terminate, checking every status, and prints one line per FMU. For
//! DieselAirPath it also checks W_c after the steps against the published VGT step test, which is its default run
//! (docs/fmi-design.md#default-run, docs/plant-model.md#published-vgt-step-tests).
//! Exits non-zero on any failure.

use std::process::ExitCode;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::fmi2::schema::Causality;
use fmi::traits::FmiImport;

fn run(inst: &mut impl CoSimulation, vrs: &[u32], n: usize) -> Result<Vec<f64>, String> {
    inst.setup_experiment(None, 0.0, None).map_err(|e| format!("setupExperiment: {e:?}"))?;
    Common::enter_initialization_mode(inst).map_err(|e| format!("enterInitializationMode: {e:?}"))?;
    Common::exit_initialization_mode(inst).map_err(|e| format!("exitInitializationMode: {e:?}"))?;
    let mut out = vec![0.0; vrs.len()];
    for k in 0..n {
        inst.do_step(k as f64 * 0.01, 0.01, true).map_err(|e| format!("doStep at step {k}: {e:?}"))?;
        inst.get_real(vrs, &mut out).map_err(|e| format!("getReal at step {k}: {e:?}"))?;
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(format!("output vr {} is {} at step {k}", vrs[i], out[i]));
        }
    }
    Ok(out)
}

fn check(path: &str) -> Result<String, String> {
    let import: Fmi2Import = fmi::import::from_path(path).map_err(|e| format!("import: {e}"))?;
    let md = import.model_description();
    let id = md.co_simulation.as_ref().map(|c| c.model_identifier.clone()).ok_or("no CoSimulation element")?;
    let outputs: Vec<(&str, u32)> = md
        .model_variables
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Real(_)))
        .map(|v| (v.name.as_str(), v.value_reference))
        .collect();
    let vrs: Vec<u32> = outputs.iter().map(|o| o.1).collect();
    let mut inst = import.instantiate_cs("fmi-rs", false, true).map_err(|e| format!("instantiate: {e}"))?;
    let first = run(&mut inst, &vrs, 500)?;
    Common::reset(&mut inst).map_err(|e| format!("reset: {e:?}"))?;
    let second = run(&mut inst, &vrs, 500)?;
    if first != second {
        return Err("the run after fmi2Reset differs from the first run".into());
    }
    Common::terminate(&mut inst).map_err(|e| format!("terminate: {e:?}"))?;
    let mut extra = String::new();
    if id == "DieselAirPath" {
        let i = outputs.iter().position(|o| o.0 == "W_c").ok_or("no W_c output")?;
        let w_c = first[i];
        // With no input set, the run is the first published VGT step test (1500 rpm, 110 mg, EGR 80 %, VGT
        // 75 -> 65 %) with the step at t = 0 (docs/fmi-design.md#default-run): after 5 s, W_c = 0.2483047 kg/s,
        // the published value 5 s after the step (docs/plant-model.md#published-vgt-step-tests).
        if ((w_c - 0.2483047) / 0.2483047).abs() > 1e-4 {
            return Err(format!(
                "W_c = {w_c} after 5 s, expected 0.2483047 (published VGT step test 1, 5 s after the step)"
            ));
        }
        extra = format!(", W_c = {w_c:.7} kg/s");
    }
    Ok(format!("{id}: {} Real outputs finite over 2 x 500 steps, reset reproducible{extra}", outputs.len()))
}

fn main() -> ExitCode {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    if paths.is_empty() {
        eprintln!("usage: fmi-rs-importer FMU...");
        return ExitCode::FAILURE;
    }
    let mut ok = true;
    for p in &paths {
        match check(p) {
            Ok(msg) => println!("fmi-rs importer OK   {p}: {msg}"),
            Err(e) => {
                ok = false;
                println!("fmi-rs importer FAIL {p}: {e}");
            }
        }
    }
    if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}

//! Tests of the FMI 2.0 plumbing through its generic layers ([`fmi2::Instance`] and
//! [`fmi2::shim`]) with toy models: a Dahlquist test equation and a model that panics.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use fmi2::ffi::*;
use fmi2::*;
use serde::{Deserialize, Serialize};

/// dx/dt = -k x + u, solved exactly per step.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Dahlquist {
    k: f64,
    x0: f64,
    x: f64,
    u: f64,
    gain: f64,
    mode: i32,
    n: i32,
    flag: bool,
    panic_in_step: bool,
    calculations: u32,
}

impl Default for Dahlquist {
    fn default() -> Self {
        Dahlquist {
            k: 1.0,
            x0: 1.0,
            x: 1.0,
            u: 0.0,
            gain: 2.0,
            mode: 1,
            n: 3,
            flag: false,
            panic_in_step: false,
            calculations: 0,
        }
    }
}

fn set_k(m: &mut Dahlquist, v: f64) -> SetResult {
    m.k = v;
    Ok(None)
}
fn set_x0(m: &mut Dahlquist, v: f64) -> SetResult {
    if v > 1e6 {
        return Err("x0 must be <= 1e6".into());
    }
    m.x0 = v;
    Ok(None)
}
fn set_u(m: &mut Dahlquist, v: f64) -> SetResult {
    if v > 100.0 {
        m.u = 100.0;
        return Ok(Some(format!("u = {v} clamped to 100 (100% sure)")));
    }
    m.u = v;
    Ok(None)
}

static VARS: &[Var<Dahlquist>] = &[
    Var {
        vr: 0,
        name: "x",
        description: "state",
        causality: Causality::Output,
        variability: Variability::Continuous,
        kind: Kind::Real { unit: Some("K"), min: None, max: None, get: |m| m.x, set: None },
    },
    Var {
        vr: 1,
        name: "k",
        description: "rate",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Real { unit: Some("1/s"), min: Some(0.0), max: Some(1e3), get: |m| m.k, set: Some(set_k) },
    },
    Var {
        vr: 2,
        name: "u",
        description: "input",
        causality: Causality::Input,
        variability: Variability::Continuous,
        kind: Kind::Real { unit: None, min: None, max: None, get: |m| m.u, set: Some(set_u) },
    },
    Var {
        vr: 3,
        name: "gain",
        description: "tunable",
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        kind: Kind::Real {
            unit: None,
            min: None,
            max: None,
            get: |m| m.gain,
            set: Some(|m, v| {
                m.gain = v;
                Ok(None)
            }),
        },
    },
    Var {
        vr: 4,
        name: "mode",
        description: "an enumeration",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Enumeration {
            type_name: "Mode",
            items: &[("A", "first"), ("B", "second")],
            get: |m| m.mode,
            set: Some(|m, v| {
                m.mode = v;
                Ok(None)
            }),
        },
    },
    Var {
        vr: 5,
        name: "flag",
        description: "a boolean",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Boolean {
            get: |m| m.flag,
            set: Some(|m, v| {
                m.flag = v;
                Ok(None)
            }),
        },
    },
    Var {
        vr: 6,
        name: "x0",
        description: "initial state",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Real { unit: Some("K"), min: None, max: None, get: |m| m.x0, set: Some(set_x0) },
    },
    Var {
        vr: 7,
        name: "panic_in_step",
        description: "make doStep panic",
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        kind: Kind::Boolean {
            get: |m| m.panic_in_step,
            set: Some(|m, v| {
                m.panic_in_step = v;
                Ok(None)
            }),
        },
    },
    Var {
        vr: 8,
        name: "n",
        description: "an integer",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: Some(1),
            max: Some(10),
            get: |m| m.n,
            set: Some(|m, v| {
                m.n = v;
                Ok(None)
            }),
        },
    },
    Var {
        vr: 9,
        name: "y",
        description: "gain * x",
        causality: Causality::Output,
        variability: Variability::Continuous,
        kind: Kind::Real { unit: None, min: None, max: None, get: |m| m.gain * m.x, set: None },
    },
    Var {
        vr: 11,
        name: "inv_x",
        description: "1/x (infinite at x = 0)",
        causality: Causality::Output,
        variability: Variability::Continuous,
        kind: Kind::Real { unit: None, min: None, max: None, get: |m| 1.0 / m.x, set: None },
    },
    Var {
        vr: 10,
        name: "calculations",
        description: "calculate_values calls",
        causality: Causality::Local,
        variability: Variability::Discrete,
        kind: Kind::Integer { min: None, max: None, get: |m| m.calculations as i32, set: None },
    },
];

impl Slave for Dahlquist {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "Dahlquist",
        model_name: "Dahlquist",
        description: "toy",
        author: "tests",
        version: "1.0",
        license: "none",
        default_experiment: (0.0, 10.0, 0.01),
    };
    fn variables() -> &'static [Var<Self>] {
        VARS
    }
    fn instantiate(_: Option<&std::path::Path>, _: &Logger) -> Result<Self, String> {
        Ok(Dahlquist::default())
    }
    fn exit_initialization_mode(&mut self, _t: f64, _log: &Logger) -> CallResult {
        self.x = self.x0;
        Ok(Fmi2Res::Ok)
    }
    fn calculate_values(&mut self, _log: &Logger) -> CallResult {
        self.calculations += 1;
        Ok(Fmi2Res::Ok)
    }
    fn after_deserialize(&mut self) -> Result<(), String> {
        if self.k < 0.0 { Err(format!("k = {} < 0", self.k)) } else { Ok(()) }
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &Logger) -> CallResult {
        if self.panic_in_step {
            panic!("deliberate panic in do_step");
        }
        let e = (-self.k * h).exp();
        self.x = self.x * e + if self.k > 0.0 { self.u / self.k * (1.0 - e) } else { self.u * h };
        Ok(Fmi2Res::Ok)
    }
}

fn new_instance(logging: bool) -> Instance<Dahlquist> {
    Instance::<Dahlquist>::new(Logger::recording(logging), Some(&guid::<Dahlquist>()), None).unwrap()
}

fn initialized() -> Instance<Dahlquist> {
    let mut i = new_instance(true);
    assert_eq!(i.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, Some(10.0))), fmi2OK);
    assert_eq!(i.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), fmi2OK);
    assert_eq!(i.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode()), fmi2OK);
    i
}

fn get(i: &mut Instance<Dahlquist>, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    assert_eq!(i.call(Call::GetReal, |i| i.get_real(&[vr], &mut v)), fmi2OK);
    v[0]
}

fn last_error(i: &Instance<Dahlquist>) -> String {
    i.logger.records().last().map(|r| r.1.clone()).unwrap_or_default()
}

#[test]
fn table_and_description_are_consistent() {
    fmi2::variables::check_table(VARS).unwrap();
    let g = guid::<Dahlquist>();
    assert_eq!(g, guid::<Dahlquist>());
    assert_eq!(g.len(), 38);
    let xml = model_description::<Dahlquist>().unwrap();
    assert!(xml.contains(&format!("guid=\"{g}\"")));
    assert!(xml.contains("<Unknown index=\"1\"/>"));
    assert!(xml.contains("<Unknown index=\"10\"/>"));
    assert!(xml.contains("<Unknown index=\"11\"/>"));
    assert!(!xml.contains("<Unknown index=\"12\"/>"), "locals are not outputs");
    assert!(xml.contains("<Enumeration declaredType=\"Mode\" start=\"1\"/>"));
    assert!(xml.contains("<Item name=\"B\" value=\"2\""));
    assert!(xml.contains("<Unit name=\"K\">"));
    assert!(xml.contains("canGetAndSetFMUstate=\"true\""));
    assert!(xml.contains("<Category name=\"logStatusError\""));
    // Outputs have no start value; parameters do.
    assert!(xml.contains("name=\"k\" valueReference=\"1\""));
    assert!(xml.contains("<Real unit=\"1/s\" min=\"0\" max=\"1000\" start=\"1\"/>"));
}

#[test]
fn full_lifecycle_and_reset() {
    let mut i = initialized();
    for n in 0..100 {
        assert_eq!(i.call(Call::DoStep, |i| i.do_step(n as f64 * 0.01, 0.01)), fmi2OK);
    }
    assert!((get(&mut i, 0) - (-1.0f64).exp()).abs() < 1e-12);
    assert_eq!(i.time(), 1.0, "time is derived from a step count, not summed");
    assert_eq!(i.call(Call::Reset, |i| i.reset()), fmi2OK);
    assert_eq!(i.state(), ModelState::Instantiated);
    assert_eq!(i.time(), 0.0);
    assert_eq!(i.model.x, 1.0);
}

#[test]
fn illegal_call_sequences_are_refused_and_escalate() {
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, 0.1)), fmi2Error);
    assert!(last_error(&i).contains("illegal call sequence"));
    assert_eq!(i.state(), ModelState::Terminated);
    assert_eq!(i.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), fmi2Error);

    let mut i = new_instance(false);
    let mut v = [0.0];
    assert_eq!(i.call(Call::GetReal, |i| i.get_real(&[0], &mut v)), fmi2Error, "no getter before initialization mode");

    let mut i = initialized();
    assert_eq!(i.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), fmi2Error);
    let mut i = initialized();
    assert_eq!(i.call(Call::Terminate, |i| i.terminate()), fmi2OK);
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, 0.1)), fmi2Error);
    assert_eq!(get(&mut i, 0), 1.0, "getters still work after terminate");
}

#[test]
fn bad_values_are_rejected_and_change_nothing() {
    let mut i = new_instance(false);
    for (vr, v, why) in [
        (1u32, f64::NAN, "not finite"),
        (1, f64::INFINITY, "not finite"),
        (1, -1.0, "below its minimum"),
        (1, 2e3, "above its maximum"),
    ] {
        let mut i2 = new_instance(false);
        assert_eq!(i2.call(Call::SetReal, |i| i.set_real(&[vr], &[v])), fmi2Error);
        assert!(last_error(&i2).contains(why), "{}", last_error(&i2));
        assert_eq!(i2.model.k, 1.0);
    }
    // Atomic: the valid first value is rolled back when the second is refused by the model.
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[1, 6], &[5.0, 1e7])), fmi2Error);
    assert!(last_error(&i).contains("x0 must be <= 1e6"));
    assert_eq!(i.model.k, 1.0);
    assert_eq!(i.model.x0, 1.0);
    // Unknown value reference and wrong type.
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[1, 999], &[2.0, 1.0])), fmi2Error);
    assert!(last_error(&i).contains("unknown value reference 999"));
    assert_eq!(i.model.k, 1.0);
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[4], &[1.0])), fmi2Error);
    assert!(last_error(&i).contains("is a Integer, not a Real"));
    // Enumeration and Integer ranges.
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::SetInteger, |i| i.set_integer(&[4], &[3])), fmi2Error);
    assert!(last_error(&i).contains("not an item of Mode"));
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::SetInteger, |i| i.set_integer(&[8], &[11])), fmi2Error);
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::SetInteger, |i| i.set_integer(&[8, 4], &[10, 2])), fmi2OK);
    assert_eq!((i.model.n, i.model.mode), (10, 2));
    // Outputs are never settable.
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[0], &[1.0])), fmi2Error);
    assert!(last_error(&i).contains("not a parameter or an input"));
}

#[test]
fn settability_follows_the_phase() {
    let mut i = initialized();
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[3, 2], &[4.0, 1.0])), fmi2OK, "tunable and input");
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[1], &[4.0])), fmi2Error, "fixed after init");
    assert!(last_error(&i).contains("fixed parameter"));
}

#[test]
fn setter_warnings_become_fmi2warning_and_are_logged_verbatim() {
    let mut i = initialized();
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[2], &[500.0])), fmi2Warning);
    assert_eq!(i.model.u, 100.0);
    let recs = i.logger.records();
    let w = recs.iter().find(|r| r.0 == Level::Warning).unwrap();
    assert!(w.1.contains("100% sure"), "a % in a message survives: {}", w.1);
}

#[test]
fn outputs_are_recomputed_lazily_after_a_set() {
    let mut i = initialized();
    let c0 = {
        let mut v = [0];
        i.call(Call::GetInteger, |i| i.get_integer(&[10], &mut v));
        v[0]
    };
    let _ = get(&mut i, 9);
    let _ = get(&mut i, 9);
    let mut v = [0];
    i.call(Call::GetInteger, |i| i.get_integer(&[10], &mut v));
    assert_eq!(v[0], c0, "no recomputation without a change");
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[3], &[3.0])), fmi2OK);
    assert_eq!(get(&mut i, 9), 3.0);
    i.call(Call::GetInteger, |i| i.get_integer(&[10], &mut v));
    assert_eq!(v[0], c0 + 1);
}

#[test]
fn communication_points_and_step_sizes_are_checked() {
    let mut i = initialized();
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.5, 0.1)), fmi2Error);
    assert!(last_error(&i).contains("does not match"));
    let mut i = initialized();
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, 0.0)), fmi2Error);
    let mut i = initialized();
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, f64::NAN)), fmi2Error);
    let mut i = initialized();
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, 11.0)), fmi2Error);
    assert!(last_error(&i).contains("stopTime"));
    // A master that sums its time is accepted within the tolerance.
    let mut i = initialized();
    let mut t = 0.0;
    for _ in 0..1000 {
        assert_eq!(i.call(Call::DoStep, |i| i.do_step(t, 0.001)), fmi2OK);
        t += 0.001;
    }
    // Variable step sizes.
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(1.0, 0.25)), fmi2OK);
    assert_eq!(i.time(), 1.25);
}

#[test]
fn a_panic_becomes_fmi2fatal_without_aborting() {
    let mut i = initialized();
    assert_eq!(i.call(Call::SetBoolean, |i| i.set_boolean(&[7], &[true])), fmi2OK);
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, 0.1)), fmi2Fatal);
    assert_eq!(i.state(), ModelState::Fatal);
    assert!(last_error(&i).contains("deliberate panic"));
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, 0.1)), fmi2Error);
    assert_eq!(i.call(Call::Reset, |i| i.reset()), fmi2Error, "a fatal instance can only be freed");
    assert_eq!(i.state(), ModelState::Fatal);
}

#[test]
fn wrong_guid_is_refused() {
    let r = Instance::<Dahlquist>::new(Logger::recording(false), Some("{0000}"), None);
    assert!(r.err().unwrap().contains("wrong GUID"));
    assert!(Instance::<Dahlquist>::new(Logger::recording(false), None, None).is_err());
}

#[test]
fn fmu_state_save_restore_and_serialize() {
    let mut i = initialized();
    i.call(Call::DoStep, |i| i.do_step(0.0, 0.3));
    let snap = i.snapshot();
    i.call(Call::DoStep, |i| i.do_step(0.3, 0.2));
    let after = get(&mut i, 0);
    assert_eq!(i.call(Call::SetFMUstate, |i| i.restore(&snap)), fmi2OK);
    assert_eq!(i.time(), 0.3);
    i.call(Call::DoStep, |i| i.do_step(0.3, 0.2));
    assert_eq!(get(&mut i, 0).to_bits(), after.to_bits());

    let bytes = i.serialize_snapshot(&snap).unwrap();
    let mut other = initialized();
    let s2 = other.deserialize_snapshot(&bytes).unwrap();
    other.call(Call::SetFMUstate, |i| i.restore(&s2));
    other.call(Call::DoStep, |i| i.do_step(0.3, 0.2));
    assert_eq!(get(&mut other, 0).to_bits(), after.to_bits());

    assert!(other.deserialize_snapshot(b"garbage").is_err());
    let tampered = String::from_utf8(bytes.clone()).unwrap().replace("Dahlquist", "Other");
    assert!(other.deserialize_snapshot(tampered.as_bytes()).is_err());
    // Recovery after an error: restore a state saved before it.
    let mut i = initialized();
    let snap = i.snapshot();
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(5.0, 0.1)), fmi2Error);
    assert_eq!(i.state(), ModelState::Terminated);
    assert_eq!(i.call(Call::SetFMUstate, |i| i.restore(&snap)), fmi2OK);
    assert_eq!(i.state(), ModelState::StepComplete);
    assert_eq!(i.call(Call::DoStep, |i| i.do_step(0.0, 0.1)), fmi2OK);
}

#[test]
fn debug_logging_categories_are_honoured() {
    let mut i = new_instance(false);
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[2], &[500.0])), fmi2Warning);
    assert!(i.logger.records().is_empty(), "warnings are off by default");
    assert!(i.logger.set_categories(true, &["logStatusWarning"]).is_ok());
    i.call(Call::SetReal, |i| i.set_real(&[2], &[600.0]));
    assert_eq!(i.logger.records().len(), 1);
}

#[test]
fn instances_are_independent_across_threads() {
    let handles: Vec<_> = (0..8)
        .map(|k| {
            std::thread::spawn(move || {
                let mut i = initialized();
                i.call(Call::SetReal, |i| i.set_real(&[2], &[k as f64]));
                for n in 0..200 {
                    i.call(Call::DoStep, |i| i.do_step(n as f64 * 0.01, 0.01));
                }
                get(&mut i, 0)
            })
        })
        .collect();
    let results: Vec<f64> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for (k, r) in results.iter().enumerate() {
        let mut i = initialized();
        i.call(Call::SetReal, |i| i.set_real(&[2], &[k as f64]));
        for n in 0..200 {
            i.call(Call::DoStep, |i| i.do_step(n as f64 * 0.01, 0.01));
        }
        assert_eq!(get(&mut i, 0).to_bits(), r.to_bits());
    }
}

// ---- The C-level shims with raw pointers ------------------------------------------------

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

unsafe fn c_instance(guid_str: &str, ty: fmi2Type) -> fmi2Component {
    let name = CString::new("inst").unwrap();
    let guid = CString::new(guid_str).unwrap();
    let res = CString::new("file:///tmp/some%20dir").unwrap();
    let cb = callbacks();
    unsafe { shim::instantiate::<Dahlquist>(name.as_ptr(), ty, guid.as_ptr(), res.as_ptr(), &cb, 0, 0) }
}

#[test]
fn shim_refuses_null_and_bad_arguments() {
    unsafe {
        let g = guid::<Dahlquist>();
        assert!(c_instance("{bad}", fmi2CoSimulation).is_null());
        assert!(c_instance(&g, fmi2ModelExchange).is_null());
        let name = CString::new("x").unwrap();
        assert!(shim::instantiate::<Dahlquist>(name.as_ptr(), 1, null(), null(), null(), 0, 0).is_null());
        let cb = callbacks();
        let gc = CString::new(g.clone()).unwrap();
        assert!(
            shim::instantiate::<Dahlquist>(null(), 1, gc.as_ptr(), null(), &cb, 0, 0).is_null(),
            "NULL instance name"
        );

        // NULL component everywhere.
        let c0: fmi2Component = null_mut();
        let mut v = [0.0];
        assert_eq!(shim::get_real::<Dahlquist>(c0, [0].as_ptr(), 1, v.as_mut_ptr()), fmi2Error);
        assert_eq!(shim::do_step::<Dahlquist>(c0, 0.0, 0.1, 0), fmi2Error);
        assert_eq!(shim::reset::<Dahlquist>(c0), fmi2Error);
        assert_eq!(shim::unsupported::<Dahlquist>(c0, Call::SetTime, "x"), fmi2Error);
        shim::free_instance::<Dahlquist>(c0);

        let c = c_instance(&g, fmi2CoSimulation);
        assert!(!c.is_null());
        assert_eq!(shim::setup_experiment::<Dahlquist>(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(shim::enter_initialization_mode::<Dahlquist>(c), fmi2OK);
        assert_eq!(shim::get_real::<Dahlquist>(c, null(), 0, null_mut()), fmi2OK, "nvr = 0 with NULL arrays is fine");
        assert_eq!(shim::exit_initialization_mode::<Dahlquist>(c), fmi2OK);

        // FMU state through the shims.
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(shim::get_fmu_state::<Dahlquist>(c, &mut s), fmi2OK);
        assert_eq!(shim::do_step::<Dahlquist>(c, 0.0, 0.5, 0), fmi2OK);
        let mut size = 0usize;
        assert_eq!(shim::serialized_fmu_state_size::<Dahlquist>(c, s, &mut size), fmi2OK);
        let mut buf = vec![0 as fmi2Byte; size];
        assert_eq!(
            shim::serialize_fmu_state::<Dahlquist>(c, s, buf.as_mut_ptr(), size - 1),
            fmi2Error,
            "buffer too small"
        );
        // That error terminated the instance; restoring a saved state brings it back.
        assert_eq!(shim::set_fmu_state::<Dahlquist>(c, s), fmi2OK);
        assert_eq!(shim::serialize_fmu_state::<Dahlquist>(c, s, buf.as_mut_ptr(), size), fmi2OK);
        let mut s2: fmi2FMUstate = null_mut();
        assert_eq!(shim::deserialize_fmu_state::<Dahlquist>(c, buf.as_ptr(), size, &mut s2), fmi2OK);
        assert_eq!(shim::set_fmu_state::<Dahlquist>(c, s2), fmi2OK);
        let mut t = 0.0;
        assert_eq!(shim::get_real_status::<Dahlquist>(c, fmi2LastSuccessfulTime, &mut t), fmi2OK);
        assert_eq!(t, 0.0);
        let mut st = 0;
        assert_eq!(shim::get_status::<Dahlquist>(c, fmi2DoStepStatus, &mut st), fmi2Discard);
        let mut b = 1;
        assert_eq!(shim::get_boolean_status::<Dahlquist>(c, fmi2Terminated, &mut b), fmi2OK);
        assert_eq!(b, fmi2False);
        assert_eq!(shim::free_fmu_state::<Dahlquist>(c, &mut s), fmi2OK);
        assert!(s.is_null());
        assert_eq!(shim::free_fmu_state::<Dahlquist>(c, &mut s2), fmi2OK);
        assert_eq!(shim::set_fmu_state::<Dahlquist>(c, null_mut()), fmi2Error);
        shim::free_instance::<Dahlquist>(c);

        // NULL arrays with n > 0 are refused.
        let c = c_instance(&g, fmi2CoSimulation);
        assert_eq!(shim::set_real::<Dahlquist>(c, null(), 1, [1.0].as_ptr()), fmi2Error);
        shim::free_instance::<Dahlquist>(c);
        let c = c_instance(&g, fmi2CoSimulation);
        let cats = [null::<std::ffi::c_char>()];
        assert_eq!(shim::set_debug_logging::<Dahlquist>(c, 1, 1, cats.as_ptr()), fmi2Error);
        shim::free_instance::<Dahlquist>(c);
        let c = c_instance(&g, fmi2CoSimulation);
        let bogus = CString::new("logNothing").unwrap();
        let cats = [bogus.as_ptr()];
        assert_eq!(shim::set_debug_logging::<Dahlquist>(c, 1, 1, cats.as_ptr()), fmi2Error);
        shim::free_instance::<Dahlquist>(c);
    }
}

#[test]
fn non_finite_outputs_are_errors_not_ok() {
    let mut i = new_instance(true);
    assert_eq!(i.call(Call::SetReal, |i| i.set_real(&[6], &[0.0])), fmi2OK);
    i.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None));
    i.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode());
    i.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode());
    let mut v = [0.0; 2];
    assert_eq!(i.call(Call::GetReal, |i| i.get_real(&[0, 11], &mut v)), fmi2Error);
    assert!(last_error(&i).contains("'inv_x'") && last_error(&i).contains("not finite"));
}

#[test]
fn deserialized_states_are_checked_by_the_model() {
    let i = initialized();
    let bytes = i.serialize_snapshot(&i.snapshot()).unwrap();
    let text = String::from_utf8(bytes).unwrap().replace("\"k\":1.0", "\"k\":-1.0");
    assert!(text.contains("-1.0"));
    let err = i.deserialize_snapshot(text.as_bytes()).err().unwrap();
    assert!(err.message.contains("k = -1 < 0"), "{}", err.message);
}

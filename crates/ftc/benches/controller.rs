//! AirPathFTC doStep in-process, through the plumbing's guarded call path (the code the
//! exported `fmi2DoStep` runs), with heap allocations counted. Measured, not asserted.
//! Run: `cargo bench -p ftc --bench controller`.

use std::time::Instant;

use fmi2::alloc_counter::{CountingAlloc, allocations};
use fmi2::{Call, Instance, Logger, Slave};
use ftc::fmu::AirPathFTC;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

fn vr(name: &str) -> u32 {
    AirPathFTC::variables().iter().find(|v| v.name == name).map(|v| v.vr).expect(name)
}

fn main() {
    let ins = ["n_e", "u_delta", "p_im", "p_em", "W_c", "omega_t", "T_em"].map(vr);
    let y = [1500.0, 120.0, 1.9e5, 2.3e5, 0.23, 8000.0, 750.0];
    for alg in 1..=7 {
        let guid = fmi2::guid::<AirPathFTC>();
        let mut inst = Instance::<AirPathFTC>::new(Logger::silent(), Some(&guid), None).expect("instance");
        assert_eq!(inst.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), 0);
        assert_eq!(inst.call(Call::SetInteger, |i| i.set_integer(&[vr("algorithm")], &[alg])), 0);
        assert_eq!(inst.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), 0);
        assert_eq!(inst.call(Call::SetReal, |i| i.set_real(&ins, &y)), 0);
        assert_eq!(inst.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode()), 0);
        let n = 100_000;
        // First half: the measurements at one point (small W_c ripple); second half: a W_c jump of
        // +0.02 kg/s, so that the diagnosis runs a fault episode (residuals, CUSUM, parametric
        // tests, active test) for the rest of the run.
        let mut per = [0.0; 2];
        let mut allocs = 0;
        for (half, dw) in [(0, 0.0), (1, 0.02)] {
            let a0 = allocations();
            let t0 = Instant::now();
            for k in half * n / 2..(half + 1) * n / 2 {
                let mut yk = y;
                yk[4] += dw + 1e-3 * ((k % 50) as f64 - 25.0) * 1e-2;
                inst.call(Call::SetReal, |i| i.set_real(&ins, &yk));
                assert_eq!(inst.call(Call::DoStep, |i| i.do_step(k as f64 * 0.01, 0.01)), 0);
            }
            per[half] = t0.elapsed().as_secs_f64() / (n / 2) as f64;
            allocs += allocations() - a0;
        }
        let mut code = [0];
        assert_eq!(inst.call(Call::GetInteger, |i| i.get_integer(&[vr("diagnosis_code")], &mut code)), 0);
        println!(
            "algorithm {alg}: setReal(7) + doStep(10 ms, one sample) {:6.0} ns, during a fault episode {:6.0} ns (diagnosis_code {} at the end), {allocs} heap allocations in {n} steps",
            per[0] * 1e9,
            per[1] * 1e9,
            code[0]
        );
    }
}

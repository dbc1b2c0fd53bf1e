//! `Controller::step` and the FMU's `do_step` do not allocate (counted with the per-thread
//! counting allocator of the `fmi2` crate, which keeps all `unsafe` of the workspace).

use fmi2::Slave;
use fmi2::alloc_counter::{CountingAlloc, allocations};
use ftc::fmu::AirPathFTC;
use ftc::{Algorithm, Controller, Discretisation, Measurements, Params};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn controller_step_does_not_allocate() {
    // The counter works.
    let c0 = allocations();
    let b = std::hint::black_box(Box::new(1.0f64));
    assert!(allocations() > c0 && *b == 1.0);
    for alg in Algorithm::ALL {
        for disc in Discretisation::ALL {
            let p = Params { algorithm: alg, discretisation: disc, ..Params::default() };
            let mut c = Controller::new(p, airpath::Params::default()).unwrap();
            let mut y = Measurements::default();
            let before = allocations();
            let mut acc = 0.0;
            for k in 0..500 {
                y.n_e = if k < 250 { 1500.0 } else { 1200.0 };
                y.p_em = 1.9e5 + 2e3 * ((k % 17) as f64 - 8.0);
                y.W_c = 0.25 + 0.002 * ((k % 5) as f64 - 2.0);
                acc += c.step(k as f64 * 0.01, &y).u_egr;
            }
            assert!(acc.is_finite());
            assert_eq!(allocations() - before, 0, "{alg:?} {disc:?}: allocations in 500 samples");
        }
    }
}

#[test]
fn fmu_do_step_does_not_allocate() {
    let log = fmi2::Logger::silent();
    let mut m = AirPathFTC::instantiate(None, &log).unwrap();
    m.exit_initialization_mode(0.0, &log).unwrap();
    let before = allocations();
    for k in 0..300 {
        m.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
    }
    assert_eq!(allocations() - before, 0, "allocations in 300 doStep calls");
}

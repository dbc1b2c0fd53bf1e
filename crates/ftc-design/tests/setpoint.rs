//! The set-point map and transform of the runtime crate against the offline design tools:
//! the full-model steady states (`steady`) and the set-point optimisation (`optimize`) that
//! generated `ftc::setpoint::table` (docs/controller.md, "Set-point map" and "Set-point transform").

use airpath::{Inputs, Params};
use ftc::setpoint::{Transform, Warm, map_lookup, table};
use ftc_design::optimize::{Bounds, Optimizer};
use ftc_design::steady::SteadySolver;

/// With η_cmt and T_em at the set-point, the transform reproduces the full-model steady
/// state to < 1e-4 (docs/controller.md, "Set-point transform").
#[test]
fn transform_reproduces_full_model_steady_state() {
    let p = Params::default();
    let tr = Transform::new(&p);
    let mut sv = SteadySolver::new(&p);
    let mut worst: f64 = 0.0;
    for &(n_e, u_d, ue, uv) in &[
        (1500.0, 120.0, 30.0, 40.0),
        (1200.0, 100.0, 40.0, 25.0),
        (1800.0, 180.0, 25.0, 45.0),
        (1000.0, 60.0, 15.0, 60.0),
        (2000.0, 200.0, 40.0, 30.0),
    ] {
        let st = sv.solve(&Inputs { n_e, u_delta: u_d, u_egr: ue, u_vgt: uv });
        let s = st.s;
        let mut warm = Warm::default();
        let t = tr.targets(n_e, u_d, s.lambda_O, s.x_egr, 0.05, &mut warm);
        for (name, got, want) in [
            ("W_c", t.W_c, s.W_c),
            ("W_egr", t.W_egr, s.W_egr),
            ("p_im", t.p_im, s.p_im),
            ("p_em", t.p_em, s.p_em),
            ("omega_t", t.omega_t, s.omega_t),
            ("T_em", t.T_em, s.T_em),
            ("W_t", t.W_t, s.W_t),
        ] {
            let e = ((got - want) / want).abs();
            worst = worst.max(e);
            assert!(e < 1e-4, "{n_e}/{u_d}: {name} {got} vs {want} ({e:.2e})");
        }
    }
    eprintln!("transform worst relative error {worst:.2e}");
}

/// The committed table equals what `gen_setpoints` produces (spot points, including one
/// where the λ constraint is active), and lookups at nodes return the nodes.
#[test]
fn table_matches_the_generator_at_spot_points() {
    let mut opt = Optimizer::new(&Params::default(), Bounds::default());
    for (i, j) in [(0usize, 0usize), (4, 16), (10, 24), (16, 20), (20, 36), (0, 36), (2, 32)] {
        let nd = table::TABLE[i][j];
        let (n_e, u_d) = (table::N_E[i], table::U_DELTA[j]);
        let ex = opt.optimum(n_e, u_d);
        for (name, a, b) in [
            ("lambda_O", nd.lambda_O, ex.lambda_O),
            ("x_egr", nd.x_egr, ex.x_egr),
            ("u_egr", nd.u_egr, ex.u_egr),
            ("u_vgt", nd.u_vgt, ex.u_vgt),
        ] {
            assert!((a - b).abs() <= 1e-6 * b.abs().max(1.0), "{n_e}/{u_d} {name}: table {a}, generator {b}");
        }
        let m = map_lookup(n_e, u_d);
        assert!((m.lambda_O - nd.lambda_O).abs() < 1e-12 && (m.x_egr - nd.x_egr).abs() < 1e-12);
    }
    // λ active at 1000 rpm / 200 mg (docs/controller.md, "Set-point map": EGR 19 %).
    let nd = map_lookup(1000.0, 200.0);
    assert!((nd.lambda_O - 1.5).abs() < 1e-6 && nd.u_egr < 40.0, "{nd:?}");
}

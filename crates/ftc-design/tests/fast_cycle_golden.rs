//! The seeded fast cycle is one cycle in both languages: `ftc_design::sim::FastCycle` and the Python
//! `dieselcosim.profiles.FastCycle` (the campaign's `fast` profile) must give these same values,
//! bit for bit (`tests/python/test_drive_cycle.py` checks the Python side against them).

use ftc_design::sim::FastCycle;

#[test]
fn fast_cycle_2024_matches_the_python_golden_values() {
    let c = FastCycle::new(2024, 300.0, (1500.0, 120.0));
    assert_eq!(c.segments.len(), 146);
    let s = c.segments[1];
    assert_eq!((s.t0, s.from, s.to, s.ramp), (5.0, (1500.0, 120.0), (1070.0, 145.0), 1.9166675642649322));
    let l = c.segments[145];
    assert_eq!((l.t0, l.from, l.to, l.ramp), (298.66226249217823, (1080.0, 109.0), (1440.0, 171.0), 0.0));
    assert_eq!(c.at(6.0), (1275.6522789778046, 133.04347215245323));
    assert_eq!(c.at(123.456), (1088.21648278983, 92.26711100981962));
}

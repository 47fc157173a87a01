//! Exact conservation of the outflow observable: the liquid left in the tube plus what has
//! flowed out through the outlet plane (∫ q dt) is the initial liquid, at every instant.

use pipe_isph::{Method, PipeConfig, SceneConfig, Solver};

#[test]
fn outflow_integral_accounts_for_the_volume_lost() {
    let cfg = PipeConfig { length: 0.5, height: 0.05, particles_per_height: 10, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Pipe(cfg), Method::default()).unwrap();
    let v0 = s.outputs().liquid_volume;
    let (mut out, mut q_prev, mut worst) = (0.0, s.outputs().outflow_rate, 0.0f64);
    while s.observer().unwrap().nose_arrival_time().is_none() {
        let dt = s.step().unwrap();
        let o = s.outputs();
        out += 0.5 * (q_prev + o.outflow_rate) * dt;
        q_prev = o.outflow_rate;
        worst = worst.max((o.liquid_volume + out - v0).abs() / v0);
        assert!(o.time < 3.0, "the nose did not arrive");
    }
    let o = s.outputs();
    println!("V {:.4e} + out {:.4e} vs V0 {:.4e}; worst imbalance {:.2}% of V0", o.liquid_volume, out, v0, 100.0 * worst);
    assert!(out > 0.3 * v0, "hardly anything flowed out: {out} of {v0}");
    assert!(worst < 0.02, "volume balance off by {:.2}% of V0", 100.0 * worst);
}

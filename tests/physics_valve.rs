//! The gate valve in the outlet plane: shut, the tube stays full and at rest (hydrostatic);
//! opened during the run, the liquid starts to leave.

use pipe_isph::{Method, PipeConfig, SceneConfig, Solver};

#[test]
fn shut_valve_keeps_the_tube_full_then_opening_drains_it() {
    let (d, g, rho) = (0.05, 9.81, 1000.0);
    let cfg = PipeConfig { length: 0.3, height: d, particles_per_height: 8, valve_opening: 0.0, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Pipe(cfg), Method { cfl: 0.2, ..Default::default() }).unwrap();
    let n0 = s.particles().x.len();
    let v0 = s.outputs().liquid_volume;
    s.advance_to(0.3).unwrap();
    let p = s.particles();
    let umax = p.u.iter().zip(p.v).map(|(u, v)| u.hypot(*v)).fold(0.0, f64::max);
    assert_eq!(p.x.len(), n0, "particles left through a shut valve");
    assert!(umax < 1e-3 * (g * d).sqrt(), "shut tube not at rest: {umax} m/s");
    // pressure differences are hydrostatic (the absolute level is pinned at the top)
    let (top, bottom) = (p.p.iter().cloned().fold(f64::INFINITY, f64::min), p.p.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
    let rows_span = p.y.iter().cloned().fold(0.0, f64::max) - p.y.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(((bottom - top) - rho * g * rows_span).abs() < 0.01 * rho * g * d, "{} vs {}", bottom - top, rho * g * rows_span);
    assert_eq!(s.outputs().liquid_volume, v0);
    s.set_valve_opening(1.0).unwrap();
    s.advance_to(0.5).unwrap();
    assert!(s.outputs().liquid_volume < 0.97 * v0, "opened valve: volume {} of {}", s.outputs().liquid_volume, v0);
    assert!(s.set_valve_opening(1.5).is_err());
}

#[test]
fn solver_is_send() {
    fn send<T: Send>() {}
    send::<Solver>();
}

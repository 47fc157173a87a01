//! The vertical tube (90°) at 14 across d, L/d 10, stepped as `examples/pipe.rs` steps it
//! (advance_to in steps of 0.05 √(d/g)) with the direct PPE solver, reaches the closed end
//! without a divergence. Before the scan-cone free-surface detection (docs/method.md) this run
//! stopped at step 2937, t = 1.324 s: the face particle of a dripping blob, packed so closely
//! behind that ∇·r read it as interior, was pulled into the blob by its own pressure and ran
//! away ("speed of particle 836 at (0.45917, 0.02500) m is 4.974e1 m/s").

use pipe_isph::solver::PpeSolver;
use pipe_isph::{Method, PipeConfig, SceneConfig, Solver};

#[test]
fn vertical_tube_drips_without_runaway() {
    let d = 0.05;
    let cfg = PipeConfig { length: 10.0 * d, height: d, inclination_deg: 90.0, particles_per_height: 14, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Pipe(cfg.clone()), Method { cfl: 0.2, ..Default::default() }).unwrap();
    s.set_ppe_solver(PpeSolver::Cholesky);
    let tau = (d / cfg.gravity).sqrt();
    let t_max = 80.0 * tau;
    while s.observer().unwrap().nose_arrival_time().is_none() {
        assert!(s.time() < t_max, "the nose did not reach the closed end by t = {t_max:.3} s");
        if let Err(e) = s.advance_to(s.time() + 0.05 * tau) {
            panic!("{e}");
        }
    }
    let o = s.outputs();
    println!(
        "90°, 14 across d, L/d 10: nose at the closed end at t = {:.3} s, {} steps, {} wall reflections",
        s.observer().unwrap().nose_arrival_time().unwrap(),
        o.steps,
        s.diagnostics().wall_corrections
    );
}

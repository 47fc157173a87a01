//! Test 8 of issue 2: a run that diverges stops with an error naming the step, the time, the
//! quantity and where; the state is left as it was before the failing step.

use pipe_isph::{Error, Method, PipeConfig, SceneConfig, Solver};

#[test]
fn a_diverging_run_names_step_and_quantity() {
    // Courant number 1: a particle may cross a whole spacing per step; the scheme does not
    // hold at that (CFL 0.25 already failed in the prototype).
    let cfg = PipeConfig { length: 0.5, height: 0.05, particles_per_height: 8, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Pipe(cfg), Method { cfl: 1.0, ..Default::default() }).unwrap();
    let mut failure = None;
    for _ in 0..20_000 {
        let before = (s.outputs(), s.particles().x.to_vec());
        match s.step() {
            Ok(_) => {}
            Err(e) => {
                // the failing step did not touch the state
                assert_eq!(s.outputs(), before.0);
                assert_eq!(s.particles().x, &before.1[..]);
                failure = Some(e);
                break;
            }
        }
    }
    let e = failure.expect("a Courant number of 1 should diverge");
    println!("{e}");
    match &e {
        Error::Diverged { step, time, what } => {
            assert!(*step > 0 && *time > 0.0);
            assert!(what.contains("particle") && what.contains(" m"), "{what}");
            assert!(["speed", "velocity", "position", "pressure", "wall", "neighbours", "spread"].iter().any(|q| what.contains(q)), "{what}");
        }
        Error::SolverFailed { step, iterations, relative_residual, .. } => {
            assert!(*step > 0);
            println!("{iterations} iterations, residual {relative_residual}");
        }
        other => panic!("unexpected error {other:?}"),
    }
    assert!(e.to_string().contains("step"));
}

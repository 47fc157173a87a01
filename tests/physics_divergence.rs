//! Test 8 of issue 2: a run that diverges stops with an error naming the step, the time, the
//! quantity and where; the state is left as it was before the failing step.

use pipe_isph::{Error, Method, PipeConfig, SceneConfig, Scheme, Solver};

#[test]
fn a_diverging_run_names_step_and_quantity() {
    // Courant number 1: a particle may cross a whole spacing per step; the scheme does not
    // hold at that (CFL 0.25 already failed in the prototype). At 12 across d the thin layer
    // left draining after the nose's arrival puts a particle through the bottom wall (at 8
    // across d it no longer does since the shift in tension changed).
    let cfg = PipeConfig { length: 0.5, height: 0.05, particles_per_height: 12, ..Default::default() };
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

#[test]
fn liquid_falling_off_the_walls_is_a_divergence_not_a_fast_nose() {
    // The paper's scheme as printed (plain mirrored ghost pressure, p = 0 at the surface
    // particles) lets the liquid fall off the top wall: the "cavity" then reaches the closed end
    // at once, which no liquid motion can do. That must stop the run, not read as a Froude number.
    let cfg = PipeConfig { length: 0.5, height: 0.05, particles_per_height: 10, ..Default::default() };
    let method = Method { scheme: Scheme::Paper, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Pipe(cfg), method).unwrap();
    let tau = (0.05f64 / 9.81).sqrt();
    let err = loop {
        match s.step() {
            Ok(_) => {
                let o = s.outputs();
                assert!(o.froude_number <= 0.5273, "Fr {} at t = {} s: a collapse read as a nose", o.froude_number, o.time);
                assert!(o.time < 40.0 * tau, "the paper scheme ran to t = {} s without failing", o.time);
            }
            Err(e) => break e,
        }
    };
    println!("{err}");
    match &err {
        Error::Diverged { what, .. } => assert!(what.contains("nose") && what.contains(" m"), "{what}"),
        other => panic!("unexpected error {other:?}"),
    }
}

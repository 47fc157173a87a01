//! Test 8 of issue 2: a run that diverges stops with an error naming the step, the time, the
//! quantity and where; the state is left as it was before the failing step.

use pipe_isph::{Error, Method, PipeConfig, SceneConfig, Scheme, Solver};

#[test]
fn a_diverging_run_names_step_and_quantity() {
    // Courant number 1: a particle may cross a whole spacing per step. The scheme mostly holds
    // even at that since the tenth session (the gradient about the neighbours' fit), so which
    // tube breaks is a matter of chance: the thin film left draining after the nose's arrival
    // puts a particle through a wall by more than dx. Measured 2026-12-22 (seventeenth session,
    // with the contact's stagnation): 12 across d, L/d 10 at step 859; 8, L/d 10 at step 904;
    // 8, L/d 5, 10, L/d 10 and 16, L/d 5 now empty (they broke at steps 300, 985 and 900 on
    // 2026-12-18). The first that diverges is checked; none diverging fails.
    let mut failure = None;
    'tubes: for (ppd, ld) in [(12, 10.0), (8, 10.0), (8, 5.0), (10, 10.0), (16, 5.0)] {
        let cfg = PipeConfig { length: ld * 0.05, height: 0.05, particles_per_height: ppd, ..Default::default() };
        let mut s = Solver::new(SceneConfig::Pipe(cfg), Method { cfl: 1.0, ..Default::default() }).unwrap();
        for _ in 0..20_000 {
            if s.particles().x.is_empty() {
                continue 'tubes;
            }
            let before = (s.outputs(), s.particles().x.to_vec());
            if let Err(e) = s.step() {
                // the failing step did not touch the state
                assert_eq!(s.outputs(), before.0);
                assert_eq!(s.particles().x, &before.1[..]);
                failure = Some(e);
                break 'tubes;
            }
        }
    }
    let e = failure.expect("a Courant number of 1 should diverge");
    println!("{e}");
    match &e {
        Error::Diverged { step, time, what } => {
            assert!(*step > 0 && *time > 0.0);
            assert!(what.contains("particle") && what.contains(" m"), "{what}");
            assert!(
                ["speed", "velocity", "position", "pressure", "wall", "neighbours", "spread"].iter().any(|q| what.contains(q)),
                "{what}"
            );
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

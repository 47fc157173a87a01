//! Test 7 of issue 2: inclined tubes at 8°, 30°, 45°, 80° and 90° run until the nose reaches
//! the closed end without blow-up and with no particle through a wall (a particle that would
//! cross a wall by more than dx is a divergence error; smaller crossings are reflected back and
//! counted, and no particle may ever be found behind a wall).

use pipe_isph::{Method, PipeConfig, SceneConfig, Solver};

fn run_to_closed_end(theta: f64) {
    run(theta, 10, 5.0, false);
}

/// `sampled`: advance to instants 0.05 √(d/g) apart, as the inclined example and an FMU host
/// do (the steps of each interval shortened evenly to land on it), rather than step by step.
fn run(theta: f64, ppd: u32, ratio: f64, sampled: bool) {
    let d = 0.05;
    let cfg = PipeConfig { length: ratio * d, height: d, inclination_deg: theta, particles_per_height: ppd, ..Default::default() };
    // Courant 0.2: measured more robust than 0.1 here (fewer steps, fewer of the per-step
    // kicks that loosen the free surface: 13-1396 wall reflections against 91-8860 at 0.1,
    // and 80° diverged at 0.1; docs/validation.md)
    let cfl: f64 = std::env::var("CFL").ok().and_then(|s| s.parse().ok()).unwrap_or(0.2);
    let mut s = Solver::new(SceneConfig::Pipe(cfg.clone()), Method { cfl, ..Default::default() }).unwrap();
    let tau = (d / cfg.gravity).sqrt();
    let t_max = 8.0 * ratio * tau;
    while s.observer().unwrap().nose_arrival_time().is_none() {
        assert!(s.time() < t_max, "{theta}°: the nose did not reach the closed end by t = {t_max:.3} s");
        let stepped = if sampled { s.advance_to(s.time() + 0.05 * tau).map(|_| ()) } else { s.step().map(|_| ()) };
        if let Err(e) = stepped {
            panic!("{theta}°: {e}");
        }
        let p = s.particles();
        for i in 0..p.x.len() {
            let inside_x = p.x[i] <= cfg.length;
            assert!(p.x[i] >= 0.0, "{theta}°: particle {i} behind the closed end");
            assert!(!inside_x || (p.y[i] >= 0.0 && p.y[i] <= d), "{theta}°: particle {i} through a wall at ({}, {})", p.x[i], p.y[i]);
        }
    }
    let o = s.outputs();
    println!(
        "{theta}°, {ppd} across d, L/d {ratio}: nose at the closed end at t = {:.3} s ({:.2} √(d/g)), {} steps, {} wall reflections",
        s.observer().unwrap().nose_arrival_time().unwrap(),
        s.observer().unwrap().nose_arrival_time().unwrap() / (d / cfg.gravity).sqrt(),
        o.steps,
        s.diagnostics().wall_corrections
    );
}

#[test]
fn inclined_8() {
    run_to_closed_end(8.0);
}
#[test]
fn inclined_30() {
    run_to_closed_end(30.0);
}
#[test]
fn inclined_45() {
    run_to_closed_end(45.0);
}
#[test]
fn inclined_80() {
    run_to_closed_end(80.0);
}
#[test]
fn inclined_90() {
    run_to_closed_end(90.0);
}

/// The default resolution, landing on a host's sampling instants: before the landing shared
/// each interval evenly, the slivers it cut took this tube to 152 wall reflections, and with
/// the surface depth from the spacing to a runaway at the top wall (step 4403), where the test
/// above at 10 across d passed (docs/validation.md, "Landing on a host's instants").
#[test]
fn inclined_80_at_the_default_resolution_sampled() {
    run(80.0, 20, 10.0, true);
}

//! A host that advances the solver to its own instants (an FMU's doStep, the C API's
//! advance_to) must get the flow the solver computes on its own. Landing on an instant cuts
//! steps short; a sliver of a step answered the divergence left by the step before with a
//! pressure ∝ 1/Δt, and the next step's free-surface values took it up: sampled every
//! 0.05 √(d/g), a tube at 0.5° diverged and one at 2° arrived 4.8% late (docs/validation.md,
//! "Landing on a host's instants"). Coarse tubes (10 across d), where it showed first.

use pipe_isph::{Method, PipeConfig, SceneConfig, Solver};

/// How the host advances: step by step, to instants 0.05 √(d/g) apart, or to instants that
/// alternate 0.049 and 0.001 √(d/g) apart (a sliver every other interval).
#[derive(Clone, Copy, Debug)]
enum Host {
    Steps,
    Regular,
    Slivers,
}

/// The nose's arrival at the closed end [s] and the wall reflections on the way.
fn arrival(theta: f64, host: Host) -> (f64, u64) {
    let d = 0.05;
    let ratio = 5.0;
    let cfg = PipeConfig { length: ratio * d, height: d, inclination_deg: theta, particles_per_height: 10, ..Default::default() };
    let tau = (d / cfg.gravity).sqrt();
    let mut s = Solver::new(SceneConfig::Pipe(cfg), Method::default()).unwrap();
    let mut interval = 0u32;
    while s.observer().unwrap().nose_arrival_time().is_none() {
        assert!(s.time() < 4.0 * ratio * tau, "{theta}°, {host:?}: the nose did not reach the closed end");
        let r = match host {
            Host::Steps => s.step().map(|_| ()),
            Host::Regular => s.advance_to(s.time() + 0.05 * tau),
            Host::Slivers => {
                interval += 1;
                s.advance_to(s.time() + if interval.is_multiple_of(2) { 0.001 } else { 0.049 } * tau)
            }
        };
        if let Err(e) = r {
            panic!("{theta}°, {host:?}: {e}");
        }
    }
    (s.observer().unwrap().nose_arrival_time().unwrap(), s.diagnostics().wall_corrections)
}

#[test]
fn landing_on_a_hosts_instants_leaves_the_flow_as_it_was() {
    for theta in [0.5, 2.0] {
        let (plain, walls) = arrival(theta, Host::Steps);
        assert_eq!(walls, 0, "{theta}°, step by step: {walls} wall reflections");
        // Regular instants: within the sampling's own resolution of the arrival (0.5% here).
        // Slivers: the scheme's sensitivity to a step sequence no integrator would choose.
        for (host, tolerance) in [(Host::Regular, 0.01), (Host::Slivers, 0.02)] {
            let (t, walls) = arrival(theta, host);
            println!(
                "{theta}°, {host:?}: arrival {t:.4} s against {plain:.4} s step by step ({:+.2}%), {walls} wall reflections",
                100.0 * (t / plain - 1.0)
            );
            assert_eq!(walls, 0, "{theta}°, {host:?}: {walls} wall reflections");
            assert!((t / plain - 1.0).abs() < tolerance, "{theta}°, {host:?}: arrival {t:.4} s against {plain:.4} s step by step");
        }
    }
}

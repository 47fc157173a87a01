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

/// What a host reads after steps cut to slivers: a pressure of the flow's own size. A sliver's
/// own p answers a divergence left by the steps before in a fraction of the time, ∝ 1/Δt
/// (137 ρ g d on the closed end after steps of 10⁻⁶ s, 10⁷ ρ g d after 10⁻¹¹ s, in the
/// robustness sweep); its impulse, weighted by its share of the stable step, is what the
/// pressure over that time was. Stepped freely the closed end reads 0.2–0.5 ρ g d, and no
/// particle can hold much more than the hydrostatic ρ g d with the nose's stagnation head
/// ½ ρ c² = ρ g d / 8 on top.
#[test]
fn the_pressure_after_a_hosts_slivers_is_the_flows_own() {
    let d = 0.05;
    let cfg = PipeConfig { length: 5.0 * d, height: d, particles_per_height: 8, ..Default::default() };
    let (tau, rho_g_d) = ((d / cfg.gravity).sqrt(), cfg.density * cfg.gravity * d);
    let mut s = Solver::new(SceneConfig::Pipe(cfg), Method::default()).unwrap();
    s.advance_to(5.0 * tau).unwrap();
    let (mut worst_wall, mut worst_particle) = (0.0f64, 0.0f64);
    for sliver in [1e-6, 1e-9] {
        for _ in 0..100 {
            s.advance_to(s.time() + sliver).unwrap();
            worst_wall = worst_wall.max(s.outputs().closed_end_pressure.abs() / rho_g_d);
            worst_particle = worst_particle.max(s.particles().p.iter().fold(0.0f64, |m, p| m.max(p.abs())) / rho_g_d);
        }
    }
    println!("after slivers: closed end up to {worst_wall:.3} ρgd, any particle up to {worst_particle:.3} ρgd");
    assert!(worst_wall < 1.0, "the closed end read {worst_wall} ρ g d");
    assert!(worst_particle < 2.0, "a particle read {worst_particle} ρ g d");
}

//! Test 2 of issue 2: a closed hydrostatic tank stays at rest.

use pipe_isph::{Method, SceneConfig, Solver, TankConfig};

#[test]
fn hydrostatic_tank_after_two_seconds() {
    tank_stays_hydrostatic(Method::default());
}

/// The study switches (docs/validation.md) keep the exact equilibrium: the consistent source is
/// zero on a lattice at rest, and shifting does nothing where nothing moves.
#[test]
fn hydrostatic_tank_with_the_study_switches() {
    use pipe_isph::config::ShiftNormalRemoval;
    tank_stays_hydrostatic(Method {
        consistent_source: true,
        shift_coefficient: 0.5,
        shift_coefficient_tension_near_surface: 2.0,
        shift_normal_removal: ShiftNormalRemoval::NearSurface,
        ..Default::default()
    });
}

#[test]
fn a_shift_coefficient_out_of_range_is_refused() {
    let cfg = TankConfig { width: 0.2, depth: 0.1, particles_per_depth: 8, density: 1000.0, gravity: 9.81 };
    for a in [-1.0, 11.0, f64::NAN] {
        let e = Solver::new(SceneConfig::Tank(cfg.clone()), Method { shift_coefficient: a, ..Default::default() }).err();
        assert!(matches!(e, Some(pipe_isph::Error::InvalidConfig(ref m)) if m.contains("shift_coefficient")), "A = {a}: {e:?}");
        let e =
            Solver::new(SceneConfig::Tank(cfg.clone()), Method { shift_coefficient_tension_near_surface: a, ..Default::default() }).err();
        assert!(
            matches!(e, Some(pipe_isph::Error::InvalidConfig(ref m)) if m.contains("shift_coefficient_tension_near_surface")),
            "A in tension = {a}: {e:?}"
        );
    }
}

fn tank_stays_hydrostatic(method: Method) {
    let (w, h, rho, g) = (0.2, 0.1, 1000.0, 9.81);
    let cfg = TankConfig { width: w, depth: h, particles_per_depth: 16, density: rho, gravity: g };
    let mut s = Solver::new(SceneConfig::Tank(cfg), method).unwrap();
    s.advance_to(2.0).unwrap();
    assert_eq!(s.time(), 2.0);
    let p = s.particles();
    let dx = s.spacing();
    let umax = p.u.iter().zip(p.v).map(|(u, v)| u.hypot(*v)).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for i in 0..p.x.len() {
        // away from the surface: more than three smoothing lengths below it
        if p.y[i] < h - 4.5 * dx {
            worst = worst.max((p.p[i] - rho * g * (h - p.y[i])).abs() / (rho * g * h));
        }
        assert!(p.x[i] >= 0.0 && p.x[i] <= w && p.y[i] >= 0.0, "particle {i} outside the box at ({}, {})", p.x[i], p.y[i]);
    }
    println!("tank: max |p − ρg(H − y)|/ρgH = {worst:.2e}, max |u|/√(gH) = {:.2e}", umax / (g * h).sqrt());
    assert!(worst < 0.01, "pressure off hydrostatic by {worst}");
    assert!(umax < 0.005 * (g * h).sqrt(), "largest speed {umax} m/s");
}

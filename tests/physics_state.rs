//! Determinism: a restored state stepped again gives bit-identical outputs, and the thread
//! count does not change a single bit.

use pipe_isph::{Error, Method, PipeConfig, SceneConfig, Solver};

fn scene() -> SceneConfig {
    SceneConfig::Pipe(PipeConfig { length: 0.4, height: 0.05, particles_per_height: 8, ..Default::default() })
}

/// The default step, and a shorter one (C = 0.1), whose steps carry the residual divergence of
/// the last projection into the next (`Method::residual_damping_cfl`).
const CFLS: [f64; 2] = [0.2, 0.1];

fn run(threads: usize, steps: usize, cfl: f64) -> Solver {
    let mut s = Solver::new(scene(), Method { threads, cfl, ..Default::default() }).unwrap();
    for _ in 0..steps {
        s.step().unwrap();
    }
    s
}

fn same(a: &Solver, b: &Solver) {
    assert_eq!(a.outputs(), b.outputs());
    let (pa, pb) = (a.particles(), b.particles());
    for (x, y) in [(pa.x, pb.x), (pa.y, pb.y), (pa.u, pb.u), (pa.v, pb.v), (pa.p, pb.p)] {
        assert_eq!(x.len(), y.len());
        assert!(x.iter().zip(y).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

#[test]
fn thread_count_does_not_change_a_bit() {
    for cfl in CFLS {
        same(&run(1, 120, cfl), &run(2, 120, cfl));
    }
}

#[test]
fn restored_state_continues_bit_identically() {
    for cfl in CFLS {
        let mut a = run(0, 60, cfl);
        let saved = a.save_state();
        for _ in 0..60 {
            a.step().unwrap();
        }
        let mut b = Solver::new(scene(), Method { cfl, ..Default::default() }).unwrap();
        b.restore_state(&saved).unwrap();
        for _ in 0..60 {
            b.step().unwrap();
        }
        same(&a, &b);
    }
    let saved = run(0, 60, CFLS[0]).save_state();
    let mut b = Solver::new(scene(), Method::default()).unwrap();
    // a foreign or truncated byte string is refused
    assert!(matches!(b.restore_state(b"hello world, not a state"), Err(Error::BadState(_))));
    assert!(matches!(b.restore_state(&saved[..saved.len() / 2]), Err(Error::BadState(_))));
    let mut longer = saved.clone();
    longer.push(0);
    assert!(matches!(b.restore_state(&longer), Err(Error::BadState(_))));
    // one bit flipped anywhere (the sweep restored and stepped four of six such states)
    for at in [12, saved.len() / 3, saved.len() / 2, saved.len() - 9, saved.len() - 1] {
        let mut flipped = saved.clone();
        flipped[at] ^= 0x10;
        assert!(matches!(b.restore_state(&flipped), Err(Error::BadState(_))), "a bit flipped at byte {at} of {} was restored", saved.len());
    }
    b.restore_state(&saved).unwrap();
}

/// A target time no run could step to is an error that names it, not a step of zero length.
#[test]
fn an_unreachable_target_time_is_refused_by_name() {
    let mut s = Solver::new(scene(), Method::default()).unwrap();
    match s.advance_to(1e308) {
        Err(Error::InvalidConfig(m)) => assert!(m.contains("target time") && m.contains("too far"), "{m}"),
        other => panic!("advance_to(1e308) gave {other:?}"),
    }
    assert_eq!(s.time(), 0.0);
}

#[test]
fn advance_to_lands_exactly_and_outputs_are_finite() {
    let mut s = Solver::new(scene(), Method::default()).unwrap();
    s.advance_to(0.0123).unwrap();
    assert_eq!(s.time(), 0.0123);
    let o = s.outputs();
    for v in [o.outflow_rate, o.front_position, o.front_speed, o.froude_number, o.cavity_depth, o.liquid_volume, o.closed_end_pressure] {
        assert!(v.is_finite());
    }
    assert!(s.step_limited(-1.0).is_err());
    assert!(s.advance_to(f64::NAN).is_err());
}

//! Tests 4 and 5 of issue 2: the horizontal tube against Benjamin (1968). The L/d = 20 run is
//! at 28 particles across d (≈ 3 min on 2 cores): at 28 ppd, 2026-12-15: Fr 0.4899, h/d 0.4937,
//! q 1.014, arrival 40.6 √(d/g); Benjamin at that h/d 0.4979.

use pipe_isph::theory::BenjaminNose;
use pipe_isph::{Method, PipeConfig, SceneConfig, Solver};

/// What a horizontal run measured while the nose travelled from `from`·L to `to`·L.
#[derive(Debug)]
struct Run {
    /// Fr by passage time over the stretch: (from − to) L / Δt / √(g d).
    fr: f64,
    /// Largest reading of the observer's Froude number over the stretch.
    fr_max: f64,
    /// Mean h/d over the stretch.
    a: f64,
    /// Mean q / (0.25 √(g d³)) over the stretch.
    q: f64,
    /// Head of the still liquid ahead of the nose above the cavity's, in units of d, from the
    /// mean closed-end pressure over the stretch: p_ce = ρ g d/2 − ρ c²/2 + β ρ g d.
    beta: f64,
    /// Nose arrival at the closed end [√(d/g)], if the run went that far.
    arrival: Option<f64>,
    /// The face's rms distance from Benjamin's exact face, in particle rows dy (`face_rows`),
    /// averaged over the nose's passage of 0.7, 0.6, 0.5 and 0.4 L.
    face_rows: f64,
}

/// Benjamin's exact nose, computed once.
fn exact_nose() -> &'static BenjaminNose {
    static NOSE: std::sync::OnceLock<BenjaminNose> = std::sync::OnceLock::new();
    NOSE.get_or_init(|| BenjaminNose::solve(30).expect("the exact nose converges"))
}

/// The rms distance, in particle rows dy, of the nose's face from Benjamin's exact face
/// (`BenjaminNose::fit`); NaN if the fit found no face.
fn face_rows(s: &Solver, d: f64) -> f64 {
    let (p, dy) = (s.particles(), s.particle_volume() / s.spacing());
    exact_nose().fit(p.x, p.y, p.free_surface, s.outputs().front_position, d, dy).map_or(f64::NAN, |f| f.rms / dy)
}

fn run(ppd: u32, ld: f64, d: f64, from: f64, to: f64, to_the_end: bool) -> Run {
    run_at(ppd, ld, d, from, to, to_the_end, 0.2)
}

/// `run` at the Courant number `cfl`.
fn run_at(ppd: u32, ld: f64, d: f64, from: f64, to: f64, to_the_end: bool, cfl: f64) -> Run {
    let g = 9.81;
    let l = ld * d;
    let cfg = PipeConfig { length: l, height: d, particles_per_height: ppd, gravity: g, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Pipe(cfg.clone()), Method { cfl, ..Default::default() }).unwrap();
    let tau = (d / g).sqrt();
    let (mut fr_max, mut a, mut q, mut pce, mut n) = (0.0f64, 0.0, 0.0, 0.0, 0);
    let (mut t_from, mut t_to) = (None, None);
    let (mut faces, mut next_face) = (Vec::new(), 0.7);
    while s.time() < 4.0 * ld * tau {
        s.step().unwrap();
        let o = s.outputs();
        let xf = o.front_position;
        if t_from.is_none() && xf <= from * l {
            t_from = Some(o.time);
        }
        if t_from.is_some() && t_to.is_none() {
            fr_max = fr_max.max(o.froude_number);
            a += o.cavity_depth / d;
            q += o.outflow_rate / (0.25 * (g * d * d * d).sqrt());
            pce += o.closed_end_pressure;
            n += 1;
            if xf <= next_face * l && next_face > to + 0.05 {
                faces.push(face_rows(&s, d));
                next_face -= 0.1;
            }
            if xf <= to * l {
                t_to = Some(o.time);
                if !to_the_end {
                    break;
                }
            }
        }
        if s.observer().unwrap().nose_arrival_time().is_some() {
            break;
        }
    }
    let (t0, t1) = (t_from.expect("nose never reached the start of the stretch"), t_to.expect("nose never reached the end"));
    let fr = (from - to) * l / (t1 - t0) / (g * d).sqrt();
    let r = Run {
        fr,
        fr_max,
        a: a / n as f64,
        q: q / n as f64,
        beta: pipe_isph::observe::head_above_cavity(pce / n as f64, fr, &cfg),
        arrival: s.observer().unwrap().nose_arrival_time().map(|t| t / tau),
        face_rows: faces.iter().sum::<f64>() / faces.len() as f64,
    };
    println!("{ppd} particles across d, L/d {ld}, d {d} m, C {cfl}: {r:?}");
    r
}

/// Benjamin's momentum balance with a stagnation point on the top wall.
fn benjamin_fr(a: f64) -> f64 {
    (a * (1.0 - a) * (1.0 + a) / (2.0 - a)).sqrt()
}

/// Particles across d of the L/d = 20 runs of tests 4 and 5. At 20 across d, the default
/// scene's resolution, Fr and h/d are within 0.6% of ½ since the surface pressure is taken
/// from its gradient, but the nose's face lies 0.49 rows from Benjamin's, on the shape test's
/// half-row bound; at 28 no bound sits within its margin (docs/validation.md, "The surface
/// pressure from its gradient").
const PPD_LONG: u32 = 28;

/// The L/d = 20 run of tests 4 and 5, made once (the first test to ask runs it, the other waits).
fn long_run() -> &'static Run {
    static RUN: std::sync::OnceLock<Run> = std::sync::OnceLock::new();
    RUN.get_or_init(|| run(PPD_LONG, 20.0, 0.05, 0.8, 0.3, true))
}

#[test]
fn horizontal_tube_follows_benjamin() {
    let r = long_run();
    assert!((r.fr - 0.5).abs() < 0.03 * 0.5, "Fr {}", r.fr);
    assert!((r.a - 0.5).abs() < 0.03 * 0.5, "h/d {}", r.a);
    assert!((r.q - 1.0).abs() < 0.05, "q {}", r.q);
    let arrival = r.arrival.expect("nose did not reach the closed end");
    assert!((arrival - 40.0).abs() < 0.04 * 40.0, "arrival {arrival} √(d/g)");
    assert!(r.fr_max <= 0.5273, "Fr reached {}", r.fr_max);
}

/// Froude similarity: the same tube at d = 0.05 m and d = 0.5 m gives the same Fr within 1%.
#[test]
fn froude_similarity() {
    let small = run(10, 10.0, 0.05, 0.8, 0.4, false);
    let large = run(10, 10.0, 0.5, 0.8, 0.4, false);
    assert!((small.fr - large.fr).abs() < 0.01 * small.fr, "Fr {} vs {}", small.fr, large.fr);
}

/// Benjamin's momentum balance: the measured Fr and a = h/d of the same run agree within 0.01.
#[test]
fn momentum_balance() {
    let r = long_run();
    assert!((r.fr - benjamin_fr(r.a)).abs() < 0.01, "Fr {} vs Benjamin {} at a = {}", r.fr, benjamin_fr(r.a), r.a);
}

/// Benjamin's nose for the head it is given: with the still liquid ahead at a head β d above
/// the cavity's (top-wall pressure −ρc²/2 + β ρ g d), mass, momentum and Bernoulli give exactly
/// Fr = ½ + β. What the head does not explain, Fr − ½ − β, is the nose's own error: +0.0049 at
/// 28 across d since the surface pressure is taken from its gradient (+0.0086 before), and it
/// stays near +0.0045 up to 56 across d (docs/validation.md, "The limit is not ½").
#[test]
fn nose_runs_at_the_speed_its_head_allows() {
    let r = long_run();
    let rest = r.fr - 0.5 - r.beta;
    assert!(rest.abs() < 0.015, "Fr {} against ½ + β = {} (β = {}): {rest:+} unexplained", r.fr, 0.5 + r.beta, r.beta);
}

/// The nose's shape against Benjamin's exact nose (`theory::BenjaminNose`, computed apart from
/// the particles): the face from the top wall down to 0.55 d lies within half a particle row
/// (rms) of the exact face. The free-surface particles sit about half a row inside the surface,
/// which the fitted apex takes up along the inclined face; what is left is the face's shape
/// and the particles' scatter.
#[test]
fn nose_has_benjamins_shape() {
    let r = long_run();
    assert!(r.face_rows < 0.5, "the face lies {} rows (rms) from Benjamin's", r.face_rows);
}

/// A consistent scheme's answer must not hang on the time step: halving it may move the nose's
/// speed by far less than the 2% the issue allows at the default resolution. Failed until the
/// thirteenth session, with the contact cone's nose 0.0114 faster at C = 0.2 than at 0.1 (0.4972
/// against 0.4858): every step projected again the divergence the last one had left, one
/// damping kick per step. `Method { residual_damping_cfl: 0.0, .. }` (that scheme) still fails
/// it (docs/validation.md, "The time step was a damping rate").
#[test]
fn nose_speed_does_not_hang_on_the_time_step() {
    let fine = run_at(14, 10.0, 0.05, 0.8, 0.3, false, 0.1);
    let coarse = run_at(14, 10.0, 0.05, 0.8, 0.3, false, 0.2);
    assert!((fine.fr - coarse.fr).abs() < 0.005, "Fr {} at C = 0.1, {} at C = 0.2", fine.fr, coarse.fr);
}

/// Failed until the tenth session (C = 0.01 diverged at step 708, t = 0.060 s): a pressure spike
/// next to the free surface pushed its own particle into the liquid (docs/validation.md, "The
/// spike's push on itself"); `Method { gradient_about_neighbour_fit: false, .. }` still fails it.
#[test]
fn a_smaller_step_is_not_less_stable() {
    // the default step runs this short, coarse tube to the closed end; a twentieth of it must
    // too (a consistent scheme converges as Δt → 0, it does not blow up)
    for cfl in [0.2, 0.01] {
        let r = run_at(10, 5.0, 0.05, 0.8, 0.3, true, cfl);
        assert!(r.arrival.is_some(), "C = {cfl}: the nose did not reach the closed end: {r:?}");
    }
}

//! Test 3 of issue 2: the first pressure solve after the opening matches the exact solution
//! on the closed end, p = ρg(d/2 − y) (for L ≥ 5d the opening's influence there is ~e^{−5π}).

use pipe_isph::{Method, PipeConfig, SceneConfig, Solver};

fn first_solve(ppd: u32) -> (f64, f64) {
    let (d, rho, g) = (0.05, 1000.0, 9.81);
    let cfg = PipeConfig { length: 6.0 * d, height: d, particles_per_height: ppd, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Pipe(cfg), Method::default()).unwrap();
    s.step().unwrap();
    let p = s.particles();
    let dx = s.spacing();
    let (mut worst, mut mean, mut n) = (0.0f64, 0.0, 0);
    for i in 0..p.x.len() {
        if p.x[i] < dx {
            let exact = rho * g * (0.5 * d - p.y[i]);
            worst = worst.max((p.p[i] - exact).abs() / (rho * g * d));
            mean += p.p[i] - exact;
            n += 1;
        }
    }
    (worst, mean / n as f64 / (rho * g * d))
}

#[test]
fn closed_end_pressure_at_t0_plus() {
    for ppd in [10, 20] {
        let (worst, mean) = first_solve(ppd);
        println!("{ppd} particles across d: max |p − ρg(d/2 − y)|/ρgd = {worst:.2e}, mean {mean:.2e}");
        assert!(worst < 0.02, "{ppd}: closed-end pressure off by {worst} ρgd");
        assert!(mean.abs() < 0.01, "{ppd}: mean closed-end pressure off by {mean} ρgd");
    }
}

//! The closed hydrostatic tank at rest for longer than its test's 2 s: prints, every 0.5 s, the
//! largest speed over √(gH) and the largest pressure error below the surface rows over ρgH.
//! A surface condition that feeds on the particles' own disorder shows here as a speed that
//! grows.
//!
//!     cargo run --release --example tank [-- rows=16 until=10 surface=gradient|hydrostatic depth=half-row|spacing]
//!
//! `surface=hydrostatic` gives the free-surface particles ρ (−g·n)⁺ dy/2 (the scheme before the
//! eighteenth session) instead of the value from their pressure gradient; `depth=half-row`
//! puts their centres half a row, dy/2, inside the surface (the default until the twentieth
//! session) instead of V/(2s), s their spacing along it (`Method::surface_depth_from_spacing`).

#[path = "support/mod.rs"]
mod support;

use pipe_isph::{Method, SceneConfig, Solver, TankConfig};

fn main() {
    let arg = |key: &str| std::env::args().skip(1).find_map(|a| a.strip_prefix(&format!("{key}=")).map(str::to_owned));
    let rows: u32 = arg("rows").map_or(16, |s| s.parse().expect("rows=<particles across the depth>"));
    let until: f64 = arg("until").map_or(10.0, |s| s.parse().expect("until=<seconds>"));
    let from_gradient = match arg("surface").as_deref() {
        None | Some("gradient") => true,
        Some("hydrostatic") => false,
        Some(s) => panic!("surface={s}: gradient or hydrostatic"),
    };
    let depth_from_spacing = arg("depth")
        .map_or(Ok(Method::default().surface_depth_from_spacing), |v| support::depth_from_spacing(&v))
        .unwrap_or_else(|e| panic!("{e}"));
    let (w, h, rho, g) = (0.2, 0.1, 1000.0, 9.81);
    let cfg = TankConfig { width: w, depth: h, particles_per_depth: rows, density: rho, gravity: g };
    let method =
        Method { surface_pressure_from_gradient: from_gradient, surface_depth_from_spacing: depth_from_spacing, ..Default::default() };
    let mut s = Solver::new(SceneConfig::Tank(cfg), method).expect("tank");
    println!("| t [s] | largest speed / √(gH) | largest pressure error / ρgH |");
    println!("|---|---|---|");
    let mut t = 0.0;
    while t < until {
        t = (t + 0.5f64).min(until);
        s.advance_to(t).expect("the tank diverged");
        let p = s.particles();
        let umax = p.u.iter().zip(p.v).map(|(u, v)| u.hypot(*v)).fold(0.0, f64::max);
        let below = h - 4.5 * s.spacing();
        let worst =
            (0..p.x.len()).filter(|&i| p.y[i] < below).map(|i| (p.p[i] - rho * g * (h - p.y[i])).abs() / (rho * g * h)).fold(0.0, f64::max);
        println!("| {t:.1} | {:.2e} | {worst:.2e} |", umax / (g * h).sqrt());
    }
}

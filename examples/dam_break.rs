//! The dam break of Martin & Moyce (1952) at several resolutions: the surge front Z = x/a
//! against T = t √(2g/a), beside the experiment's points. For each resolution it prints Z at the
//! experiment's times and the lag, the time the simulated front reaches each of the
//! experiment's Z earlier than the experiment did: a lag that is the same at every point and
//! at every resolution is a shifted time origin, not a different flow.
//!
//!     cargo run --release --example dam_break [-- ppw=10,20,40 tank=6 depth=half-row|spacing name=dam_break]
//!
//! `tank` is the tank's length in column widths. Martin & Moyce's plane was long; in
//! Koshizuka & Oka's tank of 4 (the test's) the surge meets the far wall at T ≈ 2.8, before
//! the experiment's last points. Writes out/<name>.csv and out/<name>.png.

mod support;

use pipe_isph::observe::{self, surge_front};
use pipe_isph::reference::MARTIN_MOYCE_SURGE as MARTIN_MOYCE;
use pipe_isph::{DamBreakConfig, Method, SceneConfig, Solver};
use plotters::prelude::*;
use std::io::Write;
use support::plot;

/// Sampling interval in T.
const DT_SAMPLE: f64 = 0.02;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |key: &str| std::env::args().skip(1).find_map(|a| a.strip_prefix(&format!("{key}=")).map(str::to_owned));
    let ppws: Vec<u32> =
        arg("ppw").unwrap_or_else(|| "10,20,40".into()).split(',').map(|s| s.parse().expect("ppw=<particles across a>,…")).collect();
    let tank: f64 = arg("tank").map_or(6.0, |s| s.parse().expect("tank=<length in a>"));
    let name = arg("name").unwrap_or_else(|| "dam_break".into());
    let spacing = match arg("depth") {
        Some(v) => support::depth_from_spacing(&v)?,
        None => Method::default().surface_depth_from_spacing,
    };
    let (a, g): (f64, f64) = (0.1, 9.81);
    let scale = (2.0 * g / a).sqrt();
    // the far wall stops the surge: sample until the front is within 0.1 a of it
    let t_end = MARTIN_MOYCE.last().unwrap().0 + 0.1;
    std::fs::create_dir_all("out")?;
    let mut csv = std::fs::File::create(format!("out/{name}.csv"))?;
    writeln!(csv, "ppw,T,Z,kinetic_over_released")?;
    let mut curves = vec![];
    for &ppw in &ppws {
        let started = std::time::Instant::now();
        let cfg = DamBreakConfig { column_width: a, tank_length: tank * a, particles_per_width: ppw, density: 1000.0, gravity: g };
        let mut s = Solver::new(SceneConfig::DamBreak(cfg), Method { surface_depth_from_spacing: spacing, ..Default::default() })?;
        let mut curve = vec![(0.0, 1.0)];
        let mut energy = vec![(0.0, f64::NAN)];
        let energies = |s: &Solver| {
            let p = s.particles();
            observe::energies(p.y, p.u, p.v, s.particle_volume(), g, s.last_dt())
        };
        let ep0 = energies(&s).1;
        // natural steps, none cut short to land on a sample time: the energy balance takes the
        // positions half the last step back
        let mut next = DT_SAMPLE;
        while s.time() * scale < t_end {
            s.step()?;
            let t_nd = s.time() * scale;
            if t_nd < next {
                continue;
            }
            next += DT_SAMPLE;
            let p = s.particles();
            let z = surge_front(p.x, p.y, s.spacing()) / a;
            if z > tank - 0.1 {
                break;
            }
            // inviscid: the kinetic energy is the potential energy released (per unit density)
            let (ek, ep) = energies(&s);
            let ratio = ek / (ep0 - ep);
            writeln!(csv, "{ppw},{t_nd:.4},{z:.5},{ratio:.5}")?;
            curve.push((t_nd, z));
            energy.push((t_nd, ratio));
        }
        println!("\n{ppw} particles across a ({:.0} s):", started.elapsed().as_secs_f64());
        println!("| T | Z, Martin & Moyce | Z, ISPH | error | lag in T | E_k / ΔE_p |");
        println!("|---|---|---|---|---|---|");
        for &(t, z) in MARTIN_MOYCE.iter().filter(|m| m.0 >= 1.0) {
            let zs = interpolate(&curve, t);
            let lag = time_at(&curve, z).map(|ts| t - ts);
            let ek = interpolate(&energy, t);
            let cell = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("—".into(), f);
            println!(
                "| {t:.2} | {z:.2} | {} | {} | {} | {} |",
                cell(zs, &|v| format!("{v:.3}")),
                cell(zs, &|v| format!("{:+.1}%", 100.0 * (v - z) / z)),
                cell(lag, &|v| format!("{v:.3}")),
                cell(ek, &|v| format!("{v:.4}"))
            );
        }
        curves.push((ppw, curve));
    }
    if plot::init_font() {
        chart(&curves, &name, tank)?;
        eprintln!("wrote out/{name}.csv and out/{name}.png");
    }
    Ok(())
}

/// Z at T along a sampled curve, None past its end.
fn interpolate(curve: &[(f64, f64)], t: f64) -> Option<f64> {
    let k = curve.windows(2).position(|w| w[0].0 <= t && t <= w[1].0)?;
    let ((t0, z0), (t1, z1)) = (curve[k], curve[k + 1]);
    Some(z0 + (z1 - z0) * (t - t0) / (t1 - t0))
}

/// The first T at which the front reaches Z, None if it never does.
fn time_at(curve: &[(f64, f64)], z: f64) -> Option<f64> {
    let k = curve.windows(2).position(|w| w[0].1 < z && z <= w[1].1)?;
    let ((t0, z0), (t1, z1)) = (curve[k], curve[k + 1]);
    Some(t0 + (t1 - t0) * (z - z0) / (z1 - z0))
}

/// Z(T) at each resolution, the experiment's points, and the test's window T ≥ 1.5.
fn chart(curves: &[(u32, Vec<(f64, f64)>)], name: &str, tank: f64) -> Result<(), Box<dyn std::error::Error>> {
    let path = format!("out/{name}.png");
    let root = BitMapBackend::new(&path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut c = ChartBuilder::on(&root)
        .caption(format!("Dam break, column a × 2a, tank {tank} a: the surge front"), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0f64..3.2, 1.0f64..tank.min(4.5))?;
    c.configure_mesh().x_desc("T = t √(2g/a)").y_desc("Z = x / a").draw()?;
    for (k, (ppw, curve)) in curves.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        plot::labelled_line(&mut c, curve, &[], colour, false, format!("ISPH, {ppw} particles across a"))?;
    }
    c.draw_series(MARTIN_MOYCE.iter().map(|&p| TriangleMarker::new(p, 6, BLACK.filled())))?
        .label("Martin & Moyce (1952)")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
    c.draw_series(DashedLineSeries::new([(1.5, 1.0), (1.5, tank.min(4.5))], 5, 4, BLACK.stroke_width(1)))?;
    c.configure_series_labels().position(SeriesLabelPosition::UpperLeft).background_style(WHITE).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

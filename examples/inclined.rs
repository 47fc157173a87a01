//! The nose speed against the inclination: the tube at several angles (open end lower), each run
//! from the opening until the nose reaches the closed end, beside the paper's Tables 5 and 6.
//!
//!     cargo run --release --example inclined [-- angles=0,8,30,45,80,90 ppd=14 ratio=10 depth=half-row|spacing]
//!
//! `depth=half-row` puts the free-surface particles' centres half a row, dy/2, inside the
//! surface (the default until the twentieth session) instead of V/(2s), s their spacing along
//! it (`Method::surface_depth_from_spacing`, the default).
//!
//! Prints a Markdown table (for docs/validation.md): the drift Froude number c/√(gd) from the
//! nose's passage time from 0.8 L to 0.3 L, the depth-based one (eq. 40 re-derived, mean over the
//! same stretch), h/d, the arrival time in √(d/g), and where the cavity sits behind the nose
//! (liquid fraction of the bottom, middle and top thirds of the cross-section half a d behind
//! it). Writes out/inclined.csv, out/inclined.png (Fr against θ) and out/inclined_<θ>.png
//! (particles coloured by pressure when the nose is at mid-length).

#[path = "support/mod.rs"]
mod support;

use support::{plot, summary};

use pipe_isph::{Method, Outputs, PipeConfig, SceneConfig, Solver};
use plotters::prelude::*;
use std::io::Write;
use std::time::Instant;

/// The paper's own ISPH results, Table 5 (its Fr₁ of eq. 40).
const PAPER_TABLE_5: [(f64, f64); 4] = [(8.0, 0.7434), (30.0, 0.7682), (45.0, 0.5651), (80.0, 0.5431)];

struct Row {
    angle: f64,
    wall: f64,
    froude: f64,
    froude_depth: f64,
    depth_ratio: f64,
    arrival: f64,
    /// Liquid fraction of the bottom, middle and top thirds half a d behind the nose.
    thirds: [f64; 3],
    failure: Option<String>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut angles = vec![0.0, 8.0, 30.0, 45.0, 80.0, 90.0];
    let mut ppd = 14u32;
    let mut ratio = 10.0;
    let mut method = Method::default();
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').ok_or("expected key=value")?;
        match key {
            "angles" => angles = value.split(',').map(str::parse).collect::<Result<_, _>>()?,
            "ppd" => ppd = value.parse()?,
            "ratio" => ratio = value.parse()?,
            "depth" => method.surface_depth_from_spacing = support::depth_from_spacing(value)?,
            _ => return Err(format!("unknown key {key}").into()),
        }
    }
    std::fs::create_dir_all("out")?;
    let fonts = plot::init_font();
    let mut rows = Vec::new();
    for &angle in &angles {
        let mut cfg = PipeConfig { particles_per_height: ppd, inclination_deg: angle, ..Default::default() };
        cfg.length = ratio * cfg.height;
        eprintln!("running θ = {angle}° ...");
        rows.push(run(cfg, &method, fonts)?);
    }
    let depth = if method.surface_depth_from_spacing { "the surface depth from the spacing" } else { "the half-row surface depth" };
    println!("{ppd} particles across d, L/d = {ratio}, Method::default() with {depth}");
    println!();
    println!("| θ [°] | Fr = c/√(gd) (passage) | Fr eq. (40) re-derived | paper Table 5 | h/d | arrival [√(d/g)] | liquid in bottom / middle / top third | wall time [s] |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut csv = std::fs::File::create("out/inclined.csv")?;
    writeln!(csv, "angle_deg,froude,froude_depth,depth_ratio,arrival_tau,bottom,middle,top,wall_s,failure")?;
    for r in &rows {
        let paper = PAPER_TABLE_5.iter().find(|p| p.0 == r.angle).map_or("".to_string(), |p| format!("{:.4}", p.1));
        let fail = r.failure.clone().unwrap_or_default();
        println!(
            "| {} | {:.4} | {:.4} | {paper} | {:.3} | {:.2} | {:.2} / {:.2} / {:.2} | {:.1} |{}",
            r.angle,
            r.froude,
            r.froude_depth,
            r.depth_ratio,
            r.arrival,
            r.thirds[0],
            r.thirds[1],
            r.thirds[2],
            r.wall,
            if fail.is_empty() { String::new() } else { format!(" failed: {fail}") }
        );
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},\"{}\"",
            r.angle,
            r.froude,
            r.froude_depth,
            r.depth_ratio,
            r.arrival,
            r.thirds[0],
            r.thirds[1],
            r.thirds[2],
            r.wall,
            fail.replace('"', "'")
        )?;
    }
    if fonts {
        chart(&rows)?;
        eprintln!("wrote out/inclined.csv, out/inclined.png, out/inclined_<θ>.png");
    }
    Ok(())
}

fn run(cfg: PipeConfig, method: &Method, fonts: bool) -> Result<Row, Box<dyn std::error::Error>> {
    let (d, g, l) = (cfg.height, cfg.gravity, cfg.length);
    let tau = (d / g).sqrt();
    let started = Instant::now();
    let mut series: Vec<Outputs> = Vec::new();
    let mut thirds = [f64::NAN; 3];
    let mut solver = Solver::new(SceneConfig::Pipe(cfg.clone()), method.clone())?;
    let mut failure = None;
    loop {
        let o = solver.outputs();
        series.push(o);
        if thirds[0].is_nan() && o.front_position < 0.5 * l {
            thirds = cross_section(&solver, o.front_position + 0.5 * d, d);
            if fonts {
                let path = format!("out/inclined_{}.png", cfg.inclination_deg);
                plot::pressure_snapshot(path.as_ref(), &solver.particles(), l, d, o.front_position, o.time, &[])?;
            }
        }
        if solver.observer().and_then(|ob| ob.nose_arrival_time()).is_some() || o.time >= 100.0 * (l / d) * tau {
            break;
        }
        if let Err(e) = solver.advance_to(o.time + 0.05 * tau) {
            failure = Some(e.to_string());
            break;
        }
    }
    let s = summary::summarize(&series, &cfg);
    let stretch: Vec<&Outputs> = series.iter().filter(|o| o.front_position < 0.8 * l && o.front_position > 0.3 * l).collect();
    let froude_depth = stretch.iter().map(|o| o.froude_number_depth).sum::<f64>() / stretch.len().max(1) as f64;
    let arrival = solver.observer().and_then(|ob| ob.nose_arrival_time()).map_or(f64::NAN, |t| t / tau);
    Ok(Row {
        angle: cfg.inclination_deg,
        wall: started.elapsed().as_secs_f64(),
        froude: s.froude_passage,
        froude_depth,
        depth_ratio: s.depth_ratio,
        arrival,
        thirds,
        failure,
    })
}

/// Liquid area fraction of the bottom, middle and top thirds of the slab x ± d/4.
fn cross_section(solver: &Solver, x: f64, d: f64) -> [f64; 3] {
    let p = solver.particles();
    let mut n = [0usize; 3];
    for (&xi, &yi) in p.x.iter().zip(p.y) {
        if (xi - x).abs() < 0.25 * d && (0.0..d).contains(&yi) {
            n[((3.0 * yi / d) as usize).min(2)] += 1;
        }
    }
    let full = (0.5 * d) * (d / 3.0) / solver.particle_volume();
    n.map(|k| (k as f64 / full).min(1.0))
}

/// Fr against θ: the drift Froude number of these runs, the depth-based one, and Table 5.
fn chart(rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new("out/inclined.png", (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut c = ChartBuilder::on(&root)
        .caption("Froude number against inclination", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..92.0, 0.0..0.9)?;
    c.configure_mesh().x_desc("inclination θ [°]").y_desc("Fr").draw()?;
    let ok: Vec<&Row> = rows.iter().filter(|r| r.failure.is_none() && r.froude.is_finite()).collect();
    c.draw_series(LineSeries::new(ok.iter().map(|r| (r.angle, r.froude)), BLUE.stroke_width(2)))?
        .label("c/√(gd), this solver")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    c.draw_series(ok.iter().map(|r| Circle::new((r.angle, r.froude), 4, BLUE.filled())))?;
    c.draw_series(LineSeries::new(ok.iter().map(|r| (r.angle, r.froude_depth)), GREEN.stroke_width(2)))?
        .label("eq. (40) re-derived, this solver")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN.stroke_width(2)));
    c.draw_series(PAPER_TABLE_5.iter().map(|&(a, f)| Cross::new((a, f), 6, RED.stroke_width(2))))?
        .label("paper, Table 5")
        .legend(|(x, y)| Cross::new((x + 10, y), 6, RED.stroke_width(2)));
    c.draw_series(std::iter::once(Circle::new((0.0, 0.5), 6, BLACK.stroke_width(2))))?
        .label("Benjamin 1968, θ = 0")
        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.stroke_width(2)));
    c.draw_series([0.23, 0.32].map(|f| TriangleMarker::new((90.0, f), 6, BLACK.filled())))?
        .label("plane bubble at 90°: symmetric 0.23, against a wall 0.32")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
    c.configure_series_labels().position(SeriesLabelPosition::LowerLeft).background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

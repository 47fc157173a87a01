//! The time step as an accuracy parameter: the nose's Froude number against the Courant number C
//! ((U + g Δt) Δt = C dx, U = max|u|), with and without the contact corner's cone, at one or more resolutions.
//! A scheme whose answer hangs on C shows it here at a glance.
//!
//!     cargo run --release --example time_step [-- ppd=14,20 cfl=0.05,0.1,0.2,0.3 cone=on,off ratio=10 source=plain damping=0.2 name=time_step]
//!
//! `damping=<C_τ>` sets `Method::residual_damping_cfl` (default 0.2; 0 projects the last
//! projection's residual again at every step, the scheme before the thirteenth session).
//! `source=consistent` runs every case with `Method::consistent_source` (the PPE source less the
//! last projection's residual).
//!
//! Prints a Markdown table (for docs/validation.md) and writes out/<name>.csv and out/<name>.png
//! (Fr by passage against C, one curve per resolution and cone setting, Benjamin's ½ marked).

#[path = "support/mod.rs"]
mod support;

use support::{closed_end_run, plot, summary};

use pipe_isph::{Method, PipeConfig};
use plotters::prelude::*;
use std::io::Write;

struct Row {
    ppd: u32,
    cone: bool,
    cfl: f64,
    wall: f64,
    steps: u64,
    summary: Option<summary::Summary>,
    failure: Option<String>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut resolutions = vec![14u32, 20];
    let mut cfls = vec![0.05, 0.1, 0.2, 0.3];
    let mut cones = vec![true, false];
    let mut ratio = 10.0;
    let mut name = String::from("time_step");
    let mut consistent = false;
    let mut damping = Method::default().residual_damping_cfl;
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').ok_or("expected key=value")?;
        match key {
            "ppd" => resolutions = value.split(',').map(str::parse).collect::<Result<_, _>>()?,
            "cfl" => cfls = value.split(',').map(str::parse).collect::<Result<_, _>>()?,
            "cone" => cones = value.split(',').map(|s| s == "on").collect(),
            "ratio" => ratio = value.parse()?,
            "name" => name = value.to_string(),
            "source" => consistent = value == "consistent",
            "damping" => damping = value.parse()?,
            _ => return Err(format!("unknown key {key}").into()),
        }
    }
    std::fs::create_dir_all("out")?;
    let mut rows = Vec::new();
    for &ppd in &resolutions {
        for &cone in &cones {
            for &cfl in &cfls {
                let cfg = closed_end_run::tube(ppd, ratio);
                let method =
                    Method { contact_cone: cone, cfl, consistent_source: consistent, residual_damping_cfl: damping, ..Default::default() };
                eprintln!("running {ppd} particles across d, cone {}, C = {cfl} ...", closed_end_run::on_off(cone));
                rows.push(run(cfg, method));
            }
        }
    }
    println!("| particles across d | cone | C | steps | wall time [s] | Fr (passage) | h/d | arrival / theory |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut csv = std::fs::File::create(format!("out/{name}.csv"))?;
    writeln!(csv, "ppd,cone,cfl,steps,wall_s,froude,depth_ratio,arrival_ratio,failure")?;
    for r in &rows {
        let s = r.summary.unwrap_or_default();
        let fail = r.failure.clone().unwrap_or_default();
        let cone = closed_end_run::on_off(r.cone);
        println!(
            "| {} | {cone} | {} | {} | {:.1} | {:.4} | {:.4} | {:.4} |{}",
            r.ppd,
            r.cfl,
            r.steps,
            r.wall,
            s.froude_passage,
            s.depth_ratio,
            s.arrival_ratio,
            closed_end_run::failed_suffix(&fail)
        );
        writeln!(
            csv,
            "{},{cone},{},{},{},{},{},{},\"{}\"",
            r.ppd,
            r.cfl,
            r.steps,
            r.wall,
            s.froude_passage,
            s.depth_ratio,
            s.arrival_ratio,
            fail.replace('"', "'")
        )?;
    }
    if plot::init_font() {
        let variant = if consistent { String::from(", consistent source") } else { format!(", residual damping C_τ = {damping}") };
        chart(&rows, &name, ratio, &variant)?;
        eprintln!("wrote out/{name}.csv and out/{name}.png");
    }
    Ok(())
}

fn run(cfg: PipeConfig, method: Method) -> Row {
    let (ppd, cone, cfl) = (cfg.particles_per_height, method.contact_cone, method.cfl);
    let (series, wall, result) = closed_end_run::run_to_closed_end(&cfg, method);
    let steps = series.last().map_or(0, |o| o.steps);
    match result {
        Ok(steps) => Row { ppd, cone, cfl, wall, steps, summary: Some(summary::summarize(&series, &cfg)), failure: None },
        Err(e) => Row { ppd, cone, cfl, wall, steps, summary: None, failure: Some(e.to_string()) },
    }
}

/// Fr by passage against C, one line per (resolution, cone), solid with the cone, dashed
/// without; Benjamin's ½ and the issue's ±2% band drawn across.
fn chart(rows: &[Row], name: &str, ratio: f64, variant: &str) -> Result<(), Box<dyn std::error::Error>> {
    let ok: Vec<&Row> = rows.iter().filter(|r| r.summary.is_some_and(|s| s.froude_passage > 0.0)).collect();
    let fr = |r: &Row| r.summary.unwrap().froude_passage;
    let c_max = ok.iter().map(|r| r.cfl).fold(0.0f64, f64::max).max(0.1) * 1.1;
    let (lo, hi) = ok.iter().fold((0.48f64, 0.51f64), |(lo, hi), r| (lo.min(fr(r)), hi.max(fr(r))));
    let path = format!("out/{name}.png");
    let root = BitMapBackend::new(&path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut c = ChartBuilder::on(&root)
        .caption(format!("The nose against the time step: horizontal tube, L/d = {ratio}{variant}"), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0f64..c_max, (lo - 0.005)..(hi + 0.005))?;
    c.configure_mesh().x_desc("Courant number C ((U + g Δt) Δt = C dx, U = max|u|)").y_desc("Fr = c / √(g d)").draw()?;
    for (level, label) in [(0.5, "Benjamin: 1/2"), (0.49, "−2%"), (0.51, "+2%")] {
        let style = if level == 0.5 { BLACK.stroke_width(2) } else { BLACK.mix(0.3).stroke_width(1) };
        c.draw_series(LineSeries::new([(0.0, level), (c_max, level)], style))?;
        c.draw_series([Text::new(label, (0.002, level + 0.0008), ("sans-serif", 13))])?;
    }
    let mut keys: Vec<(u32, bool)> = ok.iter().map(|r| (r.ppd, r.cone)).collect();
    keys.sort();
    keys.dedup();
    let mut resolutions: Vec<u32> = keys.iter().map(|k| k.0).collect();
    resolutions.dedup();
    for &(ppd, cone) in &keys {
        let colour = Palette99::pick(resolutions.iter().position(|&p| p == ppd).unwrap_or(0)).to_rgba();
        let mut pts: Vec<(f64, f64)> = ok.iter().filter(|r| r.ppd == ppd && r.cone == cone).map(|r| (r.cfl, fr(r))).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let label = format!("{ppd} across d, cone {}", if cone { "on (default)" } else { "off" });
        plot::labelled_line(&mut c, &pts, &pts, colour, !cone, label)?;
    }
    c.configure_series_labels().position(SeriesLabelPosition::MiddleRight).background_style(WHITE).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

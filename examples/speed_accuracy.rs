//! Speed against accuracy: the default horizontal scene (d = 0.05 m, L/d = 20) at several
//! resolutions and with both schemes, each run timed and scored against Benjamin.
//!
//!     cargo run --release --example speed_accuracy [-- ppd=10,14,20 schemes=corrected,paper ratio=20 shift=2 cones=on,off name=speed_accuracy]
//!
//! Prints a Markdown table (for docs/validation.md) and writes out/<name>.csv and
//! out/<name>.png (|Fr − ½|, and dashed |h/d − ½|, against wall time, one curve per scheme and shifting coefficient A,
//! `Method::shift_coefficient`).

#[path = "support/mod.rs"]
mod support;

use support::{closed_end_run, plot, summary};

use pipe_isph::{Method, PipeConfig, Scheme};
use plotters::prelude::*;
use std::io::Write;

struct Row {
    scheme: Scheme,
    shift: f64,
    cone: bool,
    ppd: u32,
    wall: f64,
    steps: u64,
    summary: Option<summary::Summary>,
    failure: Option<String>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut resolutions = vec![10u32, 14, 20];
    let mut schemes = vec![Scheme::Corrected, Scheme::Paper];
    let mut ratio = 20.0;
    let mut shifts = vec![pipe_isph::isph::SHIFT_A];
    let mut cones = vec![true];
    let mut name = String::from("speed_accuracy");
    let mut spacing = Method::default().surface_depth_from_spacing;
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').ok_or("expected key=value")?;
        match key {
            "ppd" => resolutions = value.split(',').map(str::parse).collect::<Result<_, _>>()?,
            "schemes" => schemes = value.split(',').map(|s| if s == "paper" { Scheme::Paper } else { Scheme::Corrected }).collect(),
            "ratio" => ratio = value.parse()?,
            "shift" => shifts = value.split(',').map(str::parse).collect::<Result<_, _>>()?,
            "cones" => cones = value.split(',').map(|c| c != "off").collect(),
            "depth" => spacing = support::depth_from_spacing(value)?,
            "name" => name = value.to_string(),
            _ => return Err(format!("unknown key {key}").into()),
        }
    }
    std::fs::create_dir_all("out")?;
    let mut rows = Vec::new();
    let mut variants = Vec::new();
    for &scheme in &schemes {
        for &shift in &shifts {
            for &cone in &cones {
                variants.push((scheme, shift, cone));
                for &ppd in &resolutions {
                    let cfg = closed_end_run::tube(ppd, ratio);
                    let method = Method {
                        scheme,
                        shift_coefficient: shift,
                        contact_cone: cone,
                        surface_depth_from_spacing: spacing,
                        ..Default::default()
                    };
                    eprintln!("running {scheme:?}, A = {shift}, cone {}, {ppd} particles across d ...", closed_end_run::on_off(cone));
                    rows.push(run(cfg, method));
                }
            }
        }
    }
    println!("| scheme | A | cone | particles across d | wall time [s] | steps | Fr (passage) | h/d | q/(¼√(gd³)) | arrival / theory |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut csv = std::fs::File::create(format!("out/{name}.csv"))?;
    writeln!(csv, "scheme,shift,cone,ppd,wall_s,steps,froude,depth_ratio,flow_ratio,arrival_ratio,failure")?;
    for r in &rows {
        let s = r.summary.unwrap_or_default();
        let fail = r.failure.clone().unwrap_or_default();
        println!(
            "| {:?} | {} | {} | {} | {:.1} | {} | {:.4} | {:.4} | {:.4} | {:.4} |{}",
            r.scheme,
            r.shift,
            closed_end_run::on_off(r.cone),
            r.ppd,
            r.wall,
            r.steps,
            s.froude_passage,
            s.depth_ratio,
            s.flow_ratio,
            s.arrival_ratio,
            closed_end_run::failed_suffix(&fail)
        );
        writeln!(
            csv,
            "{:?},{},{},{},{},{},{},{},{},{},\"{}\"",
            r.scheme,
            r.shift,
            closed_end_run::on_off(r.cone),
            r.ppd,
            r.wall,
            r.steps,
            s.froude_passage,
            s.depth_ratio,
            s.flow_ratio,
            s.arrival_ratio,
            fail.replace('"', "'")
        )?;
    }
    if plot::init_font() {
        chart(&rows, &variants, &name, ratio)?;
        eprintln!("wrote out/{name}.csv and out/{name}.png");
    }
    Ok(())
}

fn run(cfg: PipeConfig, method: Method) -> Row {
    let (scheme, shift, cone, ppd) = (method.scheme, method.shift_coefficient, method.contact_cone, cfg.particles_per_height);
    let (series, wall, result) = closed_end_run::run_to_closed_end(&cfg, method);
    match result {
        Ok(steps) => Row { scheme, shift, cone, ppd, wall, steps, summary: Some(summary::summarize(&series, &cfg)), failure: None },
        Err(e) => {
            Row { scheme, shift, cone, ppd, wall, steps: series.last().map_or(0, |o| o.steps), summary: None, failure: Some(e.to_string()) }
        }
    }
}

/// |Fr − ½| against wall time, log-log, one line per (scheme, A, cone), points labelled by resolution.
fn chart(rows: &[Row], variants: &[(Scheme, f64, bool)], name: &str, ratio: f64) -> Result<(), Box<dyn std::error::Error>> {
    let ok: Vec<&Row> = rows.iter().filter(|r| r.summary.is_some_and(|s| s.froude_passage > 0.0)).collect();
    let err = |r: &Row| (r.summary.unwrap().froude_passage - 0.5).abs().max(1e-4);
    let depth_err = |r: &Row| (r.summary.unwrap().depth_ratio - 0.5).abs().max(1e-4);
    let (t_max, e_max) = ok.iter().fold((1.0f64, 0.01f64), |(t, e), r| (t.max(r.wall), e.max(err(r)).max(depth_err(r))));
    let path = format!("out/{name}.png");
    let root = BitMapBackend::new(&path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut c = ChartBuilder::on(&root)
        .caption(format!("Speed against accuracy: horizontal tube, L/d = {ratio}"), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((0.1f64..2.0 * t_max).log_scale(), (1e-4f64..2.0 * e_max).log_scale())?;
    c.configure_mesh().x_desc("wall time to the closed end [s]").y_desc("|Fr − 1/2| (solid), |h/d − 1/2| (dashed)").draw()?;
    for (k, &(scheme, shift, cone)) in variants.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let pts: Vec<(f64, f64, u32)> =
            ok.iter().filter(|r| r.scheme == scheme && r.shift == shift && r.cone == cone).map(|r| (r.wall, err(r), r.ppd)).collect();
        let failed = if pts.is_empty() { ": no nose at any resolution (diverged)" } else { "" };
        c.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), colour.stroke_width(2)))?
            .label(format!("{scheme:?}, shifting A = {shift}, contact cone {}{failed}", closed_end_run::on_off(cone)))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        let depth: Vec<(f64, f64)> =
            ok.iter().filter(|r| r.scheme == scheme && r.shift == shift && r.cone == cone).map(|r| (r.wall, depth_err(r))).collect();
        c.draw_series(DashedLineSeries::new(depth.iter().copied(), 6, 4, colour.stroke_width(1)))?;
        c.draw_series(depth.iter().map(|&p| Cross::new(p, 4, colour.stroke_width(1))))?;
        c.draw_series(pts.iter().map(|p| {
            EmptyElement::at((p.0, p.1))
                + Circle::new((0, 0), 4, colour.filled())
                + Text::new(format!("{}/d", p.2), (6, -14), ("sans-serif", 14))
        }))?;
    }
    c.configure_series_labels().position(SeriesLabelPosition::LowerLeft).background_style(WHITE).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

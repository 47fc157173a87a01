//! Where the nose's error comes from, against resolution. Benjamin's nose fed by still liquid
//! whose head lies β d above the cavity's runs at exactly Fr = ½ + β, and the closed end's
//! pressure measures β. So Fr − ½ = β + R: the head's part and the rest. Each is fitted as
//! a + b/N over N particles across d and extrapolated to N → ∞.
//!
//!     cargo run --release --example head [-- ppd=14,20,28,40 cone=on ratio=10 cfl=0.2 depth=half-row|spacing name=head]
//!
//! Prints a Markdown table and the fits, and writes out/<name>.csv and out/<name>.png
//! (Fr − ½, β and R against 1/N with their fitted lines; docs/validation.md, "The head of the
//! liquid ahead"). `cone=on,off` took 964 s on the shared 2-core host (fourteenth session).

#[path = "support/mod.rs"]
mod support;

use support::{closed_end_run, plot, summary};

use pipe_isph::Method;
use plotters::prelude::*;
use std::io::Write;

/// One resolution's split of the nose's error.
struct Row {
    ppd: u32,
    cone: bool,
    fr: f64,
    head: f64,
}

impl Row {
    fn rest(&self) -> f64 {
        self.fr - 0.5 - self.head
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut resolutions = vec![14u32, 20, 28, 40];
    let mut cones = vec![true];
    let mut ratio = 10.0;
    let mut cfl = Method::default().cfl;
    let mut name = String::from("head");
    let mut spacing = Method::default().surface_depth_from_spacing;
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').ok_or("expected key=value")?;
        match key {
            "ppd" => resolutions = value.split(',').map(str::parse).collect::<Result<_, _>>()?,
            "cone" => cones = value.split(',').map(|s| s == "on").collect(),
            "ratio" => ratio = value.parse()?,
            "cfl" => cfl = value.parse()?,
            "depth" => spacing = support::depth_from_spacing(value)?,
            "name" => name = value.to_string(),
            _ => return Err(format!("unknown key {key}").into()),
        }
    }
    std::fs::create_dir_all("out")?;
    let mut rows = Vec::new();
    for &cone in &cones {
        for &ppd in &resolutions {
            eprintln!("running {ppd} particles across d, cone {} ...", closed_end_run::on_off(cone));
            let cfg = closed_end_run::tube(ppd, ratio);
            let (series, _, result) = closed_end_run::run_to_closed_end(
                &cfg,
                Method { contact_cone: cone, cfl, surface_depth_from_spacing: spacing, ..Default::default() },
            );
            match result {
                Ok(_) => {
                    let s = summary::summarize(&series, &cfg);
                    rows.push(Row { ppd, cone, fr: s.froude_passage, head: s.head });
                }
                Err(e) => eprintln!("{ppd} across d:{}", closed_end_run::failed_suffix(&e.to_string())),
            }
        }
    }
    println!("| particles across d | cone | Fr (passage) | β (head) | R = Fr − ½ − β |");
    println!("|---|---|---|---|---|");
    let mut csv = std::fs::File::create(format!("out/{name}.csv"))?;
    writeln!(csv, "ppd,cone,froude,head,rest")?;
    for r in &rows {
        let cone = closed_end_run::on_off(r.cone);
        println!("| {} | {cone} | {:.4} | {:+.4} | {:+.4} |", r.ppd, r.fr, r.head, r.rest());
        writeln!(csv, "{},{cone},{},{},{}", r.ppd, r.fr, r.head, r.rest())?;
    }
    for &cone in &cones {
        let of = |f: &dyn Fn(&Row) -> f64| -> Vec<(f64, f64)> {
            rows.iter().filter(|r| r.cone == cone).map(|r| (1.0 / r.ppd as f64, f(r))).collect()
        };
        let (b0, b1) = fit(&of(&|r| r.head));
        let (r0, r1) = fit(&of(&|r| r.rest()));
        println!(
            "cone {}: β = {b0:+.4} {:+.3}/N, R = {r0:+.4} {:+.3}/N; so Fr → {:.4} as N → ∞",
            closed_end_run::on_off(cone),
            b1,
            r1,
            0.5 + b0 + r0
        );
    }
    if plot::init_font() {
        chart(&rows, &cones, &name, ratio)?;
        eprintln!("wrote out/{name}.csv and out/{name}.png");
    }
    Ok(())
}

/// Least-squares a + b x through the points: (a, b).
fn fit(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + (p.0 - mx).powi(2), b + (p.0 - mx) * (p.1 - my)));
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - b * mx, b)
}

/// Fr − ½, β and R against 1/N, points and fitted lines down to 1/N = 0; solid with the cone,
/// dashed without.
fn chart(rows: &[Row], cones: &[bool], name: &str, ratio: f64) -> Result<(), Box<dyn std::error::Error>> {
    let x_max = rows.iter().map(|r| 1.0 / r.ppd as f64).fold(0.0f64, f64::max) * 1.1;
    let values = rows.iter().flat_map(|r| [r.fr - 0.5, r.head, r.rest()]);
    let (lo, hi) = values.fold((-0.01f64, 0.02f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let path = format!("out/{name}.png");
    let root = BitMapBackend::new(&path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut c = ChartBuilder::on(&root)
        .caption(format!("The nose's error split: head β and rest R (horizontal tube, L/d = {ratio})"), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0f64..x_max, (lo - 0.005)..(hi + 0.005))?;
    c.configure_mesh().x_desc("1 / (particles across d)").y_desc("in units of Fr (β in tube heights)").draw()?;
    c.draw_series(LineSeries::new([(0.0, 0.0), (x_max, 0.0)], BLACK.stroke_width(2)))?;
    c.draw_series([Text::new("Benjamin: Fr − ½ = 0", (0.001, 0.0008), ("sans-serif", 13))])?;
    type Part = (&'static str, fn(&Row) -> f64, usize);
    let parts: [Part; 3] = [("Fr − ½", |r| r.fr - 0.5, 0), ("β, the head", |r| r.head, 1), ("R = Fr − ½ − β", |r| r.rest(), 2)];
    for &cone in cones {
        for (label, f, colour) in parts {
            let colour = Palette99::pick(colour).to_rgba();
            let pts: Vec<(f64, f64)> = rows.iter().filter(|r| r.cone == cone).map(|r| (1.0 / r.ppd as f64, f(r))).collect();
            let (a, b) = fit(&pts);
            let line = [(0.0, a), (x_max, a + b * x_max)];
            let label = format!("{label}, cone {} (fit → {a:+.4})", closed_end_run::on_off(cone));
            plot::labelled_line(&mut c, &line, &pts, colour, !cone, label)?;
        }
    }
    c.configure_series_labels().position(SeriesLabelPosition::LowerLeft).background_style(WHITE).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

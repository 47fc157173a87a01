//! Figures for the examples (PNG via plotters). Kept out of the library: the core draws nothing.

use pipe_isph::Particles;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

type Res = Result<(), Box<dyn std::error::Error>>;

/// Register a system TrueType font for labels; plotting is skipped (with a note) without one.
pub fn init_font() -> bool {
    const CANDIDATES: [&str; 3] = [
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
    ];
    for path in CANDIDATES {
        if let Ok(bytes) = std::fs::read(path) {
            let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, leaked).is_ok() {
                return true;
            }
        }
    }
    eprintln!("note: no DejaVuSans.ttf found, figures are skipped (CSV and VTK still written)");
    false
}

/// Nose position against time, beside Benjamin's x_f = L − ½√(gd)·t.
pub fn front_chart(path: &Path, series: &[(f64, f64)], length: f64, height: f64, gravity: f64) -> Res {
    let t_end = series.last().map_or(1.0, |s| s.0).max(1e-6);
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Cavity nose, L/d = {:.0}, d = {height} m", length / height), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, 0.0..length)?;
    chart.configure_mesh().x_desc("t [s]").y_desc("front position x_f [m]").draw()?;
    let c = 0.5 * (gravity * height).sqrt();
    let t_arrival = (length / c).min(t_end);
    chart
        .draw_series(LineSeries::new([(0.0, length), (t_arrival, length - c * t_arrival)], BLACK.stroke_width(2)))?
        .label("Benjamin (1968): Fr = 1/2")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(series.iter().copied(), RED.stroke_width(2)))?
        .label("ISPH")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart.configure_series_labels().background_style(WHITE).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

/// Particles coloured by pressure: the whole tube on top, a window around `focus` below, with
/// `exact_face` (Benjamin's exact face placed on the nose, in metres; may be empty) drawn red
/// over it.
pub fn pressure_snapshot(
    path: &Path,
    parts: &Particles<'_>,
    length: f64,
    height: f64,
    focus: f64,
    time: f64,
    exact_face: &[(f64, f64)],
) -> Res {
    let (w, h) = (1400u32, 620u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    // colour range from the 1st to the 99th percentile: a few spray particles must not wash out
    // the pressure field of the tube
    let mut sorted: Vec<f64> = parts.p.to_vec();
    sorted.sort_by(f64::total_cmp);
    let pick = |q: f64| sorted.get(((sorted.len().max(1) - 1) as f64 * q) as usize).copied().unwrap_or(0.0);
    let (p_min, p_max) = (pick(0.01), pick(0.99));
    let (p_min, p_max) = if p_min < p_max { (p_min, p_max) } else { (0.0, 1.0) };
    let colour = |p: f64| ViridisRGB::get_color_normalized(p, p_min, p_max);
    let areas = root.split_evenly((2, 1));
    let half = 3.0 * height;
    let windows = [(-0.05 * length, 1.1 * length), ((focus - half).max(-0.5 * height), (focus - half).max(-0.5 * height) + 2.0 * half)];
    for (k, (area, (x0, x1))) in areas.iter().zip(windows).enumerate() {
        let title = if k == 0 {
            format!("t = {time:.3} s, pressure {p_min:.0} (dark) to {p_max:.0} Pa (yellow), 1st-99th percentile")
        } else if exact_face.is_empty() {
            "around the cavity nose".to_string()
        } else {
            "around the cavity nose; red: Benjamin's exact face (theory::BenjaminNose), apex fitted".to_string()
        };
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, -1.5 * height..1.2 * height)?;
        chart.configure_mesh().disable_mesh().x_desc("x [m]").y_desc("y [m]").draw()?;
        let radius = if k == 0 { 1 } else { 2 };
        chart.draw_series(
            parts
                .x
                .iter()
                .zip(parts.y)
                .zip(parts.p)
                .filter(|((&x, _), _)| x >= x0 && x <= x1)
                .map(|((&x, &y), &p)| Circle::new((x, y), radius, colour(p).filled())),
        )?;
        let walls = [vec![(0.0, height), (0.0, 0.0)], vec![(0.0, 0.0), (length, 0.0)], vec![(0.0, height), (length, height)]];
        for wall in walls {
            chart.draw_series(LineSeries::new(wall, BLACK.stroke_width(2)))?;
        }
        if k == 1 && !exact_face.is_empty() {
            chart.draw_series(LineSeries::new(exact_face.iter().copied(), RED.stroke_width(2)))?;
        }
    }
    root.present()?;
    Ok(())
}

/// A chart with plain f64 axes, as the examples' line charts use.
pub type LineChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// A labelled line through `pts`, solid or dashed (its legend mark drawn the same way), with a
/// dot at each point.
pub fn labelled_line<'a, DB: DrawingBackend + 'a>(
    c: &mut LineChart<'a, DB>,
    pts: &[(f64, f64)],
    dots: &[(f64, f64)],
    colour: RGBAColor,
    dashed: bool,
    label: String,
) -> Res
where
    DB::ErrorType: 'static,
{
    let style = colour.stroke_width(2);
    if dashed {
        c.draw_series(DashedLineSeries::new(pts.iter().copied(), 6, 4, style))?.label(label).legend(move |(x, y)| {
            EmptyElement::at((x, y)) + PathElement::new([(0, 0), (6, 0)], style) + PathElement::new([(12, 0), (20, 0)], style)
        });
    } else {
        c.draw_series(LineSeries::new(pts.iter().copied(), style))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
    }
    c.draw_series(dots.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    Ok(())
}

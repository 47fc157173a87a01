//! Figures of merit of one pipe run, each against Benjamin's horizontal theory
//! (Fr = 1/2, h/d = 1/2, q = ¼√(g d³), nose arrival at 2 (L/d) √(d/g)).

use pipe_isph::{Outputs, PipeConfig};

#[derive(Clone, Copy, Debug, Default)]
pub struct Summary {
    /// Fr from the nose's passage time from 0.8 L to 0.3 L.
    pub froude_passage: f64,
    /// Mean h/d while the nose runs from 0.8 L to 0.3 L.
    pub depth_ratio: f64,
    /// Mean q over the same stretch, divided by ¼√(g d³).
    pub flow_ratio: f64,
    /// Time the nose reached the closed end over 2 (L/d) √(d/g) (0 if it did not).
    pub arrival_ratio: f64,
    /// Head β of the still liquid ahead above the cavity's, in d, from the mean closed-end
    /// pressure over the stretch (`observe::head_above_cavity`; Benjamin's nose for it runs at
    /// Fr = ½ + β).
    pub head: f64,
}

/// First time the nose passes `x` (linear interpolation between samples).
pub fn crossing(series: &[Outputs], x: f64) -> Option<f64> {
    series.windows(2).find(|w| w[0].front_position > x && w[1].front_position <= x).map(|w| {
        let f = (w[0].front_position - x) / (w[0].front_position - w[1].front_position);
        w[0].time + f * (w[1].time - w[0].time)
    })
}

pub fn summarize(series: &[Outputs], cfg: &PipeConfig) -> Summary {
    let (l, d, g) = (cfg.length, cfg.height, cfg.gravity);
    let mut s = Summary::default();
    if let (Some(a), Some(b)) = (crossing(series, 0.8 * l), crossing(series, 0.3 * l)) {
        s.froude_passage = 0.5 * l / (b - a) / (g * d).sqrt();
        let stretch: Vec<&Outputs> = series.iter().filter(|o| o.time >= a && o.time <= b).collect();
        let n = stretch.len().max(1) as f64;
        s.depth_ratio = stretch.iter().map(|o| o.cavity_depth).sum::<f64>() / n / d;
        s.flow_ratio = stretch.iter().map(|o| o.outflow_rate).sum::<f64>() / n / (0.25 * (g * d.powi(3)).sqrt());
        let closed_end = stretch.iter().map(|o| o.closed_end_pressure).sum::<f64>() / n;
        s.head = pipe_isph::observe::head_above_cavity(closed_end, s.froude_passage, cfg);
    }
    if let Some(t) = crossing(series, 0.1 * d) {
        s.arrival_ratio = t / (2.0 * (l / d) * (d / g).sqrt());
    }
    s
}

//! One horizontal-pipe run to the closed end, as the speed-against-accuracy and time-step
//! examples make them (needs the `sampling` support module beside it).

use super::sampling::step_past;
use pipe_isph::{Method, Outputs, PipeConfig, SceneConfig, Solver};

/// One horizontal-pipe run from the opening until the nose is within 0.1 d of the closed end
/// (or 1.6 times Benjamin's arrival time has passed), sampled every 0.05 √(d/g): the samples,
/// the wall time [s], and the step count or the error that stopped it.
pub fn run_to_closed_end(cfg: &PipeConfig, method: Method) -> (Vec<Outputs>, f64, pipe_isph::Result<u64>) {
    let tau = (cfg.height / cfg.gravity).sqrt();
    let t_max = 1.6 * 2.0 * (cfg.length / cfg.height) * tau;
    let started = std::time::Instant::now();
    let mut series = Vec::new();
    let result = (|| -> pipe_isph::Result<u64> {
        let mut solver = Solver::new(SceneConfig::Pipe(cfg.clone()), method)?;
        loop {
            let o = solver.outputs();
            series.push(o);
            if o.front_position <= 0.1 * cfg.height || o.time >= t_max {
                return Ok(o.steps);
            }
            step_past(&mut solver, o.time + 0.05 * tau)?;
        }
    })();
    (series, started.elapsed().as_secs_f64(), result)
}

/// The default horizontal tube at `ppd` particles across d, `ratio` = L/d long.
pub fn tube(ppd: u32, ratio: f64) -> PipeConfig {
    let mut cfg = PipeConfig { particles_per_height: ppd, ..Default::default() };
    cfg.length = ratio * cfg.height;
    cfg
}

/// "on" / "off" for a switch in the tables and progress lines.
pub fn on_off(b: bool) -> &'static str {
    if b {
        "on"
    } else {
        "off"
    }
}

/// What a table row appends after its cells: nothing, or " failed: <why>".
pub fn failed_suffix(failure: &str) -> String {
    if failure.is_empty() {
        String::new()
    } else {
        format!(" failed: {failure}")
    }
}

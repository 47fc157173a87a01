//! The main job: empty the default tube (d = 0.05 m, L/d = 20, 20 particles across d,
//! horizontal) from the opening until the cavity nose reaches the closed end.
//!
//!     cargo run --release --example pipe [-- key=value ...]
//!
//! keys: height, ratio (L/d), ppd (particles across d), angle (deg), scheme (corrected|paper),
//! shifting (true|false), cone (true|false: the contact corner's cone, docs/method.md 7a),
//! cfl, out (directory), until (arrival|emptied: stop when the nose
//! reaches the closed end, default, or when less than 5% of the liquid is left). Writes into out/ (default ./out):
//! pipe.csv (every sample), front.png (x_f(t) beside Benjamin), snapshot.png (particles coloured
//! by pressure, Benjamin's exact face drawn over the nose in a horizontal tube),
//! vtk/pipe_NNNN.vtk (ParaView).

#[path = "support/mod.rs"]
mod support;

use support::{plot, sampling, summary};

use pipe_isph::theory::BenjaminNose;
use pipe_isph::{vtk, Method, PipeConfig, SceneConfig, Scheme, Solver};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut cfg = PipeConfig::default();
    let mut method = Method::default();
    let mut ratio = 20.0;
    let mut out = PathBuf::from("out");
    let mut until_emptied = false;
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').ok_or(format!("expected key=value, got {arg}"))?;
        match key {
            "height" => cfg.height = value.parse()?,
            "ratio" => ratio = value.parse()?,
            "ppd" => cfg.particles_per_height = value.parse()?,
            "angle" => cfg.inclination_deg = value.parse()?,
            "scheme" => method.scheme = if value == "paper" { Scheme::Paper } else { Scheme::Corrected },
            "shifting" => method.shifting = value.parse()?,
            "cone" => method.contact_cone = value.parse()?,
            "cfl" => method.cfl = value.parse()?,
            "out" => out = value.into(),
            "until" => until_emptied = value == "emptied",
            _ => return Err(format!("unknown key {key}").into()),
        }
    }
    cfg.length = ratio * cfg.height;
    let (length, height, gravity) = (cfg.length, cfg.height, cfg.gravity);
    std::fs::create_dir_all(out.join("vtk"))?;

    let started = Instant::now();
    let mut solver = Solver::new(SceneConfig::Pipe(cfg.clone()), method)?;
    let tau = (height / gravity).sqrt();
    let t_theory = 2.0 * ratio * tau; // nose arrival at Fr = 1/2
    let t_max = if until_emptied { 20.0 } else { 1.6 } * t_theory;
    let sample = 0.05 * tau;
    println!(
        "pipe_isph: L = {length} m, d = {height} m, θ = {}°, {} particles across d; Benjamin's nose arrives at {t_theory:.3} s",
        cfg.inclination_deg, cfg.particles_per_height
    );
    println!("{:>8} {:>10} {:>12} {:>8} {:>8} {:>9} {:>8}", "t [s]", "x_f [m]", "q [m²/s]", "Fr", "h/d", "particles", "wall [s]");

    let mut csv = std::io::BufWriter::new(std::fs::File::create(out.join("pipe.csv"))?);
    writeln!(csv, "time,front_position,front_speed,froude_number,froude_number_depth,cavity_depth,outflow_rate,liquid_volume,closed_end_pressure,particles")?;
    let mut series = Vec::new();
    let mut history = Vec::new();
    let (mut next_print, mut next_vtk, mut frame) = (0.0, 0.0, 0);
    let mut snapshot_written = false;
    loop {
        let o = solver.outputs();
        if o.time >= next_print - 1e-12 {
            println!(
                "{:8.3} {:10.4} {:12.4e} {:8.4} {:8.3} {:9} {:8.1}",
                o.time,
                o.front_position,
                o.outflow_rate,
                o.froude_number,
                o.cavity_depth / height,
                o.particles,
                started.elapsed().as_secs_f64()
            );
            next_print += 0.1 * t_theory;
        }
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{}",
            o.time,
            o.front_position,
            o.front_speed,
            o.froude_number,
            o.froude_number_depth,
            o.cavity_depth,
            o.outflow_rate,
            o.liquid_volume,
            o.closed_end_pressure,
            o.particles
        )?;
        series.push((o.time, o.front_position));
        history.push(o);
        if o.time >= next_vtk - 1e-12 {
            vtk::write_particles(&out.join(format!("vtk/pipe_{frame:04}.vtk")), &solver.particles(), o.time)?;
            frame += 1;
            next_vtk += 0.05 * t_theory;
        }
        if !snapshot_written && o.front_position < 0.5 * length && plot::init_font() {
            let face = exact_face(&solver, &cfg);
            plot::pressure_snapshot(&out.join("snapshot.png"), &solver.particles(), length, height, o.front_position, o.time, &face)?;
            snapshot_written = true;
        }
        let obs = solver.observer().expect("a pipe scene");
        let done = if until_emptied { obs.emptying_time().is_some() } else { obs.nose_arrival_time().is_some() };
        if done || o.time >= t_max {
            break;
        }
        // the CSV rows carry the step times, which pass the sample instants (support/sampling.rs)
        sampling::step_past(&mut solver, o.time + sample)?;
    }
    csv.flush()?;
    let o = solver.outputs();
    let wall = started.elapsed().as_secs_f64();
    println!(
        "done: t = {:.3} s ({} steps) in {wall:.1} s wall time; nose at {:.4} m; Benjamin's arrival {t_theory:.3} s",
        o.time, o.steps, o.front_position
    );
    let obs = solver.observer().expect("a pipe scene");
    let show = |t: Option<f64>| t.map_or("not reached".to_string(), |t| format!("{t:.3} s"));
    println!(
        "nose at the closed end: {}; tube emptied (< {:.0}% left): {}",
        show(obs.nose_arrival_time()),
        100.0 * pipe_isph::observe::EMPTIED_FRACTION,
        show(obs.emptying_time())
    );
    let m = summary::summarize(&history, &cfg);
    println!(
        "against Benjamin (horizontal): Fr (passage 0.8 L → 0.3 L) {:.4} vs 0.5; h/d {:.4} vs 0.5; \
         q/(¼√(gd³)) {:.4} vs 1; arrival time ratio {:.4} vs 1",
        m.froude_passage, m.depth_ratio, m.flow_ratio, m.arrival_ratio
    );
    if plot::init_font() {
        plot::front_chart(&out.join("front.png"), &series, length, height, gravity)?;
        if !snapshot_written {
            plot::pressure_snapshot(&out.join("snapshot.png"), &solver.particles(), length, height, o.front_position, o.time, &[])?;
        }
        println!("wrote {0}/pipe.csv, {0}/front.png, {0}/snapshot.png, {0}/vtk/ ({frame} frames)", out.display());
    }
    Ok(())
}

/// Benjamin's exact face placed on the nose by `BenjaminNose::fit`, in metres (horizontal tubes;
/// empty otherwise or without a face to fit), and the fit's rms distance printed in particle rows.
fn exact_face(solver: &Solver, cfg: &PipeConfig) -> Vec<(f64, f64)> {
    if cfg.inclination_deg != 0.0 {
        return Vec::new();
    }
    let (p, d, dy) = (solver.particles(), cfg.height, solver.particle_volume() / solver.spacing());
    let nose = BenjaminNose::solve(30);
    let fit = nose.as_ref().and_then(|n| n.fit(p.x, p.y, p.free_surface, solver.outputs().front_position, d, dy));
    match (nose, fit) {
        (Some(nose), Some(fit)) => {
            println!("the nose's face lies {:.2} particle rows (rms) from Benjamin's exact face (theory::BenjaminNose)", fit.rms / dy);
            nose.face.iter().map(|q| (fit.apex + q[0] * d, q[1] * d)).collect()
        }
        _ => Vec::new(),
    }
}

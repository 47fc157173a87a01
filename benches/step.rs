//! `cargo bench --bench step` : time per step and its split at ~10k/40k/160k particles, 1 vs 2
//! threads. `cargo bench --bench step -- run [ppd] [L/d] [theta] [scheme] [shifting] [cfl]` :
//! the pipe from opening until the nose reaches the closed end, with progress, Fr and h/d.

use pipe_isph::{Method, PipeConfig, SceneConfig, Scheme, Solver};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

/// Counts heap allocations (the allocs/step column: the time loop should allocate nothing).
struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Relaxed);
        std::alloc::System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
        std::alloc::System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Relaxed);
        std::alloc::System.realloc(p, l, n)
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn pipe(ppd: u32, ld: f64, theta: f64) -> SceneConfig {
    let d = 0.05;
    // OUTLET=<length in d> overrides the outlet region
    let mut c = PipeConfig { length: ld * d, height: d, inclination_deg: theta, particles_per_height: ppd, ..Default::default() };
    c.outlet_region = std::env::var("OUTLET").ok().and_then(|v| v.parse().ok()).unwrap_or(c.outlet_region);
    // VALVE=<opening in d> a gate in the outlet plane, open from the bottom up to it
    c.valve_opening = std::env::var("VALVE").ok().and_then(|v| v.parse().ok()).unwrap_or(c.valve_opening);
    SceneConfig::Pipe(c)
}

/// The study switches of the run and nose drivers: RC=1 the consistent PPE source, SA=<A> the
/// shifting coefficient (default 2), ST=<A> the shifting coefficient at particles in tension next to the free surface (default 0),
/// NR=1 the shift's normal removed near the surface too, NOCONE=1 without the contact cone,
/// SHIFTABS=1 the shift driven by the particle's own |u| (the defaults before the seventh session),
/// TOL=<t> the PPE's relative residual (default 1e-6), RDC=<C_τ> the residual damping's Courant number
/// (`Method::residual_damping_cfl`, default 0.2; 0 the scheme before), SURFHYD=1 the surface
/// particles' hydrostatic value instead of the one from the pressure gradient (the scheme before),
/// HALFROW=1 the surface particles' centres half a row inside the surface (the default until the
/// twentieth session; SPACING=1 their depth from the spacing, now the default).
fn study_switches(m: Method) -> Method {
    let contact_cone = m.contact_cone && std::env::var("NOCONE").is_err();
    let shift_speed = if std::env::var("SHIFTABS").is_ok() { pipe_isph::config::ShiftSpeed::Absolute } else { m.shift_speed };
    let shift_coefficient = std::env::var("SA").ok().and_then(|v| v.parse().ok()).unwrap_or(m.shift_coefficient);
    let shift_normal_removal =
        if std::env::var("NR").is_ok() { pipe_isph::config::ShiftNormalRemoval::NearSurface } else { m.shift_normal_removal };
    let shift_coefficient_tension_near_surface =
        std::env::var("ST").ok().and_then(|v| v.parse().ok()).unwrap_or(m.shift_coefficient_tension_near_surface);
    let gradient_about_neighbour_fit = m.gradient_about_neighbour_fit && std::env::var("OWNGRAD").is_err();
    let residual_damping_cfl = std::env::var("RDC").ok().and_then(|v| v.parse().ok()).unwrap_or(m.residual_damping_cfl);
    let solver_tolerance = std::env::var("TOL").ok().and_then(|v| v.parse().ok()).unwrap_or(m.solver_tolerance);
    Method {
        residual_damping_cfl,
        solver_tolerance,
        consistent_source: std::env::var("RC").is_ok(),
        gradient_about_neighbour_fit,
        shift_coefficient,
        shift_coefficient_tension_near_surface,
        shift_normal_removal,
        contact_cone,
        shift_speed,
        surface_pressure_from_gradient: m.surface_pressure_from_gradient && std::env::var("SURFHYD").is_err(),
        surface_depth_from_spacing: (m.surface_depth_from_spacing || std::env::var("SPACING").is_ok()) && std::env::var("HALFROW").is_err(),
        ..m
    }
}

fn run(args: &[String]) {
    let ppd: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(20);
    let ld: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let theta: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let scheme = if args.get(3).map(|s| s == "paper").unwrap_or(false) { Scheme::Paper } else { Scheme::Corrected };
    let shifting = args.get(4).map(|s| s != "noshift").unwrap_or(true);
    let cfl: f64 = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(0.1);
    let threads: usize = args.get(6).and_then(|s| s.parse().ok()).unwrap_or(0);
    // RC=1: the consistent (Rhie–Chow-type) PPE source, for comparison
    let method = study_switches(Method { scheme, shifting, cfl, threads, ..Default::default() });
    let mut scene = pipe(ppd, ld, theta);
    if let Some(a) = args.get(7).and_then(|s| s.parse::<f64>().ok()) {
        if let SceneConfig::Pipe(c) = &mut scene {
            c.valve_opening = a;
        }
    }
    let (d, g): (f64, f64) = (0.05, 9.81);
    let tau = (d / g).sqrt();
    let mut s = Solver::new(scene, method).expect("config");
    if std::env::var("CG").is_ok() {
        s.set_ppe_solver(pipe_isph::solver::PpeSolver::JacobiCg);
    }
    if let Some(sv) = std::env::var("SOLVERS").ok().and_then(|_| solvers().first().copied()) {
        println!("solver {sv:?}");
        s.set_ppe_solver(sv);
    }
    println!("particles {} dx {:.5}", s.particles().x.len(), s.spacing());
    let wall = Instant::now();
    let t_max = 4.0 * ld * tau;
    let mut next_print = 0.0;
    let mut fr_samples = vec![];
    let mut a_samples = vec![];
    let mut pce_samples = vec![];
    let mut dens_done = false;
    let (mut cav_sum, mut cav_steps, mut cav_any) = (0usize, 0usize, 0usize);
    let l = ld * d;
    let mut intervals = 0u64;
    loop {
        // ADV=1: land on the example's sampling instants (0.05 √(d/g)) as an FMU host and `examples/inclined.rs` do
        // SLIVERS=1 with it: instants alternately 0.049 and 0.001 √(d/g) apart (a sliver of a
        // step every other interval, docs/validation.md, "Landing on a host's instants")
        intervals += 1;
        let sliver = std::env::var("SLIVERS").is_ok() && intervals.is_multiple_of(2);
        let interval = if sliver {
            0.001
        } else if std::env::var("SLIVERS").is_ok() {
            0.049
        } else {
            0.05
        };
        let r = if std::env::var("ADV").is_ok() { s.advance_to(s.time() + interval * tau).map(|_| 0.0) } else { s.step() };
        if let Err(e) = r {
            println!("ERROR {e}");
            break;
        }
        let o = s.outputs();
        // record Fr and h/d while the nose is between 0.8 L and 0.3 L
        if o.front_position < 0.8 * l && o.front_position > 0.3 * l && o.cavity_depth > 0.0 {
            fr_samples.push(o.froude_number);
            a_samples.push(o.cavity_depth / d);
            pce_samples.push(o.closed_end_pressure);
        }
        if std::env::var("CAV").is_ok() {
            // CAV=1: free-surface flags more than 2 dx upstream of the nose (spurious cavities
            // in the full pipe), and every 200 steps where the liquid is in tension (p < 0)
            let pp = s.particles();
            let (xf, dx) = (o.front_position, s.spacing());
            let ahead = (0..pp.x.len()).filter(|&i| pp.free_surface[i] != 0 && pp.x[i] < xf - 2.0 * dx).count();
            cav_sum += ahead;
            cav_steps += 1;
            cav_any += (ahead > 0) as usize;
            if cav_steps % 200 == 0 {
                let (mut ahead, mut nose, mut layer, mut outlet) = (0, 0, 0, 0);
                for &x in (0..pp.x.len()).filter(|&i| pp.p[i] < 0.0).map(|i| &pp.x[i]) {
                    if (x - xf).abs() < 0.5 * d {
                        nose += 1
                    } else if x < xf {
                        ahead += 1
                    } else if x < l {
                        layer += 1
                    } else {
                        outlet += 1
                    }
                }
                println!("   TENSION within d/2 of the nose {nose}, ahead {ahead}, layer {layer}, outlet {outlet}");
            }
        }
        if o.time >= next_print {
            if std::env::var("CAV").is_ok() {
                println!(
                    "   CAV flagged-ahead per step {:.3}, steps with any {:.4}",
                    cav_sum as f64 / cav_steps.max(1) as f64,
                    cav_any as f64 / cav_steps.max(1) as f64
                );
                (cav_sum, cav_steps, cav_any) = (0, 0, 0);
            }
            let dg = s.diagnostics();
            println!(
                "t {:.3} steps {} n {} umax {:.3} xf/d {:.2} Fr {:.3} h/d {:.3} Fr36 {:.3} q/q0 {:.3} pce {:.1} it {} wallcorr {} wall {:.1}s",
                o.time, o.steps, o.particles, s.particles().u.iter().zip(s.particles().v).map(|(u, v)| u.hypot(*v)).fold(0.0, f64::max), o.front_position / d, o.froude_number, o.cavity_depth / d,
                o.froude_number_depth, o.outflow_rate / (0.25 * (g * d * d * d).sqrt()), o.closed_end_pressure,
                dg.last_iterations, dg.wall_corrections, wall.elapsed().as_secs_f64()
            );
            if std::env::var("PROFILE").is_ok() {
                // PROFILE=1: depth h/d (particle area per length) in slabs of d/2 behind the nose
                let pp = s.particles();
                let xf = o.front_position;
                let prof: Vec<String> = [0.5f64, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0]
                    .iter()
                    .filter(|&&k| xf + (k + 0.25) * d < l)
                    .map(|&k| {
                        let n = pp.x.iter().filter(|&&x| (x - xf - k * d).abs() < 0.25 * d).count();
                        format!("{k}:{:.3}", n as f64 * s.particle_volume() / (0.5 * d) / d)
                    })
                    .collect();
                println!("   PROFILE {}", prof.join(" "));
                // the largest speed inside the tube (x < L) and where the fastest particle is
                let sp = |i: usize| pp.u[i].hypot(pp.v[i]);
                let tube = (0..pp.x.len()).filter(|&i| pp.x[i] < l).map(sp).fold(0.0, f64::max);
                let im = (0..pp.x.len()).max_by(|&a, &b| sp(a).total_cmp(&sp(b))).unwrap_or(0);
                println!("   SPEED tube {tube:.3} fastest at x/d {:.2} y/d {:.2}", pp.x[im] / d, pp.y[im] / d);
            }
            next_print += if std::env::var("EVERY").is_ok() { 0.0 } else { 2.0 * tau };
            if std::env::var("EVERY").is_ok() {
                let pp = s.particles();
                let (mut im, mut um) = (0, 0.0);
                for i in 0..pp.x.len() {
                    let sp = pp.u[i].hypot(pp.v[i]);
                    if sp > um {
                        um = sp;
                        im = i;
                    }
                }
                println!(
                    "   max speed {um:.3} at ({:.4}, {:.4}) p {:.1} fs {} pmin {:.0} pmax {:.0}",
                    pp.x[im] / d,
                    pp.y[im] / d,
                    pp.p[im],
                    pp.free_surface[im],
                    pp.p.iter().cloned().fold(f64::INFINITY, f64::min),
                    pp.p.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                );
                let (mut ip, mut pm) = (0, 0.0);
                for i in 0..pp.x.len() {
                    if pp.p[i].abs() > pm {
                        pm = pp.p[i].abs();
                        ip = i;
                    }
                }
                if pm > 2000.0 && std::env::var("DUMP").is_ok() {
                    let h = 1.5 * s.spacing();
                    println!("DUMP around {ip}");
                    for j in 0..pp.x.len() {
                        let r = (pp.x[j] - pp.x[ip]).hypot(pp.y[j] - pp.y[ip]);
                        if r < 2.0 * h {
                            println!(
                                "  j {j} dx {:+.3} dy {:+.3} (x/d {:.3} y/d {:.3}) u {:+.3} v {:+.3} p {:.0} fs {}",
                                (pp.x[j] - pp.x[ip]) / s.spacing(),
                                (pp.y[j] - pp.y[ip]) / s.spacing(),
                                pp.x[j] / d,
                                pp.y[j] / d,
                                pp.u[j],
                                pp.v[j],
                                pp.p[j],
                                pp.free_surface[j]
                            );
                        }
                    }
                    std::process::exit(0);
                }
                let t = s.diagnostics().timings;
                println!(
                    "   nb {:.1} asm {:.1} solve {:.1} upd {:.1} ms",
                    t.neighbours * 1e3,
                    t.assembly * 1e3,
                    t.solve * 1e3,
                    t.update * 1e3
                );
            }
        }
        if std::env::var("DENS").is_ok() && !dens_done && o.front_position < 0.5 * l {
            dens_done = true;
            let pp = s.particles();
            let dx = s.spacing();
            let k = pipe_isph::sph::kernel::Wendland::new(1.5 * dx);
            let xf = o.front_position;
            let hl = o.cavity_depth;
            let shep = |i: usize| -> f64 {
                let mut sum = 0.0;
                for j in 0..pp.x.len() {
                    let (rx, ry) = (pp.x[j] - pp.x[i], pp.y[j] - pp.y[i]);
                    sum += k.w(rx.hypot(ry));
                    sum += k.w(rx.hypot(-pp.y[j] - pp.y[i]));
                }
                sum * dx * dx * 3f64.sqrt() / 2.0
            };
            let stat = |sel: &dyn Fn(usize) -> bool| {
                let v: Vec<f64> = (0..pp.x.len()).filter(|&i| sel(i)).map(shep).collect();
                (v.iter().sum::<f64>() / v.len().max(1) as f64, v.len())
            };
            let up = stat(&|i| pp.x[i] < xf - 2.0 * d && pp.x[i] > xf - 4.0 * d && pp.y[i] < 0.5 * hl && pp.free_surface[i] == 0);
            let lay = stat(&|i| pp.x[i] > xf + 1.5 * d && pp.x[i] < xf + 4.0 * d && pp.y[i] < 0.5 * hl && pp.free_surface[i] == 0);
            let lay_all = stat(&|i| pp.x[i] > xf + 1.5 * d && pp.x[i] < xf + 4.0 * d);
            // liquid area of the layer window by particle count against the measured depth
            println!(
                "DENS xf/d {:.2} h/d {:.3} shepard upstream {:.4} ({}) layer lower half {:.4} ({}) ; layer count*V/(2.5d*h) {:.4}",
                xf / d,
                hl / d,
                up.0,
                up.1,
                lay.0,
                lay.1,
                lay_all.1 as f64 * dx * dx * 3f64.sqrt() / 2.0 / (2.5 * d * hl)
            );
        }
        if s.observer().and_then(|o| o.nose_arrival_time()).is_some() || o.time > t_max {
            break;
        }
    }
    let o = s.outputs();
    let hist = s.observer().unwrap().front_history();
    // passage-time Fr between 0.8 L and 0.3 L
    let cross = |xf: f64| hist.iter().find(|s| s.1 <= xf).map(|s| s.0);
    let fr_pass = match (cross(0.8 * l), cross(0.3 * l)) {
        (Some(a), Some(b)) => 0.5 * l / (b - a) / (g * d).sqrt(),
        _ => f64::NAN,
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    // the still liquid's head above the cavity's and what it does not explain, Fr − ½ − β
    // (`observe::head_above_cavity`, on the scene of `pipe`)
    let head = pipe_isph::observe::head_above_cavity(
        mean(&pce_samples),
        fr_pass,
        &pipe_isph::PipeConfig { height: d, gravity: g, ..Default::default() },
    );
    println!("HEAD beta {head:+.5} rest {:+.5}", fr_pass - 0.5 - head);
    println!(
        "END t {:.4} steps {} arrival {:?} (theory {:.4}) Fr_pass {:.4} Fr_mean {:.4} Frmax {:.4} h/d_mean {:.4} wallcorr {} wall {:.1}s left {:.3}",
        o.time,
        o.steps,
        s.observer().unwrap().nose_arrival_time(),
        2.0 * ld * tau,
        fr_pass,
        mean(&fr_samples),
        fr_samples.iter().cloned().fold(0.0, f64::max),
        mean(&a_samples),
        s.diagnostics().wall_corrections,
        wall.elapsed().as_secs_f64(),
        o.liquid_volume / (l * d)
    );
}

/// Solvers of a comma-separated env list (SOLVERS=Cholesky,IcCg), all of them by default.
fn solvers() -> Vec<pipe_isph::solver::PpeSolver> {
    use pipe_isph::solver::PpeSolver::*;
    let all = [TwoLevelCg, Cholesky, JacobiCg];
    match std::env::var("SOLVERS") {
        Ok(v) => v.split(',').filter_map(|n| all.iter().find(|s| format!("{s:?}") == n).copied()).collect(),
        Err(_) => all.to_vec(),
    }
}

fn env_list<T: std::str::FromStr + Clone>(name: &str, default: &[T]) -> Vec<T> {
    match std::env::var(name) {
        Ok(v) => v.split(',').filter_map(|x| x.parse().ok()).collect(),
        Err(_) => default.to_vec(),
    }
}

/// Time `steps` steps of every solver × thread count from the same saved state (the state is
/// restored before each row; the solver and the thread count do not change the state format).
fn table(s0: &Solver, scene: &SceneConfig, steps_of: impl Fn(pipe_isph::solver::PpeSolver) -> usize) {
    let saved = s0.save_state();
    let n = s0.particles().x.len();
    let reps: usize = std::env::var("REPS").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
    for _ in 0..reps {
        for solver in solvers() {
            for threads in env_list("THREADS", &[1usize, 2]) {
                let method = Method { threads, cfl: 0.2, ..Default::default() };
                let mut s = Solver::new(scene.clone(), method).unwrap();
                s.restore_state(&saved).unwrap();
                s.set_ppe_solver(solver);
                let steps = steps_of(solver);
                let (mut tn, mut ta, mut ts, mut tu, mut it, mut it0, mut it1) = (0.0, 0.0, 0.0, 0.0, 0, 0, 0);
                // LAND=1: every step cut to 0.999 of the stable one, as a host landing on its
                // instants cuts them (the residual is then kept, `Solver::step_limited`)
                let land = std::env::var("LAND").is_ok();
                let step = |s: &mut Solver| if land { s.step_limited(0.999 * s.next_dt()).unwrap() } else { s.step().unwrap() };
                // steps to grow the buffers of this solver (grow-only, amortised), not timed
                for _ in 0..3 {
                    step(&mut s);
                }
                let a0 = ALLOCS.load(Relaxed);
                let w = Instant::now();
                for k in 0..steps {
                    step(&mut s);
                    let t = s.diagnostics().timings;
                    tn += t.neighbours;
                    ta += t.assembly;
                    ts += t.solve;
                    tu += t.update;
                    it += t.iterations;
                    if k == 0 {
                        it0 = t.iterations;
                    }
                    it1 = t.iterations;
                }
                let total = w.elapsed().as_secs_f64() / steps as f64;
                let allocs = ALLOCS.load(Relaxed) - a0;
                let k = 1e3 / steps as f64;
                println!(
                    "| {n} | {solver:?} | {threads} | {steps} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} ({}–{}) | {:.2} | {allocs} |",
                    total * 1e3,
                    tn * k,
                    ta * k,
                    ts * k,
                    tu * k,
                    it / steps,
                    it0,
                    it1,
                    total * 1e6 / n as f64
                );
            }
        }
    }
}

fn header() {
    println!("| particles | solver | threads | steps | ms/step | neighbours | assembly | solve | update | CG it mean (first–last) | µs/particle-step | allocations |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
}

/// `bench`: 5 steps after the opening (a fresh start, the hardest stretch for CG).
fn bench() {
    use pipe_isph::solver::PpeSolver;
    header();
    for ppd in env_list("SIZES", &[20u32, 40, 80]) {
        let scene = pipe(ppd, 22.0, 0.0);
        let mut s = Solver::new(scene.clone(), Method { cfl: 0.2, ..Default::default() }).unwrap();
        for _ in 0..5 {
            s.step().unwrap();
        }
        table(&s, &scene, |solver| match (ppd, solver) {
            (80, PpeSolver::JacobiCg) => 3,
            (80, _) => 5,
            (40, _) => 10,
            _ => 30,
        });
    }
}

/// `at T [ppd] [steps]`: the default scene (L/d 20) advanced to time T with the default solver,
/// then every solver from that state (the steady stretch of the emptying).
fn at(args: &[String]) {
    let t: f64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let ppd: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(30);
    let scene = pipe(ppd, 20.0, 0.0);
    let mut s = Solver::new(scene.clone(), Method { cfl: 0.2, ..Default::default() }).unwrap();
    let w = Instant::now();
    // a cache of the advanced state (the same state whatever produced it: bit-identical runs)
    let cache = std::env::temp_dir().join(format!("pipe_isph_at_{t}_{ppd}.state"));
    match std::fs::read(&cache) {
        Ok(b) if s.restore_state(&b).is_ok() => {}
        _ => {
            s.advance_to(t).unwrap();
            let _ = std::fs::write(&cache, s.save_state());
        }
    }
    println!(
        "advanced to t = {t} s ({} steps, {} particles) in {:.1} s",
        s.outputs().steps,
        s.particles().x.len(),
        w.elapsed().as_secs_f64()
    );
    header();
    table(&s, &scene, |_| steps);
}

fn tank(args: &[String]) {
    let ppd: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(20);
    let tend: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let h = 0.1;
    let cfg = pipe_isph::TankConfig { width: 2.0 * h, depth: h, particles_per_depth: ppd, density: 1000.0, gravity: 9.81 };
    let scheme = if args.get(2).map(|s| s == "paper").unwrap_or(false) { Scheme::Paper } else { Scheme::Corrected };
    let shifting = args.get(3).map(|s| s != "noshift").unwrap_or(true);
    let cfl: f64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0.1);
    let mut s = Solver::new(SceneConfig::Tank(cfg), Method { scheme, shifting, cfl, ..Default::default() }).unwrap();
    let w = Instant::now();
    let mut next = 0.0;
    while s.time() < tend {
        if let Err(e) = s.step() {
            println!("ERROR {e}");
            break;
        }
        if s.time() >= next {
            let p = s.particles();
            let umax = p.u.iter().zip(p.v).map(|(u, v)| (u * u + v * v).sqrt()).fold(0.0, f64::max);
            let mut emax: f64 = 0.0;
            let mut at = (0.0, 0.0);
            for i in 0..p.x.len() {
                if p.y[i] < 0.8 * h {
                    let e = (p.p[i] - 1000.0 * 9.81 * (h - p.y[i])).abs() / (1000.0 * 9.81 * h);
                    if e > emax {
                        emax = e;
                        at = (p.x[i], p.y[i]);
                    }
                }
            }
            let t = s.diagnostics().timings;
            println!("t {:.3} steps {} umax/sqrt(gH) {:.2e} max p err {:.3e} at {:?} it {} corr {} nb {:.2}ms asm {:.2}ms solve {:.2}ms upd {:.2}ms wall {:.1}",
                s.time(), s.outputs().steps, umax / (9.81f64 * h).sqrt(), emax, at, t.iterations, s.diagnostics().wall_corrections,
                t.neighbours*1e3, t.assembly*1e3, t.solve*1e3, t.update*1e3, w.elapsed().as_secs_f64());
            next += 0.1;
        }
    }
}

fn dbg(args: &[String]) {
    let ppd: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(10);
    let h = 0.1;
    let cfg = pipe_isph::TankConfig { width: 2.0 * h, depth: h, particles_per_depth: ppd, density: 1000.0, gravity: 9.81 };
    let nsteps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let closed = args.get(2).map(|s| s == "closed").unwrap_or(false);
    let mut s = if closed {
        Solver::new(pipe(ppd, 5.0, 0.0), Method::default()).unwrap()
    } else {
        Solver::new(SceneConfig::Tank(cfg), Method::default()).unwrap()
    };
    if closed {
        s.set_valve_opening(0.0).unwrap();
    }
    for _ in 0..nsteps {
        s.step().unwrap();
    }
    let p = s.particles();
    let mut idx: Vec<usize> = (0..p.x.len()).collect();
    idx.sort_by(|&a, &b| (p.u[b].hypot(p.v[b])).partial_cmp(&p.u[a].hypot(p.v[a])).unwrap());
    for &i in idx.iter().take(15) {
        println!(
            "i {i} x {:.4} y {:.4} u {:.4} v {:.4} p {:.1} p_hyd {:.1} fs {}",
            p.x[i],
            p.y[i],
            p.u[i],
            p.v[i],
            p.p[i],
            9810.0 * (h - p.y[i]),
            p.free_surface[i]
        );
    }
    let ytop = p.y.iter().cloned().fold(0.0, f64::max);
    for i in 0..p.x.len() {
        if (p.x[i] - 0.1).abs() < 0.006 {
            println!(
                "col x {:.4} y {:.4} p {:.1} p(ytop) {:.1} v {:.4} u {:.4} fs {}",
                p.x[i],
                p.y[i],
                p.p[i],
                9810.0 * (ytop - p.y[i]),
                p.v[i],
                p.u[i],
                p.free_surface[i]
            );
        }
    }
    let fsn: Vec<_> =
        (0..p.x.len()).filter(|&i| p.free_surface[i] != 0).map(|i| (format!("{:.3}", p.x[i]), format!("{:.3}", p.y[i]))).collect();
    println!("fs {} : {:?}", fsn.len(), &fsn[..fsn.len().min(60)]);
}

fn snap(args: &[String]) {
    let ppd: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(10);
    let ld: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let t: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let x0: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(ld - 4.0);
    let d = 0.05;
    let shifting = std::env::var("NOSHIFT").is_err();
    let mut s = Solver::new(pipe(ppd, ld, 0.0), Method { shifting, ..Default::default() }).unwrap();
    if let Err(e) = s.advance_to(t) {
        println!("ERR {e}");
    }
    let p = s.particles();
    let (nx, ny) = (100usize, 24usize);
    let w = 5.0 * d / nx as f64;
    let hgt = 1.4 * d / ny as f64;
    let mut g = vec![vec![' '; nx]; ny];
    for i in 0..p.x.len() {
        let cx = ((p.x[i] - x0 * d) / w).floor();
        let cy = ((p.y[i] + 0.3 * d) / hgt).floor();
        if cx >= 0.0 && (cx as usize) < nx && cy >= 0.0 && (cy as usize) < ny {
            g[cy as usize][cx as usize] = if p.free_surface[i] != 0 { 'o' } else { '#' };
        }
    }
    println!("t {} x from {} d, outlet at {} d, top wall at row {}", s.time(), x0, ld, (1.3 * d / hgt) as usize);
    for row in g.iter().rev() {
        println!("|{}|", row.iter().collect::<String>());
    }
    let o = s.outputs();
    let loose = (0..p.x.len()).filter(|&i| p.x[i] > (ld - 3.0) * d && p.x[i] < (ld - 0.5) * d && p.y[i] > 0.65 * d).count();
    println!("LOOSE {loose} {:?}", o);
}

/// `nose <ppd> <L/d> <from> <to> <every>`: tables of the particles near the nose on the top wall
/// while the nose is between from·L and to·L, every `every` steps (`NC=<C>` sets the CFL number).
/// Per particle: velocity relative to the nose, p, total head p − ρg(d − y) + ρ|u − u_nose|²/2,
/// flag, ∇·r, PPE source, and the acceleration along the relative velocity (a.u) beside
/// gravity's part of it (g.u): on a free surface in steady flow the two are equal. A `layer` line
/// compares the kinematic depth 2–4 d behind the nose (particle volume per length) with the
/// hydraulic depth of its bottom row (p/ρg + y).
fn nose(args: &[String]) {
    let ppd: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(10);
    let ld: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let from: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.6);
    let to: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let every: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(60);
    let (d, g, rho) = (0.05, 9.81, 1000.0);
    let l = ld * d;
    let cfl: f64 = std::env::var("NC").ok().and_then(|v| v.parse().ok()).unwrap_or(0.2);
    let mut s = Solver::new(pipe(ppd, ld, 0.0), study_switches(Method { cfl, threads: 1, ..Default::default() })).unwrap();
    let dx = s.spacing();
    let dy = s.particle_volume() / dx;
    println!("dx {dx:.5} dy {dy:.5} rho g dy {:.1}", rho * g * dy);
    let mut ptop_acc = vec![];
    loop {
        s.step().unwrap();
        let o = s.outputs();
        let xf = o.front_position;
        if xf < to * l || o.time > 4.0 * ld * (d / g).sqrt() {
            break;
        }
        if xf > from * l || !o.steps.is_multiple_of(every) {
            continue;
        }
        let pp = s.particles();
        let (divr, div) = s.last_step_fields();
        let (dvu, dvv) = s.last_step_velocity_change();
        let dtl = s.last_dt();
        let c = o.front_speed;
        // mean pressure of particles in the top row (within dy of the wall) between xf-4d and xf-2d
        let (mut sp, mut n) = (0.0, 0);
        for i in 0..pp.x.len() {
            if pp.x[i] > xf - 4.0 * d && pp.x[i] < xf - 2.0 * d && pp.y[i] > d - dy {
                sp += pp.p[i] - rho * g * (d - pp.y[i]);
                n += 1;
            }
        }
        let ptop = sp / n.max(1) as f64;
        // the layer 2–4 d behind the nose: kinematic depth (particle volume per length) against
        // the hydraulic depth of its bottom row (p/ρg + y)
        let (x0, x1) = (xf + 2.0 * d, xf + 4.0 * d);
        let (mut nk, mut hp, mut nb) = (0usize, 0.0, 0usize);
        for i in 0..pp.x.len() {
            if pp.x[i] > x0 && pp.x[i] < x1 {
                nk += 1;
                if pp.y[i] < dy {
                    hp += pp.p[i] / (rho * g) + pp.y[i];
                    nb += 1;
                }
            }
        }
        if x1 < l {
            println!(
                "layer 2-4 d behind: kinematic h/d {:.4} hydraulic (bottom row) h/d {:.4}",
                nk as f64 * s.particle_volume() / (x1 - x0) / d,
                hp / nb.max(1) as f64 / d
            );
        }
        let s_est = -(ptop + 0.5 * rho * c * c);
        ptop_acc.push(s_est);
        println!(
            "t {:.4} step {} xf/d {:.3} Fr {:.3} pce {:.1} ptop(wall) {:.1} -rho c^2/2 {:.1} suction {:.1}",
            o.time,
            o.steps,
            xf / d,
            o.froude_number,
            o.closed_end_pressure,
            ptop,
            -0.5 * rho * c * c,
            s_est
        );
        let mut idx: Vec<usize> =
            (0..pp.x.len()).filter(|&i| pp.x[i] > xf - 4.0 * dx && pp.x[i] < xf + 4.0 * dx && pp.y[i] > d - 3.6 * dy).collect();
        idx.sort_by(|&a, &b| (pp.y[b] - pp.y[a]).signum().partial_cmp(&0.0).unwrap().then(pp.x[a].partial_cmp(&pp.x[b]).unwrap()));
        idx.sort_by(|&a, &b| {
            ((d - pp.y[a]) / dy).floor().partial_cmp(&((d - pp.y[b]) / dy).floor()).unwrap().then(pp.x[a].partial_cmp(&pp.x[b]).unwrap())
        });
        for &i in &idx {
            let (ur, vr) = (pp.u[i] + c, pp.v[i]);
            let ul = (ur * ur + vr * vr).sqrt().max(1e-12);
            let (ax, ay) = (dvu[i] / dtl, dvv[i] / dtl);
            let head = pp.p[i] - rho * g * (d - pp.y[i]) + 0.5 * rho * ul * ul;
            println!("   x-xf {:+6.2}dx depth {:5.2}dy u+c {:+.3} v {:+.3} p {:+6.1} head {:+6.1} fs {} divr {:.2} div* {:+.3} a.u {:+6.2} g.u {:+6.2}",
                (pp.x[i] - xf) / dx, (d - pp.y[i]) / dy, ur, vr, pp.p[i], head, pp.free_surface[i], divr[i], div[i], (ax * ur + ay * vr) / ul, -g * vr / ul);
        }
    }
    let m = ptop_acc.iter().sum::<f64>() / ptop_acc.len().max(1) as f64;
    println!("mean suction {m:.1} Pa = {:.3} rho g dy", m / (rho * g * dy));
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    if args.first().map(|s| s == "snap").unwrap_or(false) {
        snap(&args[1..]);
    } else if args.first().map(|s| s == "dbg").unwrap_or(false) {
        dbg(&args[1..]);
    } else if args.first().map(|s| s == "tank").unwrap_or(false) {
        tank(&args[1..]);
    } else if args.first().map(|s| s == "nose").unwrap_or(false) {
        nose(&args[1..]);
    } else if args.first().map(|s| s == "at").unwrap_or(false) {
        at(&args[1..]);
    } else if args.first().map(|s| s == "run").unwrap_or(false) {
        run(&args[1..]);
    } else {
        bench();
    }
}

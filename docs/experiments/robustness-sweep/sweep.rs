//! Robustness sweep driver (not part of the project). `sweep list` prints the case names;
//! `sweep <case>` runs one case and prints a single `RESULT` line (key=value ...).
//! Run under an outer `timeout` so a hang inside one step is caught too.

use pipe_isph::observe;
use pipe_isph::{DamBreakConfig, Method, PipeConfig, SceneConfig, Scheme, Solver, TankConfig};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;
use std::time::Instant;

const WALL_CAP: f64 = 60.0;
static PANIC_MSG: Mutex<String> = Mutex::new(String::new());

#[derive(Clone, Copy, Debug)]
enum Limit {
    /// until the nose arrives, or the liquid is < 5 %, or this many sqrt(d/g)
    Arrival(f64),
    /// run exactly to this many sqrt(d/g) regardless of arrival
    Time(f64),
    /// this many steps
    Steps(u64),
}

#[derive(Clone)]
enum Kind {
    Pipe(PipeConfig, Method, Limit),
    Tank(TankConfig, Method, f64),
    Dam(DamBreakConfig, Method, f64),
    Special(&'static str),
}

struct Case {
    name: String,
    kind: Kind,
}

fn m1() -> Method {
    Method { threads: 1, ..Default::default() }
}

fn pipe(ppd: u32, ld: f64, theta: f64) -> PipeConfig {
    let d = 0.05;
    PipeConfig { length: ld * d, height: d, inclination_deg: theta, particles_per_height: ppd, ..Default::default() }
}

fn cases() -> Vec<Case> {
    let mut v = vec![];
    let mut add = |name: String, kind: Kind| v.push(Case { name, kind });
    let arr = Limit::Arrival(40.0);
    // resolution
    for ppd in [4u32, 5, 6, 7, 9] {
        for th in [0.0, 30.0] {
            add(format!("ppd{ppd}_ld5_th{th}"), Kind::Pipe(pipe(ppd, 5.0, th), m1(), arr));
        }
    }
    // similarity baseline and tube heights (L/d 10, 10 across)
    let base = pipe(10, 10.0, 0.0);
    add("sim_base_d0.05".into(), Kind::Pipe(base.clone(), m1(), Limit::Arrival(60.0)));
    for d in [1e-4, 1e-3, 10.0, 100.0] {
        add(format!("sim_d{d}"), Kind::Pipe(PipeConfig { height: d, length: 10.0 * d, ..base.clone() }, m1(), Limit::Arrival(60.0)));
    }
    for g in [0.01, 1000.0] {
        add(format!("sim_g{g}"), Kind::Pipe(PipeConfig { gravity: g, ..base.clone() }, m1(), Limit::Arrival(60.0)));
    }
    for rho in [1.0, 1e5] {
        add(format!("sim_rho{rho}"), Kind::Pipe(PipeConfig { density: rho, ..base.clone() }, m1(), Limit::Arrival(60.0)));
    }
    // lengths
    for ppd in [4u32, 8] {
        add(format!("ld2_exact_ppd{ppd}"), Kind::Pipe(pipe(ppd, 2.0, 0.0), m1(), arr));
    }
    add("ld40_ppd8".into(), Kind::Pipe(pipe(8, 40.0, 0.0), m1(), Limit::Arrival(200.0)));
    // inclinations
    for th in [0.01, 1.0, 60.0, 85.0, 89.0, 89.9, 90.0] {
        add(format!("incl{th}"), Kind::Pipe(pipe(8, 5.0, th), m1(), arr));
    }
    add("incl90_until_empty".into(), Kind::Pipe(pipe(8, 5.0, 90.0), m1(), Limit::Time(60.0)));
    add("incl0_until_empty".into(), Kind::Pipe(pipe(8, 5.0, 0.0), m1(), Limit::Time(150.0)));
    // valve
    for a in [0.0, 0.001, 0.3, 0.7, 1.0] {
        let lim = if a == 0.0 || a == 0.001 { Limit::Time(5.0) } else { arr };
        add(format!("valve{a}"), Kind::Pipe(PipeConfig { valve_opening: a, ..pipe(8, 5.0, 0.0) }, m1(), lim));
    }
    add("valve0_long".into(), Kind::Pipe(PipeConfig { valve_opening: 0.0, ..pipe(8, 5.0, 0.0) }, m1(), Limit::Time(30.0)));
    add("valve0_th30".into(), Kind::Pipe(PipeConfig { valve_opening: 0.0, ..pipe(8, 5.0, 30.0) }, m1(), Limit::Time(10.0)));
    // outlet region
    for o in [0.01, 0.1, 10.0] {
        add(format!("outlet{o}"), Kind::Pipe(PipeConfig { outlet_region: o, ..pipe(8, 5.0, 0.0) }, m1(), arr));
    }
    // method
    add("cfl1e-4_steps".into(), Kind::Pipe(pipe(8, 5.0, 0.0), Method { cfl: 1e-4, ..m1() }, Limit::Steps(200)));
    for c in [0.5, 1.0] {
        add(format!("cfl{c}"), Kind::Pipe(pipe(8, 5.0, 0.0), Method { cfl: c, ..m1() }, arr));
    }
    for r in [0.0, 1.0] {
        add(format!("rdc{r}"), Kind::Pipe(pipe(8, 5.0, 0.0), Method { residual_damping_cfl: r, ..m1() }, arr));
    }
    for a in [0.0, 10.0] {
        add(format!("shift{a}"), Kind::Pipe(pipe(8, 5.0, 0.0), Method { shift_coefficient: a, ..m1() }, arr));
        add(format!("shift_tension{a}"), Kind::Pipe(pipe(8, 5.0, 0.0), Method { shift_coefficient_tension_near_surface: a, ..m1() }, arr));
    }
    for t in [1e-2, 1e-14] {
        add(format!("tol{t}"), Kind::Pipe(pipe(8, 5.0, 0.0), Method { solver_tolerance: t, ..m1() }, arr));
    }
    add("paper_scheme".into(), Kind::Pipe(pipe(8, 5.0, 0.0), Method { scheme: Scheme::Paper, ..m1() }, arr));
    add("noshift".into(), Kind::Pipe(pipe(8, 5.0, 0.0), Method { shifting: false, ..m1() }, arr));
    add("nocone".into(), Kind::Pipe(pipe(8, 5.0, 0.0), Method { contact_cone: false, ..m1() }, arr));
    add("consistent_source".into(), Kind::Pipe(pipe(8, 5.0, 0.0), Method { consistent_source: true, ..m1() }, arr));
    // tank
    for ppd in [4u32, 5, 7] {
        add(format!("tank_ppd{ppd}"), Kind::Tank(TankConfig { width: 0.2, depth: 0.1, particles_per_depth: ppd, density: 1000.0, gravity: 9.81 }, m1(), 30.0));
    }
    add("tank_narrow_w0.1H".into(), Kind::Tank(TankConfig { width: 0.01, depth: 0.1, particles_per_depth: 4, density: 1000.0, gravity: 9.81 }, m1(), 30.0));
    add("tank_narrow_w0.3H".into(), Kind::Tank(TankConfig { width: 0.03, depth: 0.1, particles_per_depth: 7, density: 1000.0, gravity: 9.81 }, m1(), 30.0));
    add("tank_wide_w50H".into(), Kind::Tank(TankConfig { width: 5.0, depth: 0.1, particles_per_depth: 4, density: 1000.0, gravity: 9.81 }, m1(), 10.0));
    add("tank_tiny_1e-3".into(), Kind::Tank(TankConfig { width: 0.0037, depth: 0.001, particles_per_depth: 5, density: 1.0, gravity: 9.81 }, m1(), 30.0));
    // dam break
    for ppw in [4u32, 5, 7] {
        add(format!("dam_ppw{ppw}"), Kind::Dam(DamBreakConfig { column_width: 0.1, tank_length: 0.4, particles_per_width: ppw, density: 1000.0, gravity: 9.81 }, m1(), 12.0));
    }
    add("dam_tank1.01a".into(), Kind::Dam(DamBreakConfig { column_width: 0.1, tank_length: 0.101, particles_per_width: 5, density: 1000.0, gravity: 9.81 }, m1(), 12.0));
    add("dam_tank1.3a".into(), Kind::Dam(DamBreakConfig { column_width: 0.1, tank_length: 0.13, particles_per_width: 5, density: 1000.0, gravity: 9.81 }, m1(), 12.0));
    add("dam_tank100a".into(), Kind::Dam(DamBreakConfig { column_width: 0.1, tank_length: 10.0, particles_per_width: 5, density: 1000.0, gravity: 9.81 }, m1(), 12.0));
    for ppw in [10u32, 20] {
        add(format!("dam_ppw{ppw}"), Kind::Dam(DamBreakConfig { column_width: 0.1, tank_length: 0.4, particles_per_width: ppw, density: 1000.0, gravity: 9.81 }, m1(), 12.0));
    }
    add("tank_w1e-9".into(), Kind::Tank(TankConfig { width: 1e-9, depth: 0.1, particles_per_depth: 4, density: 1000.0, gravity: 9.81 }, m1(), 10.0));
    add("tank_w1e-9_ppd40".into(), Kind::Tank(TankConfig { width: 1e-9, depth: 0.1, particles_per_depth: 40, density: 1000.0, gravity: 9.81 }, m1(), 10.0));
    let b30 = pipe(10, 10.0, 30.0);
    add("sim30_base".into(), Kind::Pipe(b30.clone(), m1(), Limit::Arrival(60.0)));
    add("sim30_d1e-4".into(), Kind::Pipe(PipeConfig { height: 1e-4, length: 1e-3, ..b30.clone() }, m1(), Limit::Arrival(60.0)));
    add("sim30_d100".into(), Kind::Pipe(PipeConfig { height: 100.0, length: 1000.0, ..b30.clone() }, m1(), Limit::Arrival(60.0)));
    add("sim30_g1000".into(), Kind::Pipe(PipeConfig { gravity: 1000.0, ..b30.clone() }, m1(), Limit::Arrival(60.0)));
    add("sim30_rho1".into(), Kind::Pipe(PipeConfig { density: 1.0, ..b30.clone() }, m1(), Limit::Arrival(60.0)));
    add("cfl1_th60".into(), Kind::Pipe(pipe(8, 5.0, 60.0), Method { cfl: 1.0, ..m1() }, Limit::Arrival(40.0)));
    add("cfl1_ld20_ppd10".into(), Kind::Pipe(pipe(10, 20.0, 0.0), Method { cfl: 1.0, ..m1() }, Limit::Arrival(100.0)));
    // specials
    for s in [
        "threads0",
        "threads3",
        "adv_1e-6_x300",
        "adv_1e-11_x300",
        "adv_5e-13_x1e6",
        "adv_one_call",
        "adv_backwards",
        "adv_nan_inf_neg",
        "step_limited_odd",
        "step_after_error",
        "valve_close_midrun",
        "valve_toggle_every_step",
        "valve_nan",
        "capi",
        "corner_probe",
        "lone_probe",
        "adv_huge",
        "tol_probe",
        "gate_probe",
        "restore_foreign",
        "validate_probe",
    ] {
        add(s.into(), Kind::Special(s));
    }
    v
}

// ---------------------------------------------------------------------------------------------

#[derive(Default)]
struct Rec {
    fields: Vec<(String, String)>,
}
impl Rec {
    fn put(&mut self, k: &str, v: impl std::fmt::Display) {
        self.fields.push((k.into(), v.to_string()));
    }
    fn line(&self, name: &str) -> String {
        let mut s = format!("RESULT case={name}");
        for (k, v) in &self.fields {
            s.push_str(&format!(" {k}={}", v.replace(' ', "_")));
        }
        s
    }
}

fn raw_nonfinite(s: &Solver) -> Option<String> {
    if let Some(o) = s.observer() {
        let r = o.outputs();
        for (n, v) in [
            ("outflow_rate", r.outflow_rate),
            ("front_position", r.front_position),
            ("front_speed", r.front_speed),
            ("froude_number", r.froude_number),
            ("froude_number_depth", r.froude_number_depth),
            ("cavity_depth", r.cavity_depth),
            ("liquid_volume", r.liquid_volume),
            ("closed_end_pressure", r.closed_end_pressure),
        ] {
            if !v.is_finite() {
                return Some(format!("observer.{n}={v}"));
            }
        }
    }
    let p = s.particles();
    for (n, a) in [("x", p.x), ("y", p.y), ("u", p.u), ("v", p.v), ("p", p.p)] {
        if let Some(i) = a.iter().position(|v| !v.is_finite()) {
            return Some(format!("particle.{n}[{i}]={}", a[i]));
        }
    }
    let o = s.outputs();
    if !(o.time.is_finite()) {
        return Some(format!("time={}", o.time));
    }
    None
}

fn max_speed(s: &Solver) -> f64 {
    let p = s.particles();
    p.u.iter().zip(p.v).map(|(u, v)| u.hypot(*v)).fold(0.0, f64::max)
}

/// particles outside the walls: pipe: x<0, or inside 0..L with y<0 or y>d; gate leaks
fn outside_pipe(s: &Solver, c: &PipeConfig, valve: f64) -> (usize, usize) {
    let p = s.particles();
    let (l, d) = (c.length, c.height);
    let dx = s.spacing();
    let mut out = 0;
    let mut leak = 0;
    for i in 0..p.x.len() {
        let (x, y) = (p.x[i], p.y[i]);
        if x < 0.0 || (x <= l && (y < 0.0 || y > d)) {
            out += 1;
        }
        if valve < 1.0 && x > l && x < l + 2.0 * dx && y > valve * d + dx && y < d {
            leak += 1;
        }
        if valve == 0.0 && x > l {
            leak += 1;
        }
    }
    (out, leak)
}

fn run_pipe(c: PipeConfig, m: Method, lim: Limit, r: &mut Rec) {
    let (d, g, l) = (c.height, c.gravity, c.length);
    let tau = (d / g).sqrt();
    let ld = l / d;
    let t_benj = 2.0 * ld * tau;
    let mut s = match Solver::new(SceneConfig::Pipe(c.clone()), m.clone()) {
        Ok(s) => s,
        Err(e) => {
            r.put("outcome", "refused");
            r.put("msg", e);
            return;
        }
    };
    let n0 = s.particles().x.len();
    r.put("n0", n0);
    let v0 = l * d;
    let th = c.inclination_deg.to_radians();
    let vbound = (2.0 * g * (d + l * th.sin() + c.outlet_region.max(0.0) * d + 3.0 * s.spacing())).sqrt();
    let w = Instant::now();
    let mut outcome = "ok".to_string();
    let mut frmax: f64 = 0.0;
    let mut frmax_t = 0.0;
    let (mut outmax, mut leakmax) = (0usize, 0usize);
    let mut nonfinite = None;
    let mut vmax: f64 = 0.0;
    let mut volmax: f64 = 0.0;
    let mut dtmin = f64::INFINITY;
    let mut dtmax: f64 = 0.0;
    let mut wallcorr_rate_max: f64 = 0.0;
    loop {
        let done = match lim {
            Limit::Arrival(tm) => {
                s.observer().unwrap().nose_arrival_time().is_some()
                    || s.observer().unwrap().emptying_time().is_some()
                    || s.time() > tm * tau
            }
            Limit::Time(tm) => s.time() >= tm * tau || s.particles().x.is_empty() && s.time() > 0.0 && false,
            Limit::Steps(n) => s.outputs().steps >= n,
        };
        if done {
            break;
        }
        if w.elapsed().as_secs_f64() > WALL_CAP {
            outcome = "overtime".into();
            break;
        }
        let sw = Instant::now();
        match s.step() {
            Ok(dt) => {
                dtmin = dtmin.min(dt);
                dtmax = dtmax.max(dt);
                if dt <= 0.0 || !dt.is_finite() {
                    outcome = format!("bad_dt_{dt}");
                    break;
                }
            }
            Err(e) => {
                outcome = "err".into();
                r.put("msg", e);
                break;
            }
        }
        let sdt = sw.elapsed().as_secs_f64();
        if sdt > 5.0 {
            r.put("slow_step_s", format!("{sdt:.2}"));
        }
        if nonfinite.is_none() {
            nonfinite = raw_nonfinite(&s);
        }
        let o = s.outputs();
        if o.front_position < l - 4.0 * d && o.froude_number > frmax {
            frmax = o.froude_number;
            frmax_t = o.time / tau;
        }
        let (out, leak) = outside_pipe(&s, &c, c.valve_opening);
        if std::env::var("TRACE").is_ok() && (out > 0 || max_speed(&s) > vbound) {
            let p = s.particles();
            println!("TRACE t/tau {:.3} step {} out {} vmax/vb {:.3} xf/d {:.3} liq {:.4}", s.time() / tau, o.steps, out, max_speed(&s) / vbound, o.front_position / d, o.liquid_volume / v0);
            for i in 0..p.x.len() {
                let (x, y) = (p.x[i], p.y[i]);
                if x < 0.0 || (x <= l && (y < 0.0 || y > d)) || p.u[i].hypot(p.v[i]) > vbound {
                    println!("   OUT i {i} x/d {:.4} y/d {:.4} u {:.3} v {:.3} p {:.1} fs {}", x / d, y / d, p.u[i], p.v[i], p.p[i], p.free_surface[i]);
                }
            }
        }
        outmax = outmax.max(out);
        leakmax = leakmax.max(leak);
        vmax = vmax.max(max_speed(&s));
        volmax = volmax.max(o.liquid_volume / v0);
        let _ = &mut wallcorr_rate_max;
    }
    let o = s.outputs();
    let obs = s.observer().unwrap();
    let hist = obs.front_history();
    let cross = |xf: f64| hist.iter().find(|s| s.1 <= xf).map(|s| s.0);
    let fr_pass = match (cross(0.8 * l), cross(0.3 * l)) {
        (Some(a), Some(b)) if b > a => 0.5 * l / (b - a) / (g * d).sqrt(),
        _ => f64::NAN,
    };
    r.put("outcome", &outcome);
    r.put("steps", o.steps);
    r.put("t_over_tau", format!("{:.4}", o.time / tau));
    r.put("liq_frac", format!("{:.4}", o.liquid_volume / v0));
    r.put("liq_frac_max", format!("{:.4}", volmax));
    r.put("particles", o.particles);
    match obs.nose_arrival_time() {
        Some(t) => r.put("arrival_scaled", format!("{:.5}", t / t_benj)),
        None => r.put("arrival_scaled", "none"),
    }
    if let Some(t) = obs.emptying_time() {
        r.put("emptied_tau", format!("{:.3}", t / tau));
    }
    r.put("xf_over_d", format!("{:.3}", o.front_position / d));
    r.put("Fr_pass", format!("{:.5}", fr_pass));
    r.put("Fr_max_after4d", format!("{:.4}", frmax));
    r.put("Fr_max_at_tau", format!("{:.2}", frmax_t));
    r.put("q_scaled_final", format!("{:.4}", o.outflow_rate / (0.25 * (g * d * d * d).sqrt())));
    r.put("pce_over_rhogd", format!("{:.4}", o.closed_end_pressure / (c.density * g * d)));
    r.put("vmax_over_freefall", format!("{:.3}", vmax / vbound));
    r.put("outside_max", outmax);
    r.put("gate_leak_max", leakmax);
    r.put("wallcorr", s.diagnostics().wall_corrections);
    r.put("dt_min_tau", format!("{:.3e}", dtmin / tau));
    r.put("dt_max_tau", format!("{:.3e}", dtmax / tau));
    r.put("nonfinite", nonfinite.unwrap_or_else(|| "none".into()));
    r.put("wall_s", format!("{:.1}", w.elapsed().as_secs_f64()));
}

fn run_box(scene: SceneConfig, m: Method, t_tau: f64, r: &mut Rec) {
    let (g, hscale, wbox, is_tank) = match &scene {
        SceneConfig::Tank(c) => (c.gravity, c.depth, c.width, true),
        SceneConfig::DamBreak(c) => (c.gravity, c.column_width, c.tank_length, false),
        _ => unreachable!(),
    };
    let tau = (hscale / g).sqrt();
    let mut s = match Solver::new(scene, m) {
        Ok(s) => s,
        Err(e) => {
            r.put("outcome", "refused");
            r.put("msg", e);
            return;
        }
    };
    r.put("n0", s.particles().x.len());
    let vol = s.particle_volume();
    let ep0 = {
        let p = s.particles();
        observe::energies(p.y, p.u, p.v, vol, g, 0.0).1
    };
    let w = Instant::now();
    let mut outcome = "ok".to_string();
    let mut nonfinite = None;
    let (mut outmax, mut vmax, mut ek_ratio_max): (usize, f64, f64) = (0, 0.0, 0.0);
    let mut front_violation: f64 = 0.0;
    let a = hscale;
    while s.time() < t_tau * tau {
        if w.elapsed().as_secs_f64() > WALL_CAP {
            outcome = "overtime".into();
            break;
        }
        if let Err(e) = s.step() {
            outcome = "err".into();
            r.put("msg", e);
            break;
        }
        if nonfinite.is_none() {
            nonfinite = raw_nonfinite(&s);
        }
        let p = s.particles();
        let out = (0..p.x.len()).filter(|&i| p.x[i] < 0.0 || p.x[i] > wbox || p.y[i] < 0.0).count();
        outmax = outmax.max(out);
        vmax = vmax.max(max_speed(&s));
        let (ek, ep) = observe::energies(p.y, p.u, p.v, vol, g, s.last_dt());
        let released = ep0 - ep;
        if is_tank {
            ek_ratio_max = ek_ratio_max.max(ek / (g * hscale * vol * p.x.len() as f64));
        } else if released > 1e-3 * ep0.abs() {
            ek_ratio_max = ek_ratio_max.max(ek / released);
        }
        if std::env::var("TRACE").is_ok() {
            let ymax = p.y.iter().cloned().fold(f64::MIN, f64::max);
            let xmin = p.x.iter().cloned().fold(f64::MAX, f64::min);
            let xmax = p.x.iter().cloned().fold(f64::MIN, f64::max);
            let ymin = p.y.iter().cloned().fold(f64::MAX, f64::min);
            println!("TRACE t/tau {:.3} step {} dt/tau {:.3e} ek {:.4e} released {:.4e} ep0 {:.4e} out {} x[{:.4},{:.4}] y[{:.4},{:.4}] vmax {:.3}", s.time()/tau, s.outputs().steps, s.last_dt()/tau, ek, released, ep0, out, xmin, xmax, ymin, ymax, max_speed(&s));
            if out > 0 { for i in 0..p.x.len() { if p.x[i] < 0.0 || p.x[i] > wbox || p.y[i] < 0.0 { println!("   OUT i {i} x {:.5} y {:.5} u {:.3} v {:.3}", p.x[i], p.y[i], p.u[i], p.v[i]); } } }
        }
        if !is_tank {
            let f = observe::surge_front(p.x, p.y, s.spacing());
            // Ritter: front speed at most 2 sqrt(g 2a)
            let bound = a + 2.0 * (2.0 * g * a).sqrt() * s.time() + 2.0 * s.spacing();
            if f.is_finite() {
                front_violation = front_violation.max(f / bound);
            }
        }
    }
    r.put("outcome", &outcome);
    r.put("steps", s.outputs().steps);
    r.put("t_over_tau", format!("{:.3}", s.time() / tau));
    r.put("particles", s.particles().x.len());
    r.put("outside_max", outmax);
    r.put("vmax_over_sqrt_gH", format!("{:.3e}", vmax / (g * hscale).sqrt()));
    if is_tank {
        r.put("Ek_over_gH_max", format!("{:.3e}", ek_ratio_max));
        // hydrostatic error at the end
        let p = s.particles();
        let rho = match s.scene() {
            SceneConfig::Tank(c) => c.density,
            _ => 0.0,
        };
        let ytop = p.y.iter().cloned().fold(0.0, f64::max);
        let mut emax: f64 = 0.0;
        for i in 0..p.x.len() {
            if p.y[i] < 0.8 * hscale {
                emax = emax.max((p.p[i] - rho * g * (hscale - p.y[i])).abs() / (rho * g * hscale));
            }
        }
        r.put("p_err_max", format!("{emax:.3e}"));
        r.put("ytop_over_H", format!("{:.4}", ytop / hscale));
    } else {
        r.put("Ek_over_released_max", format!("{:.4}", ek_ratio_max));
        r.put("front_over_ritter_max", format!("{:.3}", front_violation));
    }
    r.put("wallcorr", s.diagnostics().wall_corrections);
    r.put("nonfinite", nonfinite.unwrap_or_else(|| "none".into()));
    r.put("wall_s", format!("{:.1}", w.elapsed().as_secs_f64()));
}

fn small() -> (SceneConfig, Method) {
    (SceneConfig::Pipe(pipe(8, 5.0, 0.0)), m1())
}

fn fingerprint(s: &Solver) -> String {
    let p = s.particles();
    let h = p.x.iter().chain(p.y).chain(p.u).chain(p.v).chain(p.p).fold(0u64, |a, v| a.rotate_left(5) ^ v.to_bits());
    format!("{:016x}", h)
}

fn special(name: &str, r: &mut Rec) {
    let tau = (0.05f64 / 9.81).sqrt();
    match name {
        "threads0" | "threads3" => {
            let th = if name == "threads0" { 0 } else { 3 };
            let (sc, m) = small();
            let mut a = Solver::new(sc.clone(), m.clone()).unwrap();
            let mut b = match Solver::new(sc, Method { threads: th, ..m }) {
                Ok(b) => b,
                Err(e) => {
                    r.put("outcome", "refused");
                    r.put("msg", e);
                    return;
                }
            };
            for _ in 0..150 {
                a.step().unwrap();
                b.step().unwrap();
            }
            let same = fingerprint(&a) == fingerprint(&b);
            r.put("outcome", if same { "ok" } else { "differs" });
            r.put("bit_identical_to_1_thread", same);
        }
        "adv_1e-6_x300" | "adv_1e-11_x300" => {
            let h = if name == "adv_1e-6_x300" { 1e-6 } else { 1e-11 };
            let (sc, m) = small();
            let mut s = Solver::new(sc.clone(), m.clone()).unwrap();
            // first advance a bit so the flow is moving
            s.advance_to(5.0 * tau).unwrap();
            let t0 = s.time();
            let n_before = s.outputs().steps;
            let (mut pce_max, mut q_max, mut fr_max): (f64, f64, f64) = (0.0, 0.0, 0.0);
            let mut maxp: f64 = 0.0;
            for k in 1..=300 {
                if let Err(e) = s.advance_to(t0 + k as f64 * h) {
                    r.put("outcome", "err");
                    r.put("at_call", k);
                    r.put("msg", e);
                    return;
                }
                if let Some(nf) = raw_nonfinite(&s) {
                    r.put("outcome", "nonfinite");
                    r.put("nonfinite", nf);
                    return;
                }
                maxp = maxp.max(s.particles().p.iter().cloned().fold(0.0, |a: f64, b| a.max(b.abs())));
                let o = s.outputs();
                pce_max = pce_max.max(o.closed_end_pressure.abs() / (1000.0 * 9.81 * 0.05));
                q_max = q_max.max(o.outflow_rate.abs() / (0.25 * (9.81f64 * 0.05f64.powi(3)).sqrt()));
                fr_max = fr_max.max(o.froude_number.abs());
            }
            r.put("pce_over_rhogd_max_during", format!("{pce_max:.3}"));
            r.put("q_scaled_max_during", format!("{q_max:.3}"));
            r.put("Fr_max_during", format!("{fr_max:.3}"));
            r.put("time_exact", s.time() == t0 + 300.0 * h);
            r.put("time_err", format!("{:.3e}", s.time() - (t0 + 300.0 * h)));
            r.put("steps_during", s.outputs().steps - n_before);
            r.put("pmax_over_rhogd_during", format!("{:.3}", maxp / (1000.0 * 9.81 * 0.05)));
            // then run on to arrival, compare with a free run
            let w = Instant::now();
            let mut outcome = "ok";
            while s.observer().unwrap().nose_arrival_time().is_none() && s.time() < 40.0 * tau {
                if w.elapsed().as_secs_f64() > WALL_CAP {
                    outcome = "overtime";
                    break;
                }
                if let Err(e) = s.step() {
                    r.put("msg", e);
                    outcome = "err";
                    break;
                }
            }
            let mut f = Solver::new(sc, m).unwrap();
            while f.observer().unwrap().nose_arrival_time().is_none() && f.time() < 40.0 * tau {
                f.step().unwrap();
            }
            let tb = 2.0 * 5.0 * tau;
            let a1 = s.observer().unwrap().nose_arrival_time().map(|t| t / tb).unwrap_or(f64::NAN);
            let a2 = f.observer().unwrap().nose_arrival_time().map(|t| t / tb).unwrap_or(f64::NAN);
            r.put("outcome", outcome);
            r.put("arrival_scaled", format!("{a1:.5}"));
            r.put("arrival_free", format!("{a2:.5}"));
            r.put("wallcorr", s.diagnostics().wall_corrections);
            r.put("wallcorr_free", f.diagnostics().wall_corrections);
        }
        "adv_5e-13_x1e6" => {
            let (sc, m) = small();
            let mut s = Solver::new(sc, m).unwrap();
            s.advance_to(0.5).unwrap();
            let (t0, n0) = (s.time(), s.outputs().steps);
            let mut t = t0;
            for _ in 0..1_000_000 {
                t += 5e-13;
                s.advance_to(t).unwrap();
            }
            r.put("outcome", "ok");
            r.put("time_advanced", format!("{:.3e}", s.time() - t0));
            r.put("steps_taken", s.outputs().steps - n0);
        }
        "adv_one_call" => {
            let (sc, m) = small();
            let mut s = Solver::new(sc.clone(), m.clone()).unwrap();
            let w = Instant::now();
            let res = s.advance_to(12.0 * tau);
            let mut f = Solver::new(sc, m).unwrap();
            while f.time() < 12.0 * tau {
                f.step().unwrap();
            }
            r.put("outcome", if res.is_ok() { "ok" } else { "err" });
            if let Err(e) = res {
                r.put("msg", e);
            }
            r.put("time_exact", s.time() == 12.0 * tau);
            r.put("xf_adv", format!("{:.4}", s.outputs().front_position / 0.05));
            r.put("xf_free", format!("{:.4}", f.outputs().front_position / 0.05));
            r.put("steps_adv", s.outputs().steps);
            r.put("steps_free", f.outputs().steps);
            r.put("wall_s", format!("{:.1}", w.elapsed().as_secs_f64()));
        }
        "adv_backwards" => {
            let (sc, m) = small();
            let mut s = Solver::new(sc, m).unwrap();
            s.advance_to(0.3).unwrap();
            let n = s.outputs().steps;
            let res = s.advance_to(0.1);
            r.put("outcome", "ok");
            r.put("advance_to_earlier", format!("{res:?}"));
            r.put("time_after", s.time());
            r.put("steps_changed", s.outputs().steps != n);
            let res2 = s.advance_to(0.3);
            r.put("advance_to_same", format!("{res2:?}"));
        }
        "adv_nan_inf_neg" => {
            let (sc, m) = small();
            let mut s = Solver::new(sc, m).unwrap();
            s.advance_to(0.05).unwrap();
            for (k, t) in [("nan", f64::NAN), ("inf", f64::INFINITY), ("neginf", f64::NEG_INFINITY), ("neg", -1.0), ("zero", 0.0), ("huge", 1e308)] {
                if k == "huge" {
                    // just check the first call does not hang in planning: run with a step cap
                    continue;
                }
                let res = catch_unwind(AssertUnwindSafe(|| s.advance_to(t)));
                let v = match res {
                    Ok(Ok(())) => "Ok".to_string(),
                    Ok(Err(e)) => format!("Err({e})"),
                    Err(_) => "PANIC".into(),
                };
                r.put(&format!("advance_to_{k}"), v);
            }
            r.put("time_after", s.time());
            r.put("outcome", "ok");
        }
        "step_limited_odd" => {
            let (sc, m) = small();
            let mut s = Solver::new(sc, m).unwrap();
            s.advance_to(0.3).unwrap();
            for (k, t) in [("nan", f64::NAN), ("zero", 0.0), ("neg", -1.0), ("inf", f64::INFINITY), ("1e-300", 1e-300), ("5e-324", 5e-324)] {
                let res = catch_unwind(AssertUnwindSafe(|| s.step_limited(t)));
                let v = match res {
                    Ok(Ok(dt)) => format!("Ok({dt:e})"),
                    Ok(Err(e)) => format!("Err({e})"),
                    Err(_) => "PANIC".into(),
                };
                r.put(&format!("step_limited_{k}"), v);
                if let Some(nf) = raw_nonfinite(&s) {
                    r.put(&format!("nonfinite_after_{k}"), nf);
                }
            }
            // run on for a while after the denormal steps
            let mut after = "ok".to_string();
            for _ in 0..200 {
                if let Err(e) = s.step() {
                    after = format!("err: {e}");
                    break;
                }
            }
            r.put("pmax_over_rhogd", format!("{:.3}", s.particles().p.iter().cloned().fold(0.0, |a: f64, b| a.max(b.abs())) / (1000.0 * 9.81 * 0.05)));
            r.put("then_200_steps", after);
            r.put("outcome", "ok");
        }
        "step_after_error" => {
            // cfl 1.0 expected to diverge; if not, use shift 10 + cfl 1
            let mut s = Solver::new(SceneConfig::Pipe(pipe(8, 5.0, 0.0)), Method { scheme: Scheme::Paper, ..m1() }).unwrap();
            let mut first = None;
            for _ in 0..200000 {
                if s.time() > 60.0 * tau {
                    break;
                }
                if let Err(e) = s.step() {
                    first = Some(e);
                    break;
                }
            }
            let Some(e) = first else {
                r.put("outcome", "no_error_to_test");
                return;
            };
            r.put("first_err", &e);
            let fp = fingerprint(&s);
            let t = s.time();
            let mut later = vec![];
            for _ in 0..3 {
                let res = catch_unwind(AssertUnwindSafe(|| s.step()));
                later.push(match res {
                    Ok(Ok(dt)) => format!("Ok({dt:e})"),
                    Ok(Err(e2)) => format!("Err(same={})", e2 == e),
                    Err(_) => "PANIC".into(),
                });
            }
            r.put("later", later.join(","));
            let mut more = 0;
            for _ in 0..50 {
                if s.step().is_ok() { more += 1; }
            }
            r.put("ok_steps_in_50_more_tries", more);
            r.put("state_unchanged", fingerprint(&s) == fp && s.time() == t);
            r.put("advance_after", format!("{:?}", s.advance_to(s.time() + 0.01).map_err(|e| e.to_string())));
            r.put("outputs_finite", raw_nonfinite(&s).is_none());
            r.put("outcome", "ok");
        }
        "valve_close_midrun" => {
            let c = pipe(8, 5.0, 0.0);
            let mut s = Solver::new(SceneConfig::Pipe(c.clone()), m1()).unwrap();
            s.advance_to(4.0 * tau).unwrap();
            s.set_valve_opening(0.0).unwrap();
            let vol_at_close = s.outputs().liquid_volume;
            let mut outcome = "ok".to_string();
            let (mut outmax, mut leakmax) = (0, 0);
            let w = Instant::now();
            while s.time() < 14.0 * tau {
                if w.elapsed().as_secs_f64() > WALL_CAP {
                    outcome = "overtime".into();
                    break;
                }
                if let Err(e) = s.step() {
                    outcome = "err".into();
                    r.put("msg", e);
                    break;
                }
                if std::env::var("TRACE").is_ok() {
                    let p = s.particles();
                    let inside = p.x.iter().filter(|&&x| x <= c.length && x >= 0.0).count();
                    let beyond: Vec<String> = (0..p.x.len()).filter(|&i| p.x[i] > c.length && p.x[i] < c.length + 0.1 * c.height && p.y[i] > 0.0).map(|i| format!("({:.3},{:.3},u{:.2})", p.x[i] / c.height, p.y[i] / c.height, p.u[i])).collect();
                    println!("TRACE t/tau {:.3} inside {} vol {:.5} beyond_gate_near {:?}", s.time() / tau, inside, s.outputs().liquid_volume / (c.length * c.height), beyond);
                }
                let (o, l) = outside_pipe(&s, &c, 0.0);
                outmax = outmax.max(o);
                // particles beyond the gate inside the tube's height band were there before it shut; count x in (L, L+dx)
                leakmax = leakmax.max(l);
            }
            r.put("outcome", outcome);
            r.put("t_over_tau", format!("{:.2}", s.time() / tau));
            r.put("vol_change_after_close", format!("{:.4}", (s.outputs().liquid_volume - vol_at_close) / vol_at_close));
            r.put("outside_max", outmax);
            r.put("beyond_gate_max", leakmax);
            r.put("wallcorr", s.diagnostics().wall_corrections);
            r.put("vmax_over_sqrt_gd", format!("{:.3}", max_speed(&s) / (9.81f64 * 0.05).sqrt()));
            r.put("nonfinite", raw_nonfinite(&s).unwrap_or_else(|| "none".into()));
        }
        "valve_toggle_every_step" => {
            let c = pipe(8, 5.0, 0.0);
            let mut s = Solver::new(SceneConfig::Pipe(c.clone()), m1()).unwrap();
            s.advance_to(2.0 * tau).unwrap();
            let mut outcome = "ok".to_string();
            let w = Instant::now();
            let mut k = 0;
            while s.time() < 10.0 * tau {
                if w.elapsed().as_secs_f64() > WALL_CAP {
                    outcome = "overtime".into();
                    break;
                }
                k += 1;
                s.set_valve_opening(if k % 2 == 0 { 1.0 } else { 0.0 }).unwrap();
                if let Err(e) = s.step() {
                    outcome = "err".into();
                    r.put("msg", e);
                    break;
                }
            }
            r.put("outcome", outcome);
            r.put("t_over_tau", format!("{:.2}", s.time() / tau));
            r.put("outside_max_end", outside_pipe(&s, &c, 1.0).0);
            r.put("wallcorr", s.diagnostics().wall_corrections);
            r.put("nonfinite", raw_nonfinite(&s).unwrap_or_else(|| "none".into()));
        }
        "valve_nan" => {
            let (sc, m) = small();
            let mut s = Solver::new(sc, m).unwrap();
            let mut v = vec![];
            for a in [f64::NAN, -0.0, -1e-300, 1.0 + 1e-16, 2.0] {
                v.push(format!("{a}:{}", s.set_valve_opening(a).map(|_| "Ok".to_string()).unwrap_or_else(|e| format!("Err({e})"))));
            }
            r.put("set_valve", v.join("|"));
            r.put("outcome", "ok");
        }
        "gate_probe" => {
            let c = pipe(8, 5.0, 0.0);
            let (d, l) = (c.height, c.length);
            let mut s = Solver::new(SceneConfig::Pipe(c), m1()).unwrap();
            s.advance_to(4.0 * tau).unwrap();
            s.set_valve_opening(0.0).unwrap();
            let mut prev: Vec<(f64, f64, f64, f64)> = vec![];
            while s.time() < 14.0 * tau {
                let p = s.particles();
                let inside = p.x.iter().filter(|&&x| x <= l && x >= 0.0).count();
                let snap: Vec<(f64, f64, f64, f64)> = (0..p.x.len()).map(|i| (p.x[i], p.y[i], p.u[i], p.v[i])).collect();
                s.step().unwrap();
                let p = s.particles();
                let inside2 = p.x.iter().filter(|&&x| x <= l && x >= 0.0).count();
                if inside2 != inside {
                    println!("step {} t/tau {:.3} inside {} -> {} (particle count {} -> {})", s.outputs().steps, s.time() / tau, inside, inside2, snap.len(), p.x.len());
                    for (i, q) in snap.iter().enumerate() {
                        if q.0 > l - 0.3 * d || q.0 < 0.05 * d || q.1 < 0.05 * d || q.1 > 0.95 * d {
                            let now = if i < p.x.len() { format!("now ({:.4},{:.4})", p.x[i] / d, p.y[i] / d) } else { "gone".into() };
                            if q.0 > l - 0.05 * d || q.0 < 0.02*d { println!("   before i {i} ({:.4},{:.4}) u {:.3} v {:.3} {now}", q.0 / d, q.1 / d, q.2, q.3); }
                        }
                    }
                }
                prev = snap;
            }
            let _ = prev;
            r.put("outcome", "ok");
        }
        "tol_probe" => {
            let mut out = vec![];
            for (ppd, ld) in [(8u32, 5.0), (20, 20.0)] {
                for tol in [1e-2, 1e-6, 1e-10, 1e-12, 1e-14] {
                    // rerun 2: main now refuses solver_tolerance < 1e-12 on purpose; record the refusal
                    let mut s = match Solver::new(SceneConfig::Pipe(pipe(ppd, ld, 0.0)), Method { solver_tolerance: tol, ..m1() }) {
                        Ok(s) => s,
                        Err(e) => { out.push(format!("ppd{ppd}:tol{tol:e}:refused({e})")); continue; }
                    };
                    let mut its = 0;
                    let mut res = "ok".to_string();
                    for _ in 0..30 {
                        if let Err(e) = s.step() { res = format!("{e}"); break; }
                        its += s.diagnostics().last_iterations;
                    }
                    out.push(format!("ppd{ppd}:tol{tol:e}:its{its}:fp{}:{res}", fingerprint(&s)));
                }
            }
            r.put("tol", out.join("|"));
            r.put("outcome", "ok");
        }
        "adv_huge" => {
            let (sc, m) = small();
            let mut s = Solver::new(sc, m).unwrap();
            s.advance_to(0.01).unwrap();
            let res = catch_unwind(AssertUnwindSafe(|| s.advance_to(1e308).map_err(|e| e.to_string())));
            r.put("advance_to_1e308", match res { Ok(x) => format!("{x:?}"), Err(_) => "PANIC".into() });
            r.put("time_after", s.time());
            r.put("outcome", "ok");
        }
        "lone_probe" => {
            // particles with no other particle within the kernel support 2h = 3 dx: is gravity acting on them?
            let mut out = vec![];
            for (sc, label) in [
                (SceneConfig::Pipe(pipe(8, 5.0, 0.0)), "pipe0"),
                (SceneConfig::Pipe(pipe(8, 5.0, 60.0)), "pipe60"),
                (SceneConfig::Pipe(pipe(8, 5.0, 85.0)), "pipe85"),
                (SceneConfig::DamBreak(DamBreakConfig { column_width: 0.1, tank_length: 0.4, particles_per_width: 20, density: 1000.0, gravity: 9.81 }), "dam20"),
            ] {
                let mut s = Solver::new(sc.clone(), m1()).unwrap();
                let g = pipe_isph::scene::gravity(&sc);
                let gm = g[0].hypot(g[1]);
                let (mut n_lone, mut acc_sum, mut n_inside) = (0usize, 0.0, 0usize);
                let sup = 3.0 * s.spacing();
                let tend = match &sc { SceneConfig::Pipe(_) => 12.0 * tau, _ => 12.0 * (0.1f64 / 9.81).sqrt() };
                let lmax = match &sc { SceneConfig::Pipe(c) => c.length, _ => f64::INFINITY };
                while s.time() < tend {
                    let p = s.particles();
                    let n = p.x.len();
                    let lone: Vec<usize> = (0..n).filter(|&i| (0..n).all(|j| j == i || (p.x[j] - p.x[i]).hypot(p.y[j] - p.y[i]) > sup) && p.x[i] < lmax).collect();
                    let before: Vec<(f64, f64, f64, f64)> = lone.iter().map(|&i| (p.x[i], p.y[i], p.u[i], p.v[i])).collect();
                    if s.step().is_err() { break; }
                    let p = s.particles();
                    let dt = s.last_dt();
                    if p.x.len() != n { continue; }
                    for (k, &i) in lone.iter().enumerate() {
                        let (du, dv) = (p.u[i] - before[k].2, p.v[i] - before[k].3);
                        acc_sum += (du * g[0] + dv * g[1]) / (gm * gm * dt);
                        n_lone += 1;
                        if before[k].0 <= lmax { n_inside += 1; }
                    }
                }
                out.push(format!("{label}:lone_particle_steps={n_lone}:mean(a.g/|g|^2)={:.3}", if n_lone > 0 { acc_sum / n_lone as f64 } else { f64::NAN }));
                let _ = n_inside;
            }
            r.put("lone", out.join("|"));
            r.put("outcome", "ok");
        }
        "corner_probe" => {
            let c = pipe(8, 5.0, 0.0);
            let d = c.height;
            let mut s = Solver::new(SceneConfig::Pipe(c), m1()).unwrap();
            for _ in 0..1111 {
                s.step().unwrap();
            }
            for _ in 0..4 {
                let p = s.particles();
                println!("step {} t/tau {:.3}", s.outputs().steps, s.time() / tau);
                for i in 0..p.x.len() {
                    if p.x[i] < 0.4 * d && p.y[i] < 0.4 * d {
                        println!("   i {i} x/d {:.4} y/d {:.4} u {:.3} v {:.3} p {:.1} fs {}", p.x[i] / d, p.y[i] / d, p.u[i], p.v[i], p.p[i], p.free_surface[i]);
                    }
                }
                s.step().unwrap();
            }
            r.put("outcome", "ok");
        }
        "capi" => capi(r),
        "restore_foreign" => {
            let mut a = Solver::new(SceneConfig::Pipe(pipe(6, 5.0, 0.0)), m1()).unwrap();
            a.advance_to(0.2).unwrap();
            let st = a.save_state();
            let mut b = Solver::new(SceneConfig::Tank(TankConfig { width: 0.2, depth: 0.1, particles_per_depth: 5, density: 1000.0, gravity: 9.81 }), m1()).unwrap();
            let res = b.restore_state(&st);
            r.put("restore_pipe_into_tank", format!("{:?}", res.as_ref().map_err(|e| e.to_string())));
            let res2 = catch_unwind(AssertUnwindSafe(|| b.step().map_err(|e| e.to_string())));
            r.put("then_step", match res2 { Ok(x) => format!("{x:?}"), Err(_) => "PANIC".into() });
            r.put("observer_present", b.observer().is_some());
            // truncated / bit-flipped state
            let mut flips = 0;
            let mut panics = 0;
            for k in [12usize, 20, 40, 100, st.len() / 2, st.len() - 9] {
                let mut bad = st.clone();
                bad[k] ^= 0xff;
                let mut c = Solver::new(SceneConfig::Pipe(pipe(6, 5.0, 0.0)), m1()).unwrap();
                match catch_unwind(AssertUnwindSafe(|| c.restore_state(&bad).map(|_| c.step().map(|_| ())))) {
                    Ok(Ok(Ok(_))) => flips += 1,
                    Ok(_) => {}
                    Err(_) => panics += 1,
                }
            }
            r.put("bitflip_accepted_and_stepped", flips);
            r.put("bitflip_panics", panics);
            r.put("outcome", "ok");
        }
        "validate_probe" => {
            let probe = |c: PipeConfig| SceneConfig::Pipe(c).validate().map(|_| "accepted".to_string()).unwrap_or_else(|e| format!("refused({e})"));
            let b = pipe(8, 5.0, 0.0);
            r.put("ppd3", probe(PipeConfig { particles_per_height: 3, ..b.clone() }));
            r.put("ppd_u32max", probe(PipeConfig { particles_per_height: u32::MAX, ..b.clone() }));
            r.put("incl_neg0", probe(PipeConfig { inclination_deg: -0.0, ..b.clone() }));
            r.put("valve_subnormal", probe(PipeConfig { valve_opening: 1e-300, ..b.clone() }));
            r.put("outlet_1e-300", probe(PipeConfig { outlet_region: 1e-300, ..b.clone() }));
            r.put("height_1e-300", probe(PipeConfig { height: 1e-300, length: 1e-299, ..b.clone() }));
            r.put("height_1e300", probe(PipeConfig { height: 1e300, length: 2e300, ..b.clone() }));
            r.put("gravity_1e-300", probe(PipeConfig { gravity: 1e-300, ..b.clone() }));
            r.put("gravity_1e300", probe(PipeConfig { gravity: 1e300, ..b.clone() }));
            r.put("density_1e-300", probe(PipeConfig { density: 1e-300, ..b.clone() }));
            r.put("ld_1e6_ppd4", probe(PipeConfig { length: 1e6 * 0.05, particles_per_height: 4, ..b.clone() }));
            let tp = |c: TankConfig| SceneConfig::Tank(c).validate().map(|_| "accepted".to_string()).unwrap_or_else(|e| format!("refused({e})"));
            r.put("tank_w1e-9", tp(TankConfig { width: 1e-9, depth: 0.1, particles_per_depth: 4, density: 1000.0, gravity: 9.81 }));
            let dp = |c: DamBreakConfig| SceneConfig::DamBreak(c).validate().map(|_| "accepted".to_string()).unwrap_or_else(|e| format!("refused({e})"));
            r.put("dam_tank_1e9", dp(DamBreakConfig { column_width: 0.1, tank_length: 1e9, particles_per_width: 4, density: 1000.0, gravity: 9.81 }));
            // try building the extremes that are accepted (allocation / hang?)
            for (k, c) in [
                ("new_height_1e-300", PipeConfig { height: 1e-300, length: 5e-300, particles_per_height: 4, ..b.clone() }),
                ("new_gravity_1e300", PipeConfig { gravity: 1e300, ..b.clone() }),
                ("new_gravity_1e-300", PipeConfig { gravity: 1e-300, ..b.clone() }),
                ("new_density_1e-300", PipeConfig { density: 1e-300, ..b.clone() }),
                ("new_density_1e300", PipeConfig { density: 1e300, ..b.clone() }),
            ] {
                let res = catch_unwind(AssertUnwindSafe(|| {
                    let mut s = Solver::new(SceneConfig::Pipe(c), m1())?;
                    for _ in 0..20 {
                        s.step()?;
                    }
                    Ok::<_, pipe_isph::Error>(format!("20 steps ok, nonfinite={:?} xf/L={:.3}", raw_nonfinite(&s), s.outputs().front_position / s.observer().map(|_| 1.0).unwrap_or(1.0)))
                }));
                r.put(k, match res {
                    Ok(Ok(s)) => s,
                    Ok(Err(e)) => format!("Err({e})"),
                    Err(_) => "PANIC".into(),
                });
            }
            r.put("outcome", "ok");
        }
        _ => panic!("unknown special {name}"),
    }
}

fn capi(r: &mut Rec) {
    use pipe_isph::ffi::capi::*;
    use std::ffi::{CStr, CString};
    unsafe {
        let cfg = pipe_isph_config_new();
        let set = |n: &str, v: f64| {
            let cn = CString::new(n).unwrap();
            pipe_isph_config_set(cfg, cn.as_ptr(), v)
        };
        let mut notes = vec![];
        notes.push(format!("ppd=6:{:?}", set("particles_per_height", 6.0)));
        notes.push(format!("len=0.25:{:?}", set("tube_length", 0.25)));
        notes.push(format!("threads=1:{:?}", set("threads", 1.0)));
        notes.push(format!("threads=2.5:{:?}", set("threads", 2.5)));
        notes.push(format!("threads=-1:{:?}", set("threads", -1.0)));
        notes.push(format!("ppd=3:{:?}", set("particles_per_height", 3.0)));
        notes.push(format!("ppd=1e10:{:?}", set("particles_per_height", 1e10)));
        notes.push(format!("height=nan:{:?}", set("tube_height", f64::NAN)));
        notes.push(format!("valve=0.5:{:?}", set("valve_opening", 0.5)));
        notes.push(format!("valve=1:{:?}", set("valve_opening", 1.0)));
        notes.push(format!("shifting=0.5:{:?}", set("shifting", 0.5)));
        notes.push(format!("tube_width=1e-300:{:?}", set("tube_width", 1e-300)));
        notes.push(format!("tube_width=1:{:?}", set("tube_width", 1.0)));
        notes.push(format!("unknown:{:?}", set("nope", 1.0)));
        r.put("config_set", notes.join("|"));
        let sim = pipe_isph_new(cfg);
        if sim.is_null() {
            r.put("outcome", "new_failed");
            r.put("msg", CStr::from_ptr(pipe_isph_config_last_error(cfg)).to_string_lossy());
            return;
        }
        let err = || CStr::from_ptr(pipe_isph_last_error(sim)).to_string_lossy().into_owned();
        let mut a = vec![];
        for (k, t) in [("nan", f64::NAN), ("inf", f64::INFINITY), ("neg", -1.0), ("0.2", 0.2), ("0.1_back", 0.1)] {
            let st = pipe_isph_advance_to(sim, t);
            a.push(format!("{k}:{st:?}:{}", if st == PipeIsphStatus::Ok { "".into() } else { err() }));
        }
        r.put("advance_to", a.join("|"));
        let mut o = PipeIsphOutputs::default();
        r.put("outputs", format!("{:?}", pipe_isph_outputs(sim, &mut o)));
        r.put("outputs_null", format!("{:?}", pipe_isph_outputs(sim, std::ptr::null_mut())));
        r.put("null_sim_step", format!("{:?}", pipe_isph_step(std::ptr::null_mut(), std::ptr::null_mut())));
        r.put("valve_nan", format!("{:?}", pipe_isph_set_valve_opening(sim, f64::NAN)));
        let n = pipe_isph_particle_count(sim);
        let mut buf = vec![0.0; n.saturating_sub(1)];
        r.put(
            "particles_small_cap",
            format!("{:?}", pipe_isph_particles(sim, buf.as_mut_ptr(), std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null_mut(), buf.len(), std::ptr::null_mut())),
        );
        let mut size = 0usize;
        r.put("save_size_only", format!("{:?}", pipe_isph_save_state(sim, std::ptr::null_mut(), 0, &mut size)));
        r.put("restore_empty", format!("{:?}", pipe_isph_restore_state(sim, [0u8; 1].as_ptr(), 0)));
        r.put("restore_null_size0", format!("{:?}", pipe_isph_restore_state(sim, std::ptr::null(), 0)));
        r.put("step_ok", format!("{:?}", pipe_isph_step(sim, std::ptr::null_mut())));
        pipe_isph_free(sim);
        pipe_isph_config_free(cfg);
        r.put("outcome", "ok");
    }
}

fn main() {
    let arg = std::env::args().nth(1).unwrap_or_else(|| "list".into());
    let all = cases();
    if arg == "list" {
        for c in &all {
            println!("{}", c.name);
        }
        return;
    }
    std::panic::set_hook(Box::new(|info| {
        let msg = format!("{info}");
        *PANIC_MSG.lock().unwrap() = msg.replace('\n', " ");
    }));
    let Some(case) = all.into_iter().find(|c| c.name == arg) else {
        println!("RESULT case={arg} outcome=unknown_case");
        return;
    };
    let mut rec = Rec::default();
    let kind = case.kind.clone();
    let res = catch_unwind(AssertUnwindSafe(|| match kind {
        Kind::Pipe(c, m, l) => run_pipe(c, m, l, &mut rec),
        Kind::Tank(c, m, t) => run_box(SceneConfig::Tank(c), m, t, &mut rec),
        Kind::Dam(c, m, t) => run_box(SceneConfig::DamBreak(c), m, t, &mut rec),
        Kind::Special(s) => special(s, &mut rec),
    }));
    if res.is_err() {
        rec.put("outcome", "PANIC");
        rec.put("panic", PANIC_MSG.lock().unwrap().clone());
    }
    println!("{}", rec.line(&case.name));
}

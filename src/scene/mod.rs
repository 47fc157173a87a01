//! What is simulated: the wall segments (mirror particles), the initial hexagonal lattice and
//! the region outside which particles leave the simulation. Three scenes: pipe, tank, dam break.

pub mod walls;

use crate::config::{DamBreakConfig, PipeConfig, SceneConfig, TankConfig};
pub use walls::{Corner, Geometry, Wall};

/// The initial fluid: positions, the lattice spacing and the particle volume.
#[derive(Clone, Debug)]
pub struct Lattice {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Spacing along x (the paper's dx).
    pub dx: f64,
    /// Row spacing.
    pub dy: f64,
    pub volume: f64,
}

/// Nearest odd integer to `v` (at least 1): a hexagonal lattice between two walls needs an odd
/// row count so that the first and last rows have the same offset (isph-findings: an even count
/// leaves the two closed-end corners different and a net source in the t = 0⁺ pressure).
pub fn nearest_odd(v: f64) -> usize {
    let n = v.round().max(1.0) as usize;
    if n % 2 == 1 {
        n
    } else if (v - n as f64) >= 0.0 || n == 0 {
        n + 1
    } else {
        n - 1
    }
}

/// Hexagonal lattice filling [x0, x1] × [y0, y1] with nominal spacing `target` (particles
/// across the height ≈ (y1 − y0)/target): an odd number of rows at (k + ½)·dy, even rows at
/// x0 + (i + ¼)·dx, odd rows at x0 + (i + ¾)·dx, dy = (y1 − y0)/rows, dx ≈ 2 dy/√3 adjusted to
/// fit. The ¼/¾ offsets make the mirror images across a vertical wall continue the lattice
/// with the mean spacing dx (gaps ½ dx and 1½ dx in alternate rows); offsets ½/1 would leave
/// a gap of 2 dx in every other row, a first-moment defect that the Brookshaw Laplacian turns
/// into a large error along every vertical wall.
pub fn hex_fill(x0: f64, x1: f64, y0: f64, y1: f64, target: f64) -> Lattice {
    let rows = nearest_odd((y1 - y0) / (target * 3f64.sqrt() / 2.0));
    let dy = (y1 - y0) / rows as f64;
    let nx = (((x1 - x0) / (2.0 * dy / 3f64.sqrt())).round() as usize).max(1);
    let dx = (x1 - x0) / nx as f64;
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for k in 0..rows {
        let yk = y0 + (k as f64 + 0.5) * dy;
        let off = if k % 2 == 0 { 0.25 } else { 0.75 };
        for i in 0..nx {
            x.push(x0 + (i as f64 + off) * dx);
            y.push(yk);
        }
    }
    Lattice { x, y, dx, dy, volume: dx * dy }
}

impl Lattice {
    pub fn of(scene: &SceneConfig) -> Lattice {
        match scene {
            SceneConfig::Pipe(c) => pipe_lattice(c),
            SceneConfig::Tank(c) => tank_lattice(c),
            SceneConfig::DamBreak(c) => dam_lattice(c),
        }
    }
}

fn pipe_lattice(c: &PipeConfig) -> Lattice {
    hex_fill(0.0, c.length, 0.0, c.height, c.height / c.particles_per_height as f64)
}

fn tank_lattice(c: &TankConfig) -> Lattice {
    hex_fill(0.0, c.width, 0.0, c.depth, c.depth / c.particles_per_depth as f64)
}

fn dam_lattice(c: &DamBreakConfig) -> Lattice {
    let a = c.column_width;
    hex_fill(0.0, a, 0.0, 2.0 * a, a / c.particles_per_width as f64)
}

/// Gravity in the scene frame.
pub fn gravity(scene: &SceneConfig) -> [f64; 2] {
    match scene {
        SceneConfig::Pipe(c) => {
            let t = c.inclination_deg.to_radians();
            [c.gravity * t.sin(), -c.gravity * t.cos()]
        }
        SceneConfig::Tank(c) => [0.0, -c.gravity],
        SceneConfig::DamBreak(c) => [0.0, -c.gravity],
    }
}

pub fn density(scene: &SceneConfig) -> f64 {
    match scene {
        SceneConfig::Pipe(c) => c.density,
        SceneConfig::Tank(c) => c.density,
        SceneConfig::DamBreak(c) => c.density,
    }
}

/// A length scale for the runaway-speed check: the largest speed a scene can reach is of order
/// √(g ℓ) with ℓ this length.
pub fn speed_scale_length(scene: &SceneConfig) -> f64 {
    match scene {
        SceneConfig::Pipe(c) => c.height + c.length * c.inclination_deg.to_radians().sin(),
        SceneConfig::Tank(c) => c.depth,
        SceneConfig::DamBreak(c) => 2.0 * c.column_width,
    }
}

/// The walls of a scene; `h` is the smoothing length (sets the outlet region of the pipe),
/// dx and dy the lattice spacings (set the glide of the wall ghosts).
pub fn geometry(scene: &SceneConfig, h: f64, dx: f64, dy: f64) -> Geometry {
    match scene {
        SceneConfig::Pipe(c) => Geometry::pipe(c, h, dx, dy),
        SceneConfig::Tank(c) => Geometry::open_box(c.width, 3.0 * c.depth, dx, dy),
        SceneConfig::DamBreak(c) => Geometry::open_box(c.tank_length, 4.0 * c.column_width, dx, dy),
    }
}

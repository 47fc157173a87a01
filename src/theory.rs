//! Benjamin's (1968) cavity nose computed exactly: steady, inviscid, without surface tension,
//! in the nose's frame. A reference the runs are checked against (tests, docs/validation.md),
//! independent of the particle code; the solver does not use it.
//!
//! Units c = 1 (the nose's speed), d = 1, Q = c d. The strip 0 < ψ < Q of the complex
//! potential f = φ + iψ maps to the upper half t-plane by t = e^{πf/Q} (bottom wall t > 0, top
//! wall −1 < t < 0, free surface t < −1, apex t = −1, upstream t = 0), and that to the upper
//! half of the unit disc by w = −1 − 2/t, w = −(σ + 1/σ)/2: the walls are the real diameter,
//! the free surface the semicircle σ = e^{iγ}, upstream σ = 0, the apex σ = −1. The complex
//! velocity
//!
//! ζ = u − iv = (1 + σ)^{2/3} exp(Σₙ aₙ σⁿ)
//!
//! is real on the walls, 1 upstream, and has the 120° stagnation corner (ζ ∝ f^{1/3}) at the
//! apex. Newton's method fits a₁..a_N and F = c/√(gd) to Bernoulli on the free surface,
//! |ζ|²/2 + (y − 1)/F² = 0, at N + 1 points, y integrated from dz = df/ζ down from the apex
//! (0, 1). F is not imposed: it comes out ½ (0.49981, 0.49990, 0.49993 at N = 30, 45, 60).
//! The face is converged to 10⁻³ d up to 1.2 d behind the apex (N = 30 against 90). Further
//! downstream the series converges slowly: the layer's exponential approach to uniform flow is a
//! fractional power of (1 − σ) at σ = 1. So the layer far behind is not this solution's to
//! give: at N = 60 it is 0.507 d at 3 d behind the apex, where it is ½ d.

use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::PI;

/// The exact nose: its Froude number and its free surface from the apex downstream.
#[derive(Clone, Debug)]
pub struct BenjaminNose {
    /// F = c/√(g d), found, not imposed.
    pub froude: f64,
    /// The free surface as (x, y)/d, x measured downstream from the apex on the top wall y = 1,
    /// from the apex down to y ≈ 0.52.
    pub face: Vec<[f64; 2]>,
}

/// Points of the free-surface integration (γ = π − s³, uniform in s).
const SURFACE_POINTS: usize = 3000;

fn zeta(sigma: Complex<f64>, a: &[f64]) -> Complex<f64> {
    let (mut sum, mut power) = (Complex::new(0.0, 0.0), sigma);
    for &an in a {
        sum += power * an;
        power *= sigma;
    }
    (sigma + 1.0).powf(2.0 / 3.0) * sum.exp()
}

/// γ and z along the free surface, from the apex (γ = π, z = i) downstream.
fn free_surface(a: &[f64]) -> (Vec<f64>, Vec<Complex<f64>>) {
    let s_end = PI.cbrt() * (1.0 - 1e-6);
    let ds = s_end / (SURFACE_POINTS - 1) as f64;
    let slope = |s: f64| -> Complex<f64> {
        if s == 0.0 {
            return Complex::new(0.0, 0.0); // dz/ds ∝ s³ at the apex
        }
        let g = PI - s * s * s;
        // dz/dγ = (dφ/dγ)/ζ with φ = (Q/π) ln(2/(1 − cos γ)); dγ/ds = −3 s²
        let dphi_dg = -1.0 / (PI * (0.5 * g).tan());
        dphi_dg / zeta(Complex::from_polar(1.0, g), a) * (-3.0 * s * s)
    };
    let mut gamma = Vec::with_capacity(SURFACE_POINTS);
    let mut z = Vec::with_capacity(SURFACE_POINTS);
    let (mut zk, mut prev) = (Complex::new(0.0, 1.0), slope(0.0));
    for k in 0..SURFACE_POINTS {
        let s = k as f64 * ds;
        let next = slope(s);
        if k > 0 {
            zk += (prev + next) * (0.5 * ds);
        }
        prev = next;
        gamma.push(PI - s * s * s);
        z.push(zk);
    }
    (gamma, z)
}

/// Bernoulli's residual at the collocation angles (γ falls along the tables).
fn residual(a: &[f64], froude: f64, at: &[f64]) -> DVector<f64> {
    let (gamma, z) = free_surface(a);
    DVector::from_iterator(
        at.len(),
        at.iter().map(|&g| {
            let k = gamma.partition_point(|&gk| gk > g).clamp(1, gamma.len() - 1);
            let w = (gamma[k - 1] - g) / (gamma[k - 1] - gamma[k]);
            let y = z[k - 1].im * (1.0 - w) + z[k].im * w;
            let q = zeta(Complex::from_polar(1.0, g), a).norm();
            0.5 * q * q + (y - 1.0) / (froude * froude)
        }),
    )
}

impl BenjaminNose {
    /// Solves with `order` series terms (30 gives F within 2·10⁻⁴ of ½). None if Newton's
    /// method does not converge.
    pub fn solve(order: usize) -> Option<BenjaminNose> {
        let n = order;
        let at: Vec<f64> = (0..=n).map(|k| PI * (k as f64 + 0.5) / (n + 1) as f64).collect();
        // a start, not imposed: ζ = 2 downstream (Σ aₙ = ln 2 / 3), F = ½
        let mut u = vec![0.0; n + 1];
        u[0] = 2f64.ln() / 3.0;
        u[n] = 0.5;
        for _ in 0..30 {
            let r = residual(&u[..n], u[n], &at);
            let mut jac = DMatrix::zeros(n + 1, n + 1);
            for j in 0..=n {
                let mut du = u.clone();
                du[j] += 1e-7;
                jac.set_column(j, &((residual(&du[..n], du[n], &at) - &r) / 1e-7));
            }
            let step = jac.lu().solve(&(-r))?;
            for (uj, sj) in u.iter_mut().zip(step.iter()) {
                *uj += sj;
            }
            if step.amax() < 1e-11 {
                let (_, z) = free_surface(&u[..n]);
                let face = z.iter().take_while(|zk| zk.im > 0.52).map(|zk| [zk.re, zk.im]).collect();
                return Some(BenjaminNose { froude: u[n], face });
            }
        }
        None
    }

    /// Distance from (x, y)/d to the face placed with its apex at (x0, 1).
    pub fn distance_to_face(&self, x0: f64, x: f64, y: f64) -> f64 {
        self.face.iter().map(|p| (x - x0 - p[0]).hypot(y - p[1])).fold(f64::INFINITY, f64::min)
    }

    /// The exact face fitted to a run's nose: the free-surface particles (`free_surface` ≠ 0)
    /// from one row dy under the top wall y = d down to 0.55 d, from 0.3 d ahead of the
    /// observer's nose position `nose` to 1.2 d behind it; the apex slides along the wall
    /// (0.4 d ahead of `nose` to 0.2 d behind it, steps of 0.0025 d) to the least rms distance.
    /// Lengths in metres; None with fewer than 5 such particles.
    pub fn fit(&self, x: &[f64], y: &[f64], free_surface: &[u8], nose: f64, d: f64, dy: f64) -> Option<FaceFit> {
        let face: Vec<(f64, f64)> = (0..x.len())
            .filter(|&i| free_surface[i] != 0 && (nose - 0.3 * d..nose + 1.2 * d).contains(&x[i]) && (0.55 * d..d - dy).contains(&y[i]))
            .map(|i| (x[i] / d, y[i] / d))
            .collect();
        if face.len() < 5 {
            return None;
        }
        let mean_square = |x0: f64| face.iter().map(|&(x, y)| self.distance_to_face(x0, x, y).powi(2)).sum::<f64>() / face.len() as f64;
        let (apex, ms) = (0..=240)
            .map(|k| nose / d - 0.4 + 0.0025 * k as f64)
            .map(|x0| (x0, mean_square(x0)))
            .fold((f64::NAN, f64::INFINITY), |best, c| if c.1 < best.1 { c } else { best });
        Some(FaceFit { apex: apex * d, rms: ms.sqrt() * d })
    }
}

/// The exact face fitted to a run's nose (`BenjaminNose::fit`).
#[derive(Clone, Copy, Debug)]
pub struct FaceFit {
    /// Apex on the top wall [m].
    pub apex: f64,
    /// Rms distance of the face's particles from the exact face [m].
    pub rms: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Benjamin's energy-conserving nose runs at F = ½ and leaves the wall at 60° (Stokes's
    /// 120° corner); the face reaches more than d behind the apex.
    #[test]
    fn the_exact_nose_runs_at_one_half() {
        let nose = BenjaminNose::solve(30).expect("Newton converged");
        println!("F = {}, face ends at {:?}", nose.froude, nose.face.last());
        assert!((nose.froude - 0.5).abs() < 3e-4, "F = {}", nose.froude);
        let p = nose.face.iter().find(|p| p[1] < 0.999).unwrap();
        let angle = (1.0 - p[1]).atan2(p[0]).to_degrees();
        println!("the face leaves the wall at {angle}°");
        assert!((angle - 60.0).abs() < 1.0, "the face leaves the wall at {angle}°");
        assert!(nose.face.last().unwrap()[0] > 1.0, "the face reaches y = 0.52 d more than d behind the apex");
    }
}

//! Particle operators of section 4, each for one particle i over its neighbour list (fluid and
//! wall ghosts alike). All particles carry the same volume V = ΔVⱼ. With ∇ᵢWᵢⱼ = F rᵢⱼ
//! (rᵢⱼ = xᵢ − xⱼ, F = W'(r)/r < 0):

use super::neighbours::Nb;

/// ∇·r = Σⱼ V (xⱼ − xᵢ)·∇ᵢWᵢⱼ: 2 in the interior of a 2D lattice, about 1 on a flat free surface
/// (Lind et al. 2012 free-surface indicator).
#[inline]
pub fn div_r(nbs: &[Nb], vol: f64) -> f64 {
    -vol * nbs.iter().map(|n| n.f * (n.rx * n.rx + n.ry * n.ry)).sum::<f64>()
}

/// Chen's correction matrix Γᵢ = Σⱼ V ∇ᵢWᵢⱼ ⊗ (xⱼ − xᵢ), eq. (29) (symmetric here), inverted,
/// with what the inverse leaves out (`correction`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correction {
    /// Γ⁻¹ as [a, b, c, d] (row-major), taken with the eigenvalues of Γ raised to at least
    /// `MIN_EIGEN`: a particle whose neighbourhood is thin in one direction (a filament, a
    /// corner) would otherwise have its gradient and divergence in that direction amplified by
    /// 1/λ_min without bound (a safety bound: 0.1, 0.2 and 0.5 made no measurable difference to
    /// the runs of docs/validation.md). Γ = I in a full neighbourhood; where Γ has no positive
    /// eigenvalue (no neighbour) the identity.
    pub inverse: [f64; 4],
    /// I − Γ⁻¹Γ: the part of a linear field's gradient that the corrected gradient misses.
    /// Exactly 0 unless an eigenvalue was raised (then (1 − λ/MIN_EIGEN) along its
    /// eigenvector); I for a particle with no neighbour, whose corrected gradient is 0.
    pub unresolved: [f64; 4],
}

/// Γᵢ of particle i inverted (`Correction`).
#[inline]
pub fn correction(nbs: &[Nb], vol: f64) -> Correction {
    let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
    for n in nbs {
        xx -= n.f * n.rx * n.rx;
        xy -= n.f * n.rx * n.ry;
        yy -= n.f * n.ry * n.ry;
    }
    let (xx, xy, yy) = (vol * xx, vol * xy, vol * yy);
    let half_tr = 0.5 * (xx + yy);
    let r = (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt();
    let (l1, l2) = (half_tr + r, half_tr - r);
    if !(l1 > 0.0) {
        let id = [1.0, 0.0, 0.0, 1.0];
        return Correction { inverse: id, unresolved: id };
    }
    let m = MIN_EIGEN;
    let (c1, c2) = (l1.max(m), l2.max(m));
    // eigenvector of l1: (xy, l1 − xx) or (l1 − yy, xy)
    let (mut ex, mut ey) = if (l1 - xx).abs() + xy.abs() > (l1 - yy).abs() + xy.abs() { (xy, l1 - xx) } else { (l1 - yy, xy) };
    let norm = (ex * ex + ey * ey).sqrt();
    if norm > 0.0 {
        ex /= norm;
        ey /= norm;
    } else {
        ex = 1.0;
        ey = 0.0;
    }
    // Γ⁻¹ = e eᵀ/c1 + f fᵀ/c2, f ⟂ e; I − Γ⁻¹Γ = (1 − l1/c1) e eᵀ + (1 − l2/c2) f fᵀ
    let (a, b) = (1.0 / c1, 1.0 / c2);
    let inverse = [a * ex * ex + b * ey * ey, (a - b) * ex * ey, (a - b) * ex * ey, a * ey * ey + b * ex * ex];
    let (ua, ub) = (1.0 - l1 / c1, 1.0 - l2.max(0.0) / c2);
    let unresolved = if ua == 0.0 && ub == 0.0 {
        [0.0; 4]
    } else {
        [ua * ex * ex + ub * ey * ey, (ua - ub) * ex * ey, (ua - ub) * ex * ey, ua * ey * ey + ub * ex * ex]
    };
    Correction { inverse, unresolved }
}

/// Marrone et al. (2010) scan region of particle i: with n = −∇C/|∇C| the outward normal
/// (∇C = Σ V ∇ᵢWᵢⱼ), t ⟂ n and T = xᵢ + h n, the umbrella is the cone of half-angle 45° from xᵢ
/// along n (the square |n·(xⱼ − T)| + |t·(xⱼ − T)| < h, within √2 h of xᵢ) capped by the disc
/// |xⱼ − T| < h. True when no neighbour (fluid or ghost) lies in it: i is on a free surface,
/// however closely the particles behind it are packed. Also true for a particle with ∇C = 0 and
/// no neighbour.
#[inline]
pub fn scan_cone_empty(nbs: &[Nb], grad_c: [f64; 2], h: f64) -> bool {
    let l = (grad_c[0] * grad_c[0] + grad_c[1] * grad_c[1]).sqrt();
    if !(l > 0.0) {
        return nbs.is_empty();
    }
    let (nx, ny) = (-grad_c[0] / l, -grad_c[1] / l);
    let r2 = 2.0 * h * h;
    !nbs.iter().any(|nb| {
        // xⱼ − xᵢ = −rᵢⱼ; xⱼ − T = −rᵢⱼ − h n
        let (ax, ay) = (-nb.rx, -nb.ry);
        let (tx, ty) = (ax - h * nx, ay - h * ny);
        if ax * ax + ay * ay >= r2 {
            tx * tx + ty * ty < h * h
        } else {
            (tx * nx + ty * ny).abs() + (ty * nx - tx * ny).abs() < h
        }
    })
}

/// Eigenvalues of Γ are raised to at least this before inverting.
pub const MIN_EIGEN: f64 = 0.2;

/// Σⱼ V (fⱼ − fᵢ) ∇ᵢWᵢⱼ, eq. (15); multiply by Γ⁻¹ for the corrected gradient of eq. (29).
#[inline]
pub fn gradient_sum(nbs: &[Nb], vol: f64, fi: f64, f: impl Fn(usize) -> f64) -> [f64; 2] {
    let (mut gx, mut gy) = (0.0, 0.0);
    for n in nbs {
        let df = f(n.j as usize) - fi;
        gx += df * n.f * n.rx;
        gy += df * n.f * n.ry;
    }
    [vol * gx, vol * gy]
}

/// The value at xᵢ of the W-weighted least-squares plane through the neighbours' values, i's own
/// value left out: exact for a linear field, so a gradient taken about it is still exact for
/// one, but a spike at i does not enter it. None where the neighbours do not span a plane.
#[inline]
pub fn neighbour_fit(nbs: &[Nb], f: impl Fn(usize) -> f64) -> Option<f64> {
    let mut fit = PlaneFit::default();
    for n in nbs {
        fit.add(n, f(n.j as usize));
    }
    fit.value()
}

/// Σⱼ V (fⱼ − f̂ᵢ) ∇ᵢWᵢⱼ with f̂ᵢ = `neighbour_fit` (fᵢ where that is undefined), in one pass
/// over the neighbours. Written as Σ V (fⱼ − fᵢ) ∇ᵢWᵢⱼ + (fᵢ − f̂ᵢ) Σ V ∇ᵢWᵢⱼ, so that a constant
/// field still gives exactly zero.
#[inline]
pub fn gradient_sum_about_fit(nbs: &[Nb], vol: f64, fi: f64, f: impl Fn(usize) -> f64) -> [f64; 2] {
    let mut fit = PlaneFit::default();
    let (mut gx, mut gy, mut cx, mut cy) = (0.0, 0.0, 0.0, 0.0);
    for n in nbs {
        let fj = f(n.j as usize);
        fit.add(n, fj);
        gx += (fj - fi) * n.f * n.rx;
        gy += (fj - fi) * n.f * n.ry;
        cx += n.f * n.rx;
        cy += n.f * n.ry;
    }
    let off = fit.value().map_or(0.0, |a| fi - a);
    [vol * (gx + off * cx), vol * (gy + off * cy)]
}

/// Normal equations of the W-weighted fit f ≈ a + b·(xⱼ − xᵢ) (rᵢⱼ = −(xⱼ − xᵢ) is used; the
/// sign of b does not matter, only a is wanted).
#[derive(Default)]
struct PlaneFit {
    s0: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
    t0: f64,
    tx: f64,
    ty: f64,
}

impl PlaneFit {
    #[inline]
    fn add(&mut self, n: &Nb, fj: f64) {
        let w = n.w;
        self.s0 += w;
        self.sx += w * n.rx;
        self.sy += w * n.ry;
        self.sxx += w * n.rx * n.rx;
        self.sxy += w * n.rx * n.ry;
        self.syy += w * n.ry * n.ry;
        self.t0 += w * fj;
        self.tx += w * n.rx * fj;
        self.ty += w * n.ry * fj;
    }

    /// a = (t0 − sᵀ M⁻¹ t) / (s0 − sᵀ M⁻¹ s), M the second moments (a Schur complement).
    #[inline]
    fn value(&self) -> Option<f64> {
        let det = self.sxx * self.syy - self.sxy * self.sxy;
        if !(det > FIT_SINGULAR * self.sxx * self.syy) {
            return None;
        }
        let (mx, my) = ((self.syy * self.sx - self.sxy * self.sy) / det, (self.sxx * self.sy - self.sxy * self.sx) / det);
        let den = self.s0 - (self.sx * mx + self.sy * my);
        if !(den > FIT_SINGULAR * self.s0) {
            return None;
        }
        Some((self.t0 - (self.tx * mx + self.ty * my)) / den)
    }
}

/// Relative size below which the fit's normal equations count as singular (a guard against
/// collinear or one-sided neighbour sets, not a tuning constant).
const FIT_SINGULAR: f64 = 1e-6;

/// Γ⁻¹ g.
#[inline]
pub fn apply(m: &[f64; 4], g: [f64; 2]) -> [f64; 2] {
    [m[0] * g[0] + m[1] * g[1], m[2] * g[0] + m[3] * g[1]]
}

/// Divergence of a vector field: plain SPH, eq. (24), Σⱼ V (vⱼ − vᵢ)·∇ᵢWᵢⱼ, or, with `m` given,
/// the trace of the renormalised gradient tr(Γ⁻¹ G), Gₐᵦ = Σⱼ V (vᵦⱼ − vᵦᵢ) ∂ₐWᵢⱼ, exact for
/// linear fields.
#[inline]
pub fn divergence(nbs: &[Nb], vol: f64, ui: f64, vi: f64, u: &[f64], v: &[f64], m: Option<&[f64; 4]>) -> f64 {
    let (mut gxx, mut gxy, mut gyx, mut gyy) = (0.0, 0.0, 0.0, 0.0);
    for n in nbs {
        let j = n.j as usize;
        let (du, dv) = (u[j] - ui, v[j] - vi);
        let (wx, wy) = (n.f * n.rx, n.f * n.ry);
        gxx += wx * du; // ∂x u
        gxy += wx * dv; // ∂x v
        gyx += wy * du; // ∂y u
        gyy += wy * dv; // ∂y v
    }
    match m {
        None => vol * (gxx + gyy),
        // tr(Γ⁻¹ G) with G rows a = derivative direction, columns b = component
        Some(m) => vol * (m[0] * gxx + m[1] * gyx + m[2] * gxy + m[3] * gyy),
    }
}

/// Brookshaw Laplacian coefficient, eq. (25): ∇²pᵢ = Σⱼ cᵢⱼ (pⱼ − pᵢ), cᵢⱼ = −2 V F(rᵢⱼ) > 0.
#[inline]
pub fn brookshaw_coefficient(n: &Nb, vol: f64) -> f64 {
    -2.0 * vol * n.f
}

/// Brookshaw Laplacian of a field, eq. (25).
#[inline]
pub fn laplacian(nbs: &[Nb], vol: f64, fi: f64, f: impl Fn(usize) -> f64) -> f64 {
    nbs.iter().map(|n| brookshaw_coefficient(n, vol) * (f(n.j as usize) - fi)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::Wendland;

    /// Neighbour records of particle i at the origin for neighbours at `at` (rᵢⱼ = xᵢ − xⱼ).
    fn around(k: &Wendland, at: &[(f64, f64)]) -> Vec<Nb> {
        at.iter()
            .enumerate()
            .map(|(j, &(x, y))| {
                let r = x.hypot(y);
                Nb { j: j as u32, f: k.f(r), rx: -x, ry: -y, w: k.w(r) }
            })
            .collect()
    }

    /// The Γ⁻¹-corrected gradient of a linear field plus what `unresolved` says it misses is the
    /// field's gradient, in a full neighbourhood (nothing missed), a filament (one direction
    /// missed in part) and for a lone particle (all of it missed).
    #[test]
    fn the_corrected_gradient_and_its_unresolved_part_add_up_to_the_gradient() {
        let (dx, vol) = (1.0, 3f64.sqrt() / 2.0);
        let k = Wendland::new(1.5 * dx);
        let hex: Vec<(f64, f64)> = (-4..=4)
            .flat_map(|r| (-4..=4).map(move |c| ((c as f64 + 0.5 * (r & 1) as f64) * dx, r as f64 * vol)))
            .filter(|&(x, y)| (x != 0.0 || y != 0.0) && x.hypot(y) < 2.0 * k.h)
            .collect();
        let row: Vec<(f64, f64)> = (-3..=3).filter(|&c| c != 0).map(|c| (c as f64 * dx, 0.0)).collect();
        let grad = [2.0, -3.0];
        let f = |x: f64, y: f64| grad[0] * x + grad[1] * y;
        for (name, at) in [("full", hex), ("filament", row), ("lone", vec![])] {
            let nbs = around(&k, &at);
            let c = correction(&nbs, vol);
            let g = apply(&c.inverse, gradient_sum(&nbs, vol, 0.0, |j| f(at[j].0, at[j].1)));
            let miss = apply(&c.unresolved, grad);
            let err = (g[0] + miss[0] - grad[0]).hypot(g[1] + miss[1] - grad[1]);
            assert!(err < 1e-12, "{name}: corrected {g:?} + unresolved {miss:?} is not {grad:?}");
            match name {
                "full" => assert_eq!(c.unresolved, [0.0; 4], "a full neighbourhood resolves everything"),
                "filament" => assert!(miss[1].abs() > 1.0 && miss[0].abs() < 1e-12, "across a filament: {miss:?}"),
                _ => assert_eq!(miss, grad, "a lone particle resolves nothing"),
            }
        }
    }
}

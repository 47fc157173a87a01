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

/// Chen's correction matrix Γᵢ = Σⱼ V ∇ᵢWᵢⱼ ⊗ (xⱼ − xᵢ), eq. (29), returned inverted as
/// [a, b, c, d] (row-major). Where Γ is near-singular (det < `MIN_DET`: a particle with too few
/// neighbours to fit a linear field) the identity is returned, i.e. no correction.
#[inline]
pub fn correction_inverse(nbs: &[Nb], vol: f64) -> [f64; 4] {
    let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
    for n in nbs {
        xx -= n.f * n.rx * n.rx;
        xy -= n.f * n.rx * n.ry;
        yy -= n.f * n.ry * n.ry;
    }
    let (xx, xy, yy) = (vol * xx, vol * xy, vol * yy);
    let det = xx * yy - xy * xy;
    if det < MIN_DET {
        return [1.0, 0.0, 0.0, 1.0];
    }
    [yy / det, -xy / det, -xy / det, xx / det]
}

/// det Γ below which the correction is not applied (Γ = I in a full neighbourhood).
pub const MIN_DET: f64 = 0.1;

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

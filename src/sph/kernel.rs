//! Wendland C2 kernel in 2D, eq. (8): W(R, h) = λ/h² (1 − R/2)^α (α R/2 + 1), α = 4,
//! λ = 7/(4π), R = r/h, support 2h.

use std::f64::consts::PI;

/// λ of eq. (8).
pub const LAMBDA: f64 = 7.0 / (4.0 * PI);

/// Wendland C2 with a fixed smoothing length h.
#[derive(Clone, Copy, Debug)]
pub struct Wendland {
    pub h: f64,
    /// Support radius 2h.
    pub support: f64,
    w0: f64,
    f0: f64,
}

impl Wendland {
    pub fn new(h: f64) -> Wendland {
        Wendland { h, support: 2.0 * h, w0: LAMBDA / (h * h), f0: -5.0 * LAMBDA / (h * h * h * h) }
    }

    /// W(r), eq. (8).
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let a = 1.0 - 0.5 * q;
        self.w0 * a * a * a * a * (2.0 * q + 1.0)
    }

    /// F(r) = (dW/dr)/r = −5λ (1 − R/2)³ / h⁴, so that ∇ᵢWᵢⱼ = F(rᵢⱼ) (xᵢ − xⱼ), eq. (14).
    #[inline]
    pub fn f(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let a = 1.0 - 0.5 * q;
        self.f0 * a * a * a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_integrates_to_one_and_f_is_its_derivative() {
        let k = Wendland::new(0.01);
        let n = 20000;
        let dr = k.support / n as f64;
        let integral: f64 = (0..n).map(|i| (i as f64 + 0.5) * dr).map(|r| k.w(r) * 2.0 * PI * r * dr).sum();
        assert!((integral - 1.0).abs() < 1e-6, "{integral}");
        for r in [0.001, 0.005, 0.013, 0.019] {
            let e = 1e-7;
            let dw = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            assert!((dw / r - k.f(r)).abs() < 1e-5 * k.f(r).abs(), "{r}");
        }
    }
}

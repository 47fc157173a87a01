//! The contact corner at the cavity nose, taken out of the kernel sums analytically.
//!
//! Where the free surface meets the top wall at the nose's stagnation point, inviscid flow makes
//! a 120° liquid wedge (Benjamin 1968's face leaves the wall at 60°): the local potential goes
//! as r^{3/2}, |u|² ∝ r, and the split pressure p̃ = p − ρ g·x is a cone,
//! p̃ ≈ p̃₀ − k r with k = ρ g·t (t the face direction), apex on the wall. Kernel sums round the
//! apex off, which held the nose back by about one particle row of head at every resolution
//! (docs/validation.md, "The stagnation corner as a singularity"). As singular-function
//! methods do in finite elements, the cone S = −k r χ(r/R), χ(q) = (1 − q)³(1 + 3q), is
//! handled exactly and the discrete operators see only the smooth rest p̂ = p̃ − S:
//! the PPE becomes L(p̂) = (ρ/Δt) D(v*) − D(∇S), the corrector G(p̂) + ∇S.
//!
//! The apex is also where Benjamin's nose is picked out of its family of steady cavity flows:
//! it is the member whose contact is a stagnation point, and the particles do not pick it by
//! themselves. The surface particles round the apex carry the stagnation's Bernoulli pressure
//! (`ContactCone::stagnation_pressure`, with the nose's speed from `NoseSpeed`).

/// Reach R of the cone, in tube heights d. Fr moves by less than 0.004 for R from 0.25 to
/// 0.5 d at 20 particles across d (docs/validation.md).
pub const CONE_REACH: f64 = 0.4;

/// Reach of the stagnation condition round the contact, in particle spacings: the surface
/// particles that close (a particle-scale condition, like the kernel's reach) carry the pressure
/// of a stagnation point at the contact. From 2 to 4 dx, Fr moves by 0.0014 at 20 and 0.0003 at
/// 40 particles across d, within the runs' scatter (docs/validation.md).
pub const STAGNATION_REACH_DX: f64 = 3.0;

/// Time over which the contact's advance is averaged for the nose's speed, in √(d/g): long
/// against a particle's passage of the contact, short against the nose's passage of the tube.
pub const NOSE_SPEED_TIME: f64 = 0.7;

/// The cone at one instant: apex (xc, yc) on the top wall, slope k [Pa/m], reach r0 [m].
#[derive(Clone, Copy, Debug)]
pub struct ContactCone {
    pub xc: f64,
    pub yc: f64,
    pub k: f64,
    pub r0: f64,
}

impl ContactCone {
    /// Finds the contact point of the cavity nose (last seen at x = `nose`) with the top wall
    /// y = d of a tube of length l: the tip is the most upstream free-surface particle within
    /// 1.5 dy of the wall and within d of the nose, and the contact is its surface line (dy/2
    /// beyond it) carried up the 60° face to the wall. None while the nose is less than a tube
    /// height inside the tube (the cavity is still entering: no corner yet), or where gravity
    /// has no component across the tube (a vertical tube: the cavity need not ride the top
    /// wall there).
    #[allow(clippy::too_many_arguments)]
    pub fn find(
        x: &[f64],
        y: &[f64],
        free_surface: &[u8],
        nose: f64,
        d: f64,
        l: f64,
        dy: f64,
        gravity: [f64; 2],
        rho: f64,
    ) -> Option<ContactCone> {
        let g = gravity[0].hypot(gravity[1]);
        if !(gravity[1] < -1e-6 * g) || !(nose < l - d) {
            return None;
        }
        let mut tip: Option<usize> = None;
        for i in 0..free_surface.len() {
            if free_surface[i] != 0 && y[i] > d - 1.5 * dy && x[i] < l - d && (x[i] - nose).abs() < d && tip.is_none_or(|t| x[i] < x[t]) {
                tip = Some(i);
            }
        }
        let t = tip?;
        let (s3, s34) = (3f64.sqrt(), 0.75f64.sqrt());
        let xc = x[t] + 0.5 * dy * s34 - (d - y[t] - 0.25 * dy) / s3;
        // the face runs from the contact at 60° below the wall toward the cavity
        let face = [0.5, -s34];
        let k = rho * (gravity[0] * face[0] + gravity[1] * face[1]);
        (k > 0.0).then_some(ContactCone { xc, yc: d, k, r0: CONE_REACH * d })
    }

    /// S and its exact gradient at (x, y).
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        let (rx, ry) = (x - self.xc, y - self.yc);
        let r = rx.hypot(ry);
        let q = r / self.r0;
        if q >= 1.0 || r == 0.0 {
            return (0.0, [0.0, 0.0]);
        }
        let chi = (1.0 - q).powi(3) * (1.0 + 3.0 * q);
        let dchi = -12.0 * q * (1.0 - q).powi(2) / self.r0;
        let ds = -self.k * (chi + r * dchi);
        (-self.k * r * chi, [ds * rx / r, ds * ry / r])
    }

    /// Benjamin's contact is a stagnation point of the steady flow in the nose's frame, so
    /// Bernoulli from it gives the pressure round it: p = ρ (g·(x − x_c) − |u − u_nose|²/2),
    /// with (u_rel, v) the velocity relative to the nose. Without it the particles pick another
    /// member of the family of steady cavity flows: one whose liquid passes the contact with
    /// kinetic energy β g d and whose nose runs at Fr = ½ + β (docs/validation.md).
    #[inline]
    pub fn stagnation_pressure(&self, x: f64, y: f64, u_rel: f64, v: f64, gravity: [f64; 2], rho: f64) -> f64 {
        rho * (gravity[0] * (x - self.xc) + gravity[1] * (y - self.yc) - 0.5 * (u_rel * u_rel + v * v))
    }

    /// Whether (x, y) lies within `reach` of the apex.
    #[inline]
    pub fn within(&self, x: f64, y: f64, reach: f64) -> bool {
        (x - self.xc).powi(2) + (y - self.yc).powi(2) <= reach * reach
    }
}

/// The contact's speed of advance toward the closed end (−dx_c/dt), averaged over a time τ.
/// The apex moves in jumps of a particle spacing as the tip particle changes, so a single
/// step's speed is noise: no speed is given until τ has passed since the first contact, and
/// that first value is the mean advance over it; after that each step's speed enters a running
/// mean with weight Δt/τ.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NoseSpeed {
    first: Option<(f64, f64)>,
    last: Option<(f64, f64)>,
    mean: Option<f64>,
}

impl NoseSpeed {
    /// Takes the contact at xc at time t; returns the mean speed once there is one and the
    /// contact advances (a step retried at the same time leaves it as it was).
    pub fn update(&mut self, xc: f64, t: f64, tau: f64) -> Option<f64> {
        match (self.first, self.last) {
            (Some((x0, t0)), Some((xp, tp))) if t > tp => {
                self.mean = match self.mean {
                    Some(m) => Some(m + ((t - tp) / tau).min(1.0) * ((xp - xc) / (t - tp) - m)),
                    None if t - t0 >= tau => Some((x0 - xc) / (t - t0)),
                    None => None,
                };
                self.last = Some((xc, t));
            }
            (Some(_), _) => {}
            (None, _) => {
                self.first = Some((xc, t));
                self.last = Some((xc, t));
            }
        }
        self.mean.filter(|&m| m > 0.0 && m.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_is_the_derivative_of_the_cone() {
        let c = ContactCone { xc: 0.3, yc: 0.05, k: 8500.0, r0: 0.02 };
        for &(x, y) in &[(0.305, 0.045), (0.29, 0.04), (0.31, 0.049)] {
            let e = 1e-7;
            let (s0, g) = c.at(x, y);
            let gx = (c.at(x + e, y).0 - c.at(x - e, y).0) / (2.0 * e);
            let gy = (c.at(x, y + e).0 - c.at(x, y - e).0) / (2.0 * e);
            assert!((gx - g[0]).abs() < 1e-4 * c.k && (gy - g[1]).abs() < 1e-4 * c.k, "{s0} {g:?} vs {gx} {gy}");
        }
        // the cone's slope at the apex is −k, and it vanishes beyond the reach
        let (s, _) = c.at(0.3 + 1e-6, 0.05);
        assert!((s / 1e-6 + c.k).abs() < 1e-3 * c.k);
        assert_eq!(c.at(0.3 + 0.021, 0.05).0, 0.0);
    }

    #[test]
    fn stagnation_pressure_is_bernoulli_from_the_apex() {
        let c = ContactCone { xc: 0.3, yc: 0.05, k: 8500.0, r0: 0.02 };
        let g = [0.0, -9.81];
        // at the apex, at rest relative to the nose: the cavity's pressure
        assert_eq!(c.stagnation_pressure(0.3, 0.05, 0.0, 0.0, g, 1000.0), 0.0);
        // 1 cm below it at 0.2 m/s: ρ g 0.01 − ρ 0.02
        let p = c.stagnation_pressure(0.3, 0.04, 0.2, 0.0, g, 1000.0);
        assert!((p - (98.1 - 20.0)).abs() < 1e-9, "{p}");
    }

    #[test]
    fn nose_speed_follows_a_steady_advance() {
        let mut s = NoseSpeed::default();
        assert_eq!(s.update(1.0, 0.0, 0.05), None);
        // a jump of a particle spacing in the first step is not a speed
        assert_eq!(s.update(0.99, 0.001, 0.05), None);
        let mut got = None;
        for k in 2..=300 {
            let t = k as f64 * 0.001;
            got = s.update(0.99 - 0.35 * (t - 0.001), t, 0.05);
            // a retried step at the same time changes nothing
            assert_eq!(s.update(0.0, t, 0.05), got);
            if t < 0.05 {
                assert_eq!(got, None, "no speed before τ has passed");
            }
        }
        // the warm-up mean carries the first jump, the running mean forgets it
        let v = got.unwrap();
        assert!((v - 0.35).abs() < 0.05 * 0.35, "{v}");
        // a contact that retreats has no speed of advance
        for k in 301..=600 {
            let t = k as f64 * 0.001;
            got = s.update(0.8857 + 0.5 * (t - 0.3), t, 0.05);
        }
        assert_eq!(got, None);
    }
}

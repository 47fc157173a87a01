//! The walls as a guard on the step's new positions: a particle that crossed a wall segment by
//! less than dx is reflected back (position and normal velocity mirrored) and counted; more
//! than that, a non-finite value or a runaway speed is divergence, named by particle and place.

use super::Stepper;
use crate::isph::stepper::{Fluid, Params};
use crate::scene::Geometry;
use crate::sph::par::grow;
use rayon::prelude::*;

impl Stepper {
    /// Reflects the particles that crossed a wall by less than dx; returns how many, or what
    /// diverged (the lowest such particle's message).
    pub(super) fn keep_off_walls(&mut self, fl: &Fluid, geo: &Geometry, prm: &Params) -> Result<u64, String> {
        let nf = fl.x.len();
        grow(&mut self.flag, nf);
        let bad = {
            let (dx, runaway) = (prm.dx, prm.runaway_speed);
            self.nx[..nf]
                .par_iter_mut()
                .zip(self.ny[..nf].par_iter_mut())
                .zip(self.nu[..nf].par_iter_mut().zip(self.nv[..nf].par_iter_mut()))
                .zip(self.flag[..nf].par_iter_mut())
                .enumerate()
                .with_min_len(256)
                .filter_map(|(i, (((x, y), (u, v)), flag))| {
                    *flag = 0;
                    match reflect_off_walls(geo, (fl.x[i], fl.y[i]), (x, y, u, v), dx) {
                        Ok(reflected) => *flag = reflected as u8,
                        Err(depth) => {
                            return Some((
                                i,
                                format!(
                                    "particle {i} went through a wall: from ({:.5}, {:.5}) to ({:.5}, {:.5}) m, {:.2} dx behind it",
                                    fl.x[i],
                                    fl.y[i],
                                    *x,
                                    *y,
                                    depth / dx
                                ),
                            ))
                        }
                    }
                    let sp = (*u * *u + *v * *v).sqrt();
                    if !(x.is_finite() && y.is_finite()) {
                        return Some((i, format!("position of particle {i} is not finite (was at ({:.5}, {:.5}) m)", fl.x[i], fl.y[i])));
                    }
                    if !sp.is_finite() {
                        return Some((i, format!("velocity of particle {i} at ({:.5}, {:.5}) m is not finite", fl.x[i], fl.y[i])));
                    }
                    if sp > runaway {
                        return Some((
                            i,
                            format!(
                                "speed of particle {i} at ({:.5}, {:.5}) m is {sp:.3e} m/s, above the runaway limit {runaway:.3e} m/s",
                                *x, *y
                            ),
                        ));
                    }
                    None
                })
                .min_by_key(|(i, _)| *i)
        };
        if let Some((_, what)) = bad {
            return Err(what);
        }
        if let Some(i) = (0..nf).find(|&i| !self.ap[i].is_finite()) {
            return Err(format!("pressure of particle {i} at ({:.5}, {:.5}) m is not finite", fl.x[i], fl.y[i]));
        }
        Ok(self.flag[..nf].iter().filter(|&&f| f != 0).count() as u64)
    }
}

/// Reflects the end of a step's path from (x0, y0) (position and normal velocity mirrored) off
/// every wall the path crosses: where it meets the wall's plane within the wall's span, not
/// where it ends, since a particle cutting a corner ends beyond both spans. A reflection can
/// carry the end behind another wall (into a corner), so the walls are passed again until none
/// is crossed. Ok(whether any reflected), or Err(how far behind a wall it ended) beyond dx.
fn reflect_off_walls(
    geo: &Geometry,
    (x0, y0): (f64, f64),
    (x, y, u, v): (&mut f64, &mut f64, &mut f64, &mut f64),
    dx: f64,
) -> Result<bool, f64> {
    let mut any = false;
    for _ in 0..=geo.walls.len() {
        let mut crossed = false;
        for w in &geo.walls {
            let (d0, t0) = w.local(x0, y0);
            let (d1, t1) = w.local(*x, *y);
            if d0 >= 0.0 && d1 < 0.0 {
                let t = t0 + d0 / (d0 - d1) * (t1 - t0);
                if t >= w.lo && t <= w.hi {
                    if -d1 > dx {
                        return Err(-d1);
                    }
                    (*x, *y) = w.mirror(*x, *y);
                    (*u, *v) = w.mirror_velocity(*u, *v);
                    crossed = true;
                }
            }
        }
        if !crossed {
            break;
        }
        any = true;
    }
    Ok(any)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PipeConfig;

    fn ends_at(geo: &Geometry, from: (f64, f64), to: (f64, f64)) -> (f64, f64, bool) {
        let (mut x, mut y, mut u, mut v) = (to.0, to.1, to.0 - from.0, to.1 - from.1);
        let r = reflect_off_walls(geo, from, (&mut x, &mut y, &mut u, &mut v), 0.1).unwrap();
        (x, y, r)
    }

    /// The sweep's two leaks (d = 1, 8 across d): a step cutting the closed end's bottom corner,
    /// and one cutting the corner of a shut gate and the bottom wall's end, both ended outside
    /// the tube; reflected off both walls they end inside it.
    #[test]
    fn a_step_cutting_a_corner_is_reflected_off_both_walls() {
        let shut = PipeConfig { length: 5.0, height: 1.0, valve_opening: 0.0, ..Default::default() };
        let geo = Geometry::pipe(&shut, 0.19, 0.125, 0.108);
        for (from, to) in [((0.0113, 0.0), (-0.004, -0.006)), ((4.9955, 0.0011), (5.0073, -0.0014))] {
            let (x, y, reflected) = ends_at(&geo, from, to);
            assert!(reflected && (0.0..=5.0).contains(&x) && (0.0..=1.0).contains(&y), "{from:?} → {to:?} ended at ({x}, {y})");
        }
        // an open tube: leaving past the bottom wall's end is leaving, not a reflection
        let open = Geometry::pipe(&PipeConfig { length: 5.0, height: 1.0, ..Default::default() }, 0.19, 0.125, 0.108);
        assert_eq!(ends_at(&open, (5.01, 0.01), (5.02, -0.01)), (5.02, -0.01, false));
        // but crossing the bottom wall inside its span and ending beyond it is a reflection
        let (_, y, reflected) = ends_at(&open, (4.99, 0.002), (5.01, -0.002));
        assert!(reflected && y > 0.0);
    }
}

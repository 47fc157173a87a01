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
                    for w in &geo.walls {
                        let (d0, _) = w.local(fl.x[i], fl.y[i]);
                        let (d1, t1) = w.local(*x, *y);
                        if d0 >= 0.0 && d1 < 0.0 && t1 >= w.lo && t1 <= w.hi {
                            if -d1 > dx {
                                return Some((
                                    i,
                                    format!(
                                        "particle {i} went through a wall: from ({:.5}, {:.5}) to ({:.5}, {:.5}) m, {:.2} dx behind it",
                                        fl.x[i],
                                        fl.y[i],
                                        *x,
                                        *y,
                                        -d1 / dx
                                    ),
                                ));
                            }
                            let (mx, my) = w.mirror(*x, *y);
                            let (mu, mv) = w.mirror_velocity(*u, *v);
                            *x = mx;
                            *y = my;
                            *u = mu;
                            *v = mv;
                            *flag = 1;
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

//! Axis-aligned wall segments represented by mirror (ghost) particles, corners by point
//! reflections. A ghost of source k across wall w is seen by fluid particle i only if i is on
//! the fluid side and the straight line from i to the ghost crosses the wall on the segment
//! itself. That rule is symmetric in (i, k) (the crossing point of i→ghost(k) equals that of
//! k→ghost(i)), so the pressure matrix stays symmetric, and it ends a wall cleanly where the
//! segment ends (the outlet lip, the gate edge).
//!
//! Glide reflections (implemented, switched off: `glide` = 0 gives the plain mirror, the
//! default): a plain mirror of a hexagonal lattice puts the ghost row right under the
//! first real row instead of staggered, so the lattice's neighbourhoods at the wall are not
//! centrosymmetric, the Brookshaw Laplacian has a first moment there and the hydrostatic field
//! is not a discrete solution (isph-findings: 5–8% at the wall rows; here it drove a growing
//! spurious circulation in a closed box at rest). Each wall ghost is therefore made twice, the
//! mirror image shifted by ± the lattice's glide along the wall (dx/2 along a horizontal wall,
//! one row dy along a vertical one), each with half a volume: at rest either copy continues the
//! lattice exactly, and the pair keeps the matrix symmetric (the image of (i, ghost₊(k)) under
//! the glide is (k, ghost₋(i))). Corner ghosts (point reflections) continue the ¼/¾ lattice as
//! they are and carry a full volume. Near corners the glide copies overlap the corner ghosts
//! (a site beyond the wall end gets 1½ volumes, its neighbour ½), which is why the default is
//! the plain mirror together with the hydrostatic splitting of the pressure (isph::stepper),
//! which makes the state at rest an exact discrete equilibrium whatever the wall lattice.

use crate::config::PipeConfig;

/// A wall on the plane x = c (axis 0) or y = c (axis 1), spanning [lo, hi] along the other
/// axis, with the fluid on the side where side·(coordinate − c) > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    pub axis: usize,
    pub c: f64,
    pub side: f64,
    pub lo: f64,
    pub hi: f64,
    /// Glide of the ghost layers along the wall: each source has two ghosts, mirrored and
    /// shifted by +glide and −glide, each carrying half a particle volume (see `Geometry`).
    pub glide: f64,
}

/// A corner where walls a (axis 0) and b (axis 1) meet; ghosts by point reflection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    pub a: usize,
    pub b: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    pub walls: Vec<Wall>,
    pub corners: Vec<Corner>,
    /// Particles outside [x0, x1] × [y0, y1] leave the simulation.
    pub keep: [f64; 4],
}

impl Wall {
    #[inline]
    fn coord(&self, x: f64, y: f64) -> (f64, f64) {
        if self.axis == 0 {
            (x, y)
        } else {
            (y, x)
        }
    }

    /// Distance to the wall plane on the fluid side (negative behind it) and the coordinate
    /// along the wall.
    #[inline]
    pub fn local(&self, x: f64, y: f64) -> (f64, f64) {
        let (n, t) = self.coord(x, y);
        (self.side * (n - self.c), t)
    }

    /// Mirror image of a point.
    #[inline]
    pub fn mirror(&self, x: f64, y: f64) -> (f64, f64) {
        if self.axis == 0 {
            (2.0 * self.c - x, y)
        } else {
            (x, 2.0 * self.c - y)
        }
    }

    /// Mirror image of a velocity (normal component reversed: v·n = 0 on the wall).
    #[inline]
    pub fn mirror_velocity(&self, u: f64, v: f64) -> (f64, f64) {
        if self.axis == 0 {
            (-u, v)
        } else {
            (u, -v)
        }
    }
}

/// Ghost kinds: 0..walls.len() a wall, then the corners.
impl Geometry {
    /// The pipe: bottom, top, closed end x = 0 and (when the valve is not fully open) the gate
    /// at x = L over [opening·d, d]. The bottom and top walls end at x = L; beyond it an outlet
    /// region of `outlet_region`·d (at least one kernel support, 2h) in x and in y below the
    /// bottom, after which particles are removed.
    pub fn pipe(c: &PipeConfig, h: f64, dx: f64, dy: f64) -> Geometry {
        let (l, d) = (c.length, c.height);
        let (gx, gy) = (0.0 * dx, 0.0 * dy); // plain mirror (see module doc)
        let mut walls = vec![
            Wall { axis: 1, c: 0.0, side: 1.0, lo: 0.0, hi: l, glide: gx },
            Wall { axis: 1, c: d, side: -1.0, lo: 0.0, hi: l, glide: gx },
            Wall { axis: 0, c: 0.0, side: 1.0, lo: 0.0, hi: d, glide: gy },
        ];
        let mut corners = vec![Corner { a: 2, b: 0 }, Corner { a: 2, b: 1 }];
        let a = c.valve_opening;
        if a < 1.0 {
            walls.push(Wall { axis: 0, c: l, side: -1.0, lo: a * d, hi: d, glide: gy });
            corners.push(Corner { a: 3, b: 1 });
            if a <= 0.0 {
                corners.push(Corner { a: 3, b: 0 });
            }
        }
        let out = (c.outlet_region * d).max(2.0 * h);
        Geometry { walls, corners, keep: [-out, l + out, -out, d + out] }
    }

    /// A box open at the top: bottom y = 0 over [0, w], side walls x = 0 and x = w up to `top`.
    pub fn open_box(w: f64, top: f64, dx: f64, dy: f64) -> Geometry {
        let (gx, gy) = (0.0 * dx, 0.0 * dy); // plain mirror (see module doc)
        let walls = vec![
            Wall { axis: 1, c: 0.0, side: 1.0, lo: 0.0, hi: w, glide: gx },
            Wall { axis: 0, c: 0.0, side: 1.0, lo: 0.0, hi: top, glide: gy },
            Wall { axis: 0, c: w, side: -1.0, lo: 0.0, hi: top, glide: gy },
        ];
        let corners = vec![Corner { a: 1, b: 0 }, Corner { a: 2, b: 0 }];
        let big = 10.0 * (w + top);
        Geometry { walls, corners, keep: [-big, w + big, -big, top + big] }
    }

    /// Ghost kinds: 2w (glide +) and 2w + 1 (glide −) for wall w, then 2·walls + c for corner c.
    pub fn kinds(&self) -> usize {
        2 * self.walls.len() + self.corners.len()
    }

    /// Volume factor of a ghost kind (½ for the two glide copies of a wall ghost).
    #[inline]
    pub fn weight(&self, kind: usize) -> f64 {
        if kind < 2 * self.walls.len() && self.walls[kind / 2].glide != 0.0 {
            0.5
        } else {
            1.0
        }
    }

    /// Append the ghosts of fluid particle `k` at (x, y): (kind, ghost x, ghost y).
    #[inline]
    pub fn ghosts_of(&self, x: f64, y: f64, reach: f64, mut push: impl FnMut(usize, f64, f64)) {
        for (w, wall) in self.walls.iter().enumerate() {
            let (dn, t) = wall.local(x, y);
            if (0.0..reach).contains(&dn) && t >= wall.lo - reach - wall.glide && t <= wall.hi + reach + wall.glide {
                let (gx, gy) = wall.mirror(x, y);
                let copies: &[(f64, usize)] = if wall.glide == 0.0 { &[(0.0, 2 * w)] } else { &[(1.0, 2 * w), (-1.0, 2 * w + 1)] };
                for &(sgn, kind) in copies {
                    let s = sgn * wall.glide;
                    if wall.axis == 0 {
                        push(kind, gx, gy + s);
                    } else {
                        push(kind, gx + s, gy);
                    }
                }
            }
        }
        let nk = 2 * self.walls.len();
        for (ci, c) in self.corners.iter().enumerate() {
            let (wa, wb) = (&self.walls[c.a], &self.walls[c.b]);
            let (da, _) = wa.local(x, y);
            let (db, _) = wb.local(x, y);
            if (0.0..reach).contains(&da) && (0.0..reach).contains(&db) {
                push(nk + ci, 2.0 * wa.c - x, 2.0 * wb.c - y);
            }
        }
    }

    /// May fluid particle i at (xi, yi) see the ghost of kind `kind` of the source at (xk, yk)?
    #[inline]
    pub fn sees(&self, kind: usize, xi: f64, yi: f64, xk: f64, yk: f64) -> bool {
        let nk = 2 * self.walls.len();
        if kind < nk {
            let w = &self.walls[kind / 2];
            let (di, ti) = w.local(xi, yi);
            if di < 0.0 {
                return false;
            }
            let g = if kind.is_multiple_of(2) { w.glide } else { -w.glide };
            let (dk, tk) = w.local(xk, yk);
            let s = di + dk;
            // crossing of the segment i → ghost(k), moved back by half the glide: the same
            // number for (i, ghost₊(k)) and (k, ghost₋(i))
            let t = if s > 0.0 { ti + (tk + g - ti) * di / s } else { 0.5 * (ti + tk + g) } - 0.5 * g;
            t >= w.lo && t <= w.hi
        } else {
            let c = &self.corners[kind - nk];
            self.walls[c.a].local(xi, yi).0 >= 0.0 && self.walls[c.b].local(xi, yi).0 >= 0.0
        }
    }

    /// Mirror a velocity for a ghost kind.
    #[inline]
    pub fn mirror_velocity(&self, kind: usize, u: f64, v: f64) -> (f64, f64) {
        if kind < 2 * self.walls.len() {
            self.walls[kind / 2].mirror_velocity(u, v)
        } else {
            (-u, -v)
        }
    }

    /// Is (x, y) inside the region kept in the simulation? Not behind a wall either: the steps
    /// are reflected off the walls they cross, so a particle there came round a wall's end
    /// (under the outlet's lip, over a tank's side) and has left the scene.
    #[inline]
    pub fn keeps(&self, x: f64, y: f64) -> bool {
        x >= self.keep[0]
            && x <= self.keep[1]
            && y >= self.keep[2]
            && y <= self.keep[3]
            && !self.walls.iter().any(|w| {
                let (d, t) = w.local(x, y);
                d < 0.0 && t >= w.lo && t <= w.hi
            })
    }
}

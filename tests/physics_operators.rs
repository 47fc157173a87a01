//! Test 1 of issue 2: kernel and operators on the hexagonal lattice.

use pipe_isph::isph::stepper::Stepper;
use pipe_isph::scene::{hex_fill, Geometry};
use pipe_isph::sph::kernel::Wendland;
use pipe_isph::sph::operators as op;

#[test]
fn kernel_sum_gradient_and_laplacian_on_the_lattice() {
    let lat = hex_fill(0.0, 1.0, 0.0, 1.0, 1.0 / 30.0);
    let k = Wendland::new(1.5 * lat.dx);
    let geo = Geometry::open_box(1.0, 1.0, lat.dx, lat.dy);
    let mut st = Stepper::default();
    let cells = st.neighbours_only(&lat.x, &lat.y, &geo, &k).clone();
    let (ax, ay) = st.all_positions();
    let vol = lat.volume;
    let (mut worst_sum, mut worst_grad, mut worst_lap, mut worst_lap_wall, mut worst_grad_wall) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for i in 0..lat.x.len() {
        let (x, y) = (lat.x[i], lat.y[i]);
        let nbs = cells.of(i);
        let interior = x > 3.0 * k.h && x < 1.0 - 3.0 * k.h && y > 3.0 * k.h && y < 0.8;
        let near_wall = y < 0.8 && !interior;
        // ∫W ≈ Σ V W (with the particle itself)
        let s: f64 = vol * (k.w(0.0) + nbs.iter().map(|n| n.w).sum::<f64>());
        // corrected gradient of f = 2x − 3y + 1 with wall ghosts carrying the same linear field
        let f = |j: usize| 2.0 * ax[j] - 3.0 * ay[j] + 1.0;
        let (m, _) = op::correction_inverse(nbs, vol);
        let g = op::apply(&m, op::gradient_sum(nbs, vol, f(i), f));
        let ge = ((g[0] - 2.0).powi(2) + (g[1] + 3.0).powi(2)).sqrt();
        let q = |j: usize| ax[j] * ax[j] + ay[j] * ay[j];
        let lap = op::laplacian(nbs, vol, q(i), q);
        if interior {
            worst_sum = worst_sum.max((s - 1.0).abs());
            worst_grad = worst_grad.max(ge);
            worst_lap = worst_lap.max((lap - 4.0).abs() / 4.0);
        }
        if near_wall {
            worst_grad_wall = worst_grad_wall.max(ge);
            worst_lap_wall = worst_lap_wall.max((lap - 4.0).abs() / 4.0);
        }
    }
    println!("interior: |ΣVW − 1| {worst_sum:.2e}, gradient error {worst_grad:.2e}, Laplacian error {worst_lap:.2e}; walls: gradient {worst_grad_wall:.2e}, Laplacian {worst_lap_wall:.2e}");
    assert!(worst_sum < 0.02, "kernel sum off by {worst_sum}");
    assert!(worst_grad < 1e-10, "corrected gradient of a linear field off by {worst_grad}");
    assert!(worst_grad_wall < 1e-10, "corrected gradient next to walls off by {worst_grad_wall}");
    assert!(worst_lap < 0.02, "Brookshaw Laplacian of x²+y² off by {worst_lap}");
}

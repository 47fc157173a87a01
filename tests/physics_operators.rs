//! Test 1 of issue 2: kernel and operators on the hexagonal lattice.

use pipe_isph::isph::stepper::Stepper;
use pipe_isph::scene::{hex_fill, Geometry};
use pipe_isph::sph::kernel::Wendland;
use pipe_isph::sph::neighbours::CellList;
use pipe_isph::sph::operators as op;

/// The unit box filled with the lattice at 30 across, open at the top, h = 1.5 dx: the lattice,
/// the kernel, the neighbour lists, and the positions of particles then wall ghosts.
fn unit_box() -> (pipe_isph::scene::Lattice, Wendland, CellList, Vec<f64>, Vec<f64>) {
    let lat = hex_fill(0.0, 1.0, 0.0, 1.0, 1.0 / 30.0);
    let k = Wendland::new(1.5 * lat.dx);
    let geo = Geometry::open_box(1.0, 1.0, lat.dx, lat.dy);
    let mut st = Stepper::default();
    let cells = st.neighbours_only(&lat.x, &lat.y, &geo, &k).clone();
    let (ax, ay) = st.all_positions();
    (lat, k, cells, ax.to_vec(), ay.to_vec())
}

#[test]
fn kernel_sum_gradient_and_laplacian_on_the_lattice() {
    let (lat, k, cells, ax, ay) = unit_box();
    let (ax, ay, vol) = (&ax[..], &ay[..], lat.volume);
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
        let m = op::correction(nbs, vol).inverse;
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

/// The corrector's gradient at an unknown particle is taken about the neighbours' least-squares
/// plane (docs/method.md step 9): exact for a linear field, as the own-value form is, also where
/// the kernel is cut by the free surface; and a spike at the particle itself moves the own-value
/// gradient there (by −pᵢ Γ⁻¹ ∇C, the push that made a smaller step less stable) but not this one.
#[test]
fn gradient_about_the_neighbours_fit_is_exact_and_blind_to_a_spike() {
    let (lat, k, cells, ax, ay) = unit_box();
    let (ax, ay, vol) = (&ax[..], &ay[..], lat.volume);
    let f = |j: usize| 2.0 * ax[j] - 3.0 * ay[j] + 1.0;
    let (mut worst_exact, mut largest_own_push, mut worst_fit_push, mut below_surface) = (0.0f64, 0.0f64, 0.0f64, 0);
    for i in 0..lat.x.len() {
        // the rows within one kernel support of the free top surface, away from the side walls
        let (x, y) = (lat.x[i], lat.y[i]);
        if !(y > 1.0 - 2.0 * k.h && y < 1.0 - lat.dy && x > 3.0 * k.h && x < 1.0 - 3.0 * k.h) {
            continue;
        }
        below_surface += 1;
        let nbs = cells.of(i);
        let m = op::correction(nbs, vol).inverse;
        let about =
            |fi: f64, f: &dyn Fn(usize) -> f64| op::apply(&m, op::gradient_sum(nbs, vol, op::neighbour_fit(nbs, f).unwrap_or(fi), f));
        let g = about(f(i), &f);
        worst_exact = worst_exact.max(((g[0] - 2.0).powi(2) + (g[1] + 3.0).powi(2)).sqrt());
        // a spike of 1 at i on top of the linear field
        let spiked = |j: usize| f(j) + if j == i { 1.0 } else { 0.0 };
        let own = op::apply(&m, op::gradient_sum(nbs, vol, spiked(i), spiked));
        let own_plain = op::apply(&m, op::gradient_sum(nbs, vol, f(i), f));
        largest_own_push = largest_own_push.max((own[0] - own_plain[0]).hypot(own[1] - own_plain[1]));
        let fit = about(spiked(i), &spiked);
        worst_fit_push = worst_fit_push.max((fit[0] - g[0]).hypot(fit[1] - g[1]));
    }
    println!("{below_surface} particles under the surface: gradient error {worst_exact:.2e}; a unit spike moves the own-value gradient by up to {largest_own_push:.3e} /m (1/dx = {:.1} /m), the fit's by ≤ {worst_fit_push:.2e}", 1.0 / lat.dx);
    assert!(below_surface > 20);
    assert!(worst_exact < 1e-9, "gradient about the fit of a linear field off by {worst_exact}");
    assert!(largest_own_push > 0.1 / lat.dx, "the own-value form should feel the spike where the kernel is cut: {largest_own_push}");
    assert!(worst_fit_push < 1e-9, "the fit's gradient moved by {worst_fit_push} for a spike at the particle itself");
}

"""Benjamin's (1968) cavity nose computed exactly: steady, inviscid, no surface tension, in the
nose's frame. An independent reference for the nose's shape and for the flow along the top
wall. Needs numpy (the test venv has it). Usage, from the repository:

    .venv/bin/python docs/experiments/benjamin_nose.py [order=40]

Units c = 1 (the nose speed), d = 1; Q = c d. The strip 0 < psi < Q of the complex potential
f = phi + i psi maps to the upper half t-plane by t = exp(pi f / Q) (bottom wall t > 0, top
wall -1 < t < 0, free surface t < -1, apex t = -1, upstream t = 0, downstream t = oo), and that
to the upper half unit disc by w = -1 - 2/t, w = -(sigma + 1/sigma)/2: the walls are the real
diameter, the free surface the semicircle sigma = exp(i gamma), upstream sigma = 0, the apex
sigma = -1. The complex velocity is

    zeta = u - i v = (1 + sigma)^(2/3) exp(sum_{n=1..N} a_n sigma^n),

real on the walls, 1 upstream, and with the 120-degree stagnation corner (zeta ~ f^(1/3)) at the
apex. N + 1 unknowns (a_n and F = c/sqrt(g d)) are found by Newton's method from Bernoulli on
the free surface at N + 1 points, |zeta|^2/2 + (y - 1)/F^2 = 0, y from integrating
dz = df/zeta from the apex (0, 1). F is not imposed: it comes out 1/2 as the order grows.
The face is converged to 1e-3 d up to 1.2 d behind the apex (order 30 against 90); further
downstream the series converges slowly (the layer's approach to uniform flow is a fractional
power of 1 - sigma at sigma = 1): at order 60 the layer is 0.507 d at 3 d, where it is 0.5 d.
"""
import sys

import numpy as np


def zeta(sig, a):
    n = np.arange(1, len(a) + 1)
    return (1 + sig) ** (2 / 3) * np.exp((a[None, :] * sig[:, None] ** n[None, :]).sum(1))


def free_surface(a, m=4000):
    """gamma, z and zeta along the free surface from the apex (gamma = pi) downstream."""
    s = np.linspace(0.0, np.pi ** (1 / 3) * (1 - 1e-6), m)  # gamma = pi - s^3: smooth at the apex
    g = np.pi - s**3
    zt = zeta(np.exp(1j * g), a)
    dzds = (1 / np.pi) / np.tan(g / 2) / zt * 3 * s**2  # dz/dgamma = (dphi/dgamma)/zeta
    z = 1j + np.concatenate([[0j], np.cumsum(0.5 * (dzds[1:] + dzds[:-1]) * np.diff(s))])
    return g, z, zt


def bernoulli(u, n, gk):
    a, f = u[:n], u[n]
    g, z, zt = free_surface(a)
    y = np.interp(gk, g[::-1], z.imag[::-1])
    q = np.interp(gk, g[::-1], np.abs(zt)[::-1])
    return 0.5 * q**2 + (y - 1) / f**2


def solve(n=40):
    """The coefficients a_1..a_n and F."""
    gk = np.pi * (np.arange(n + 1) + 0.5) / (n + 1)
    u = np.zeros(n + 1)
    u[0], u[n] = np.log(2) / 3, 0.5  # zeta(1) = 2 downstream, F = 1/2: a start, not imposed
    for _ in range(40):
        r = bernoulli(u, n, gk)
        jac = np.empty((n + 1, n + 1))
        for j in range(n + 1):
            du = u.copy()
            du[j] += 1e-7
            jac[:, j] = (bernoulli(du, n, gk) - r) / 1e-7
        step = np.linalg.lstsq(jac, -r, rcond=None)[0]
        u += step
        if np.abs(step).max() < 1e-11:
            break
    return u[:n], u[n], np.abs(bernoulli(u, n, gk)).max()


def top_wall(a, f):
    """Distance r upstream of the apex and K = |u|^2/(2 g d) along the top wall (ascending r)."""
    sg = -1 + np.linspace(0, 1, 20001)[1:-1] ** 1.5  # dense at the apex
    w = -(sg + 1 / sg) / 2
    phi = np.log(2 / (w + 1)) / np.pi  # t = -2/(w + 1) in (-1, 0): phi = log(-t)/pi <= 0
    u = zeta(sg.astype(complex), a).real
    o = np.argsort(-phi)  # from the apex (phi = 0) upstream
    ph, us = phi[o], u[o]
    r = np.concatenate([[0.0], np.cumsum(0.5 * (1 / us[1:] + 1 / us[:-1]) * -np.diff(ph))])
    return r, 0.5 * f**2 * us**2


def main():
    opt = dict(a.split("=") for a in sys.argv[1:])
    order = int(opt.get("order", 40))
    for n in sorted({order // 2, 3 * order // 4, order}):
        a, f, res = solve(n)
        print(f"series order {n:3d}: F = {f:.5f} (Bernoulli residual {res:.1e})")
    g, z, zt = free_surface(a)
    print("the face: y/d, x/d behind the apex, angle below the wall [deg]")
    for yy in [0.99, 0.98, 0.95, 0.9, 0.85, 0.8, 0.7, 0.6]:
        k = np.argmin(np.abs(z.imag - yy))
        print(f"  {yy:.2f}  {z.real[k]:.4f}  {np.degrees(np.arctan2(zt[k].imag, zt[k].real)):5.1f}")
    r, kin = top_wall(a, f)
    print("the top wall: r/d upstream of the apex, K = |u|^2/(2 g d), the corner's (sqrt3/2) r/d")
    for rr in [0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0]:
        print(f"  {rr:.3f}  {np.interp(rr, r, kin):.4f}  {np.sqrt(3) / 2 * rr:.4f}")


if __name__ == "__main__":
    main()

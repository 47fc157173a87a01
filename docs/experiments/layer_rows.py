"""The layer behind the cavity nose, row by row, in the nose's frame, from the pipe example's
output (pipe.csv and vtk/). Needs numpy (the test venv has it). Usage, from the repository:

    cargo run --release --example pipe -- out=/tmp/def
    .venv/bin/python docs/experiments/layer_rows.py /tmp/def [a0=1.5 a1=3.0 d=0.05]

For every VTK frame from t = 0.9 s, the particles a0..a1 d behind the nose are binned by height
(bins of 0.05 d); each bin prints y/d : U/sqrt(g d) / B, with U = u + c the speed along the tube
in the nose's frame (c the nose's speed, a least-squares slope of x_f over t 0.8-2.3 s) and B
the Bernoulli head (p/rho + |u - u_nose|^2/2 + g y)/(g d). A layer without shear has one U in
every bin; one without losses has the B of the liquid ahead (1 + beta).
"""
import glob
import sys

import numpy as np

from nose_head import G, RHO, read_vtk

out = sys.argv[1]
opt = dict(a.split("=") for a in sys.argv[2:])
a0, a1, d = float(opt.get("a0", 1.5)), float(opt.get("a1", 3.0)), float(opt.get("d", 0.05))
csv = np.genfromtxt(out + "/pipe.csv", delimiter=",", names=True)
tc, xf = csv["time"], csv["front_position"]
fit = (tc > 0.8) & (tc < 2.3)
c = -np.polyfit(tc[fit], xf[fit], 1)[0]
print(f"c/sqrt(gd) {c / np.sqrt(G * d):.4f}")

for path in sorted(glob.glob(out + "/vtk/*.vtk")):
    t, x, y, p, fs, u, v = read_vtk(path)
    if t < 0.9 or t > 2.5:
        continue
    xn = np.interp(t, tc, xf)
    m = (x > xn + a0 * d) & (x < xn + a1 * d)
    U = u[m] + c
    B = (p[m] / RHO + 0.5 * (U**2 + v[m] ** 2) + G * y[m]) / (G * d)
    edges = np.linspace(0, 0.6 * d, 13)
    cells = []
    for k in range(12):
        s = (y[m] >= edges[k]) & (y[m] < edges[k + 1])
        if s.any():
            cells.append(f"{edges[k] / d:.2f}:{U[s].mean() / np.sqrt(G * d):.3f}/{B[s].mean():.3f}")
    print(f"t {t:.2f} n {m.sum()} ", " ".join(cells))

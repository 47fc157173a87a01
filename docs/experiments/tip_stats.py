"""Statistics of the cavity nose's tip particle, from the TIP, DIV and KS lines that
cone-terms.patch prints (TIPFORCE=1, and KFLOW=0 KPRINT=1 for KS), over the stretch where the
nose runs from 0.8 L to 0.3 L. Needs numpy. Usage (from the repository, the patch applied):

    TIPFORCE=1 KFLOW=0 KPRINT=1 cargo bench --bench step -- run 14 10 0 corr shift 0.2 1 2> run.err
    python3 docs/experiments/tip_stats.py run.err [d=0.05 ppd=14 L=10]

"corner energy" is |u - u_nose|^2 / (2 g.t r) at the tip particle, r its distance from the
cone's apex: 1 in Benjamin's 120-degree stagnation corner, where the flow relative to the nose
has |u|^2 = 2 (k/rho) r. "k_s / k" is the flow's own corner strength rho r grad u : grad u^T
(1 to 3 dx from the apex) over the cone's imposed k = rho g.t.
"""
import sys

import numpy as np


def lines(path, tag):
    rows = [l.split()[1:] for l in open(path) if l.startswith(tag + " ")]
    return np.array([[float(v) for v in r if v != "kd"] for r in rows]) if rows else None


def main():
    path = sys.argv[1]
    opts = dict(a.split("=") for a in sys.argv[2:])
    d, ppd, ratio = float(opts.get("d", 0.05)), float(opts.get("ppd", 14)), float(opts.get("L", 10))
    dx, length, g_t = d / ppd, ratio * d, 9.81 * 0.75**0.5
    tip = lines(path, "TIP")
    dt, x, y, xc, nose, u, v = tip[:, :7].T
    t = np.cumsum(dt)
    w = (nose < 0.8 * length) & (nose > 0.3 * length)
    c = -np.polyfit(t[w], nose[w], 1)[0]
    jump = np.abs(x[1:] - (x[:-1] + u[:-1] * dt[:-1])) > 0.1 * dx
    handovers = (jump & w[1:]).sum()
    r = np.hypot(x - xc, y - d)
    energy = ((u + c) ** 2 + v**2) / (2 * g_t * r)
    print(f"nose speed {c:.4f} m/s (Fr {c / (9.81 * d) ** 0.5:.4f}); steps {w.sum()}, tip handovers {handovers}, "
          f"{w.sum() / max(handovers, 1):.1f} steps each")
    print(f"tip: depth {np.mean(d - y[w]) / dx:.3f} dx, {np.mean(r[w]) / dx:.3f} dx from the apex, "
          f"u {np.mean(u[w]):.4f} v {np.mean(v[w]):.4f} m/s, corner energy {np.mean(energy[w]):.3f}")
    div = lines(path, "DIV")
    if div is not None and len(div) == len(tip):
        print(f"|div v*| at the unknowns within 3 dx of the apex: mean {np.mean(div[w, 2]):.3f} 1/s, "
              f"mean dt {np.mean(div[w, 0]):.3e} s")
        if div.shape[1] >= 6:
            print(f"|div v*| in the liquid upstream of the nose (0.2-0.8 d deep): {np.mean(div[w, 4]):.2e} 1/s; "
                  f"under the layer's surface 2-4 d behind the nose: {np.mean(div[w, 5]):.3f} 1/s")
    ks = lines(path, "KS")
    if ks is not None and len(ks) == len(tip):
        print(f"k_s / k = {np.mean(ks[w, 0]) / ks[0, 2]:.3f} (mean over the stretch)")


if __name__ == "__main__":
    main()

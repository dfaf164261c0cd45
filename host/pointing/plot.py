"""Residuals of a pointing model over the sky: where the model still misses, and by how much."""

from __future__ import annotations

import math

import erfa

from host.pointing.model import PointingModel


def plot_residuals(model: PointingModel, points, path: str) -> str:
    """A polar sky map (azimuth round, zenith distance out) with each point's residual as an
    arrow (exaggerated, scale shown), plus the residuals against hour angle and declination."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f = model.fit_result
    rej = set(f.rejected) if f else set()
    az, zd, r1, r2, ha, dec, bad = [], [], [], [], [], [], []
    for i, p in enumerate(points):
        a, e = erfa.hd2ae(p.ha, p.dec, model.lat)
        d1, d2 = model.residual_arcsec(p)
        az.append(a)
        zd.append(90 - math.degrees(e))
        r1.append(d1)
        r2.append(d2)
        ha.append(math.degrees(p.ha) / 15)
        dec.append(math.degrees(p.dec))
        bad.append(i in rej)
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    big = max([math.hypot(x, y) for x, y in zip(r1, r2)] + [0.1])
    scale = 15.0 / big                         # the largest residual drawn 15 deg long
    for a, z, x, y, b in zip(az, zd, r1, r2, bad):
        # arrow in the local (axis-1 east-ish, axis-2 up) frame, drawn in sky-map degrees
        ax.annotate("", xy=(a + math.radians(x * scale) / max(0.2, math.sin(math.radians(max(z, 1)))),
                            z - y * scale), xytext=(a, z),
                    arrowprops=dict(arrowstyle="->", color="red" if b else "tab:blue"))
        ax.plot([a], [z], "o", ms=3, color="red" if b else "tab:blue")
    ax.set_rlim(0, 90)
    ax.set_title(f"residuals on the sky (arrow {big:.2f}\" = 15 deg)", fontsize=10)
    ax2 = fig.add_subplot(2, 2, 2)
    ax2.plot(ha, r1, "o", label="axis 1 (on sky)")
    ax2.plot(ha, r2, "s", label="axis 2")
    ax2.set_xlabel("hour angle, h")
    ax2.set_ylabel("residual, arcsec")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    ax3 = fig.add_subplot(2, 2, 4)
    ax3.plot(dec, r1, "o")
    ax3.plot(dec, r2, "s")
    ax3.set_xlabel("declination, deg")
    ax3.set_ylabel("residual, arcsec")
    ax3.grid(alpha=0.3)
    title = "pointing model"
    if f:
        title += f": {f.n_used}/{f.n_points} points, RMS {f.rms_arcsec:.2f}\", terms " + " ".join(f.terms)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path

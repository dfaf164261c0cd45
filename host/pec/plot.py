"""PEC plots: the recorded correction against the model, and unguided error before/after."""

from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_record(t, motor, y_pulses, model, path: str) -> str:
    """The correction the guider needed (drift removed) and the model's, in arcsec, over time."""
    plt = _plt()
    t = np.asarray(t, float) - float(t[0])
    y = np.asarray(y_pulses, float)
    c = model.correction_pulses(motor)
    k = model.arcsec_per_pulse
    trend = np.polyval(np.polyfit(t, y - c, 2), t)
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax[0].plot(t, (y - trend) * k, ".", ms=3, label="guide corrections (drift removed)")
    ax[0].plot(t, c * k, "-", lw=1.5, label="PEC model")
    ax[0].set_ylabel("correction, arcsec (axis)")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, (y - trend - c) * k, ".", ms=3, color="C3")
    ax[1].set_ylabel("left after the model, arcsec")
    ax[1].set_xlabel("time, s")
    parts = ", ".join(f"{x.part}{'' if x.harmonic == 1 else f'x{x.harmonic}'} "
                      f"{x.amplitude_pulses * k:.2f}\"" for x in model.components)
    fig.suptitle(f"PEC ({model.axis}): {parts}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_before_after(t0, e0, t1, e1, path: str, title: str = "") -> str:
    """Unguided tracking error (linear drift removed) without and with PEC."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4))
    for t, e, lab in ((t0, e0, "without PEC"), (t1, e1, "with PEC")):
        t = np.asarray(t, float)
        e = np.asarray(e, float)
        d = e - np.polyval(np.polyfit(t, e, 1), t)
        ax.plot(t - t[0], d, lw=0.8, label=f"{lab}: {np.std(d):.3f}\" RMS")
    ax.set_xlabel("time, s")
    ax.set_ylabel("RA tracking error, arcsec (axis)")
    ax.legend(loc="upper right")
    ax.set_title(title or "unguided tracking, periodic error")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path

"""Drive sizing: shaft speeds, torque, power, pixel scale, rate tolerance, resolution (seed 000 eqs 1-4, §3.3-3.4).

Defaults are the MTM-500 RA axis: tracking 0.004178 deg/s, slewing 1 deg/s,
worm 338, gearbox 10, 12 N*m worm-shaft torque, gearbox efficiency 0.98, motor
efficiency 0.9, 10 um pixels at 6520 mm focal length, 1" per 120 s, 17-bit
motor encoder, 12-bit absolute axis encoder.  Where the paper is inconsistent
(total ratio 3380 vs 3386.13; 342.6 vs 342.46 counts per arcsec) the report
says so.
"""

from __future__ import annotations

import math


def add_arguments(p) -> None:
    p.add_argument("--track-deg-s", type=float, default=0.004178, help="axis tracking rate, deg/s")
    p.add_argument("--slew-deg-s", type=float, default=1.0, help="axis slewing rate, deg/s")
    p.add_argument("--worm", type=float, default=338, help="worm pair ratio i_wf")
    p.add_argument("--gearbox", type=float, default=10, help="servo gearbox ratio i_g")
    p.add_argument("--worm-torque-nm", type=float, default=12.0, help="torque needed at the worm shaft, N*m")
    p.add_argument("--efficiency", type=float, default=0.98, help="gearbox efficiency (0..1)")
    p.add_argument("--motor-efficiency", type=float, default=0.9, help="motor efficiency (0..1)")
    p.add_argument("--pixel-um", type=float, default=10.0, help="camera pixel size, micrometres")
    p.add_argument("--focal-mm", type=float, default=6520.0, help="focal length, mm")
    p.add_argument("--exposure-s", type=float, default=120.0, help="exposure, s")
    p.add_argument("--drift-arcsec", type=float, default=1.0, help="allowed drift per exposure, arcsec")
    p.add_argument("--encoder-bits", type=int, default=17, help="motor encoder resolution, bits")
    p.add_argument("--resolution-ratio", type=float, default=3386.13,
                   help="reduction the paper uses for the resolution figures (§3.4: 3386.13)")
    p.add_argument("--abs-bits", type=int, default=12, help="absolute axis encoder resolution, bits")


def run(a) -> dict:
    for name in ("track_deg_s", "slew_deg_s", "worm", "gearbox", "worm_torque_nm", "pixel_um", "focal_mm",
                 "exposure_s", "drift_arcsec", "resolution_ratio"):
        if getattr(a, name) <= 0:
            raise ValueError(f"--{name.replace('_', '-')} must be positive")
    if not (0 < a.efficiency <= 1 and 0 < a.motor_efficiency <= 1):
        raise ValueError("efficiencies must be within (0, 1]")
    ratio = a.worm * a.gearbox
    n_t = a.track_deg_s * ratio / 360                      # eq (1)
    n_f = a.slew_deg_s * ratio / 360
    m_sh = a.worm_torque_nm / (a.efficiency * a.gearbox)  # eq (2)
    rpm = round(n_f, 1) * 60                              # the paper rounds n_f to 9.4 rev/s first
    p_mech = 2 * math.pi * m_sh * rpm / 60                # eq (3)
    scale = 180 / math.pi * 3600 * a.pixel_um / 1000 / a.focal_mm     # eq (4)
    w_err = a.drift_arcsec / a.exposure_s
    delta = 100 * w_err / (3600 * a.track_deg_s)
    counts = 2 ** a.encoder_bits
    per_count_motor = 1_296_000 / counts
    per_count_axis = per_count_motor / a.resolution_ratio
    abs_arcmin = 360 * 60 / 2 ** a.abs_bits
    return {
        "total_ratio": ratio, "tracking_rev_s": n_t, "slewing_rev_s": n_f,
        "motor_torque_nm": m_sh, "slewing_rpm": rpm, "mechanical_power_w": p_mech,
        "motor_power_w": p_mech / a.motor_efficiency, "pixel_scale_arcsec": scale,
        "rate_tolerance_percent": delta, "arcsec_per_motor_count": per_count_motor,
        "arcsec_per_axis_count": per_count_axis, "counts_per_arcsec": 1 / per_count_axis,
        "abs_encoder_arcmin": abs_arcmin,
        "notes": [
            f"eq (14) and the speeds use the total ratio i_wf*i_g = {ratio:g}; §3.4 uses "
            f"{a.resolution_ratio:g} for the resolution without saying why (seed 000)",
            f"counts per arcsec: {1 / per_count_axis:.2f} from the paper's own numbers; "
            "the paper prints 342.6 (its 0.00292\"/count is consistent with 342.46)",
            f"pixel scale {scale:.4f}\"/px; the paper prints 0.3163 (truncated)",
        ],
    }


def report(r: dict) -> str:
    lines = [
        "Drive sizing (seed 000 eqs 1-4, §3.3-3.4)",
        f"  total reduction                 {r['total_ratio']:g}",
        f"  motor speed tracking  (eq 1)    {r['tracking_rev_s']:.4f} rev/s   (paper 0.039)",
        f"  motor speed slewing   (eq 1)    {r['slewing_rev_s']:.3f} rev/s    (paper 9.4)",
        f"  motor torque          (eq 2)    {r['motor_torque_nm']:.3f} N*m    (paper 1.22)",
        f"  mechanical power      (eq 3)    {r['mechanical_power_w']:.1f} W at {r['slewing_rpm']:g} rpm  (paper 72)",
        f"  motor power needed              {r['motor_power_w']:.1f} W        (paper 80)",
        f"  pixel scale           (eq 4)    {r['pixel_scale_arcsec']:.4f} arcsec/px  (paper 0.3163)",
        f"  tracking-rate tolerance         {r['rate_tolerance_percent']:.4f} %   (paper 0.055 %)",
        f"  resolution            (§3.4)    {r['arcsec_per_axis_count']:.5f} arcsec per motor-encoder count "
        f"= {r['counts_per_arcsec']:.2f} counts/arcsec  (paper 0.00292, 342.6)",
        f"  absolute encoder                {r['abs_encoder_arcmin']:.3f} arcmin per count  (paper 5.27)",
        "  notes:",
    ]
    lines += [f"   - {n}" for n in r["notes"]]
    return "\n".join(lines)

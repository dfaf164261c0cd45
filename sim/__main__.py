"""`python -m sim`: run the simulated board in real time and show live axis state.

The unchanged firmware runs on simulated servos, encoders and limit switches.
At start it calibrates (seed 000 P0-2, run faster than real time), sets the
board's UT1 from this computer's clock, and starts sidereal tracking; with
--goto it then slews to the given hour angle and Dec.  The status line shows
each axis's mode, machine counter X, object counter X_t, their distance X_d
(pulses; 1 pulse = 0.150" on the default MTM-500 profile), the pulse rate
(pulses/s), the axis angle, the motor torque and the true pointing error the
simulator knows (what a plate solve would show).
"""

from __future__ import annotations

import argparse
import datetime as dt
import sys
import time

from sim.board import Board
from axis import codes as C


def fmt_ha(mas: int) -> str:
    s = mas / 15000.0
    sign = "-" if s < 0 else "+"
    s = abs(s)
    return f"{sign}{int(s // 3600):02d}h{int(s % 3600 // 60):02d}m{s % 60:04.1f}s"


def fmt_deg(mas: float) -> str:
    d = mas / 3.6e6
    sign = "-" if d < 0 else "+"
    d = abs(d)
    return f"{sign}{int(d):03d}d{int(d * 60 % 60):02d}'{d * 3600 % 60:04.1f}\""


def status(b: Board) -> str:
    m = b.mount
    parts = [f"t={b.elapsed_s:8.1f}s LST {fmt_ha(m.lst_mas()).lstrip('+')}"]
    for name, ax, conv in (("RA", m.ra, lambda x: fmt_ha(m.x_to_ha(x))),
                           ("Dec", m.dec, lambda x: fmt_deg(m.x_to_dec(x)))):
        err = b.machine_arcsec(name.lower()) - b.true_angle_arcsec(name.lower())
        reason = f"({C.REASON_NAMES[ax.reason]})" if ax.reason else ""
        parts.append(f"{name} {C.MODE_NAMES[ax.mode]:<8}{reason} X={ax.x:>8} Xt={ax.obj.count:>8} "
                     f"Xd={ax.xd:>+7} v={ax.v_hz + ax.v_frac / ax.v_den:>9.2f}Hz "
                     f"{conv(ax.x)} M={ax.torque_mnm / 1000:+.2f}Nm err={err:+.1f}\"")
    return " | ".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--speed", type=float, default=1.0,
                    help="simulated seconds per wall-clock second (default 1: real time)")
    ap.add_argument("--seconds", type=float, default=0.0,
                    help="stop after this many simulated seconds (default: run until Ctrl-C)")
    ap.add_argument("--goto", nargs=2, type=float, metavar=("HA_HOURS", "DEC_DEG"),
                    help="after start-up, slew to this hour angle (hours, -12..12) and "
                         "declination (degrees) and track")
    ap.add_argument("--longitude", type=float, default=34.016,
                    help="site longitude, degrees east (default 34.016: Crimean Astrophysical Observatory)")
    ap.add_argument("--every", type=float, default=1.0,
                    help="status line interval, simulated seconds (default 1)")
    args = ap.parse_args(argv)
    if args.speed <= 0:
        ap.error("--speed must be positive")
    if args.goto and not (-12 <= args.goto[0] <= 12 and -90 <= args.goto[1] <= 90):
        ap.error("--goto: hour angle must be within -12..12 h and Dec within -90..90 deg")

    b = Board()
    print("skyaxis simulated board: MTM-500 RA axis profile (seed 000), firmware unchanged", flush=True)
    print("calibrating from the 12-bit absolute encoders (simulated, faster than real time)...", flush=True)
    t_cal = b.calibrate()
    for name in ("ra", "dec"):
        ax = getattr(b.mount, name)
        sig = ax.calib.sigma_pulses * 1_296_000 * ax.cfg.ppr_den / ax.cfg.ppr_num
        err = b.machine_arcsec(name) - b.true_angle_arcsec(name)
        print(f"  {name}: {ax.calib.edges_used} encoder edges, estimated uncertainty {sig:.1f}\", "
              f"true error {err:+.1f}\" ({t_cal:.1f} s simulated)", flush=True)
    now = dt.datetime.now(dt.timezone.utc)
    b.set_time(now, args.longitude)
    print(f"board UT1 set to {now:%Y-%m-%d %H:%M:%S} UTC (DUT1 taken as 0), longitude {args.longitude} E",
          flush=True)
    b.mount.set_tracking(True)
    goto_pending = args.goto
    wall0 = time.monotonic()
    sim0 = b.clock.t_us
    next_print = 0.0
    try:
        while True:
            elapsed_sim = (b.clock.t_us - sim0) / 1e6
            if args.seconds and elapsed_sim >= args.seconds:
                break
            if goto_pending and elapsed_sim >= 3:
                ha_mas = int(goto_pending[0] * 54_000_000)
                dec_mas = int(goto_pending[1] * 3_600_000)
                err = b.mount.goto_ha_dec(ha_mas, dec_mas, True)
                print(f"goto HA {goto_pending[0]} h Dec {goto_pending[1]} deg: {C.ERR_NAMES[err]}", flush=True)
                goto_pending = None
            target_sim = (time.monotonic() - wall0) * args.speed
            while elapsed_sim < target_sim:
                b.step()
                elapsed_sim = (b.clock.t_us - sim0) / 1e6
            if elapsed_sim >= next_print:
                print(status(b), flush=True)
                next_print += args.every
            time.sleep(0.01)
    except KeyboardInterrupt:
        print("\nstopped", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""`python -m sim`: the virtual board. Runs the unchanged firmware on simulated
hardware in real time (or faster), serves its Modbus RTU link on a
pseudo-terminal (the path is printed: open it as you would /dev/ttyUSB0) and,
with --tcp, as RTU frames over TCP on 127.0.0.1, and shows live axis state.

Unless --cold is given it first does what a host would do at power-on:
calibrates (seed 000 P0-2, faster than real time), sets the board's UT1 from
this computer's clock and starts sidereal tracking; with --goto it then slews
to the given hour angle and Dec.  With --cold the board starts as a real one
does, uncalibrated and without time, and waits for its host.  The status line shows
each axis's mode, machine counter X, object counter X_t, their distance X_d
(pulses; 1 pulse = 0.150" on the default MTM-500 profile), the pulse rate
(pulses/s), the axis angle, the motor torque and the true pointing error the
simulator knows (what a plate solve would show).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import sys

from axis import codes as C

from host.units import REV_MAS
from sim.board import Board
from sim.serve import VirtualBoardServer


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


def status(b: Board, altaz: bool = False) -> str:
    """One console line: per axis its mode, counters, rate, angle, torque and true error.  On an
    alt-az board the axes are azimuth and altitude (axis angles in degrees)."""
    m = b.mount
    parts = [f"t={b.elapsed_s:8.1f}s LST {fmt_ha(m.lst_mas()).lstrip('+')}"]
    if altaz:
        axes = (("Az", "ra", m.ra, lambda x: fmt_deg(m.x_to_angle(m.ra, x, m.ha_zero_mas) % REV_MAS)),
                ("Alt", "dec", m.dec, lambda x: fmt_deg(m.x_to_dec(x))))
    else:
        axes = (("RA", "ra", m.ra, lambda x: fmt_ha(m.x_to_ha(x))),
                ("Dec", "dec", m.dec, lambda x: fmt_deg(m.x_to_dec(x))))
    for name, key, ax, conv in axes:
        err = b.machine_arcsec(key) - b.true_angle_arcsec(key)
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
    ap.add_argument("--tcp", type=int, metavar="PORT",
                    help="also serve Modbus RTU frames over TCP on 127.0.0.1:PORT (0: any free port)")
    ap.add_argument("--no-pty", action="store_true", help="do not open a pseudo-terminal")
    ap.add_argument("--unit", type=int, default=1, help="Modbus unit id of the board, 1..247 (default 1)")
    ap.add_argument("--baud", type=int, default=115200, help="simulated line speed, baud (default 115200)")
    ap.add_argument("--config-dir", help="directory holding the board's stored configuration "
                                         "(default: in memory, lost at exit)")
    ap.add_argument("--cold", action="store_true",
                    help="start uncalibrated and without time, as a real board at power-on")
    ap.add_argument("--goto", nargs=2, type=float, metavar=("HA_HOURS", "DEC_DEG"),
                    help="after start-up, slew to this hour angle (hours, -12..12) and "
                         "declination (degrees) and track")
    ap.add_argument("--no-bridge", action="store_true",
                    help="do not start the ASCOM Alpaca bridge (only the board and its Modbus link)")
    ap.add_argument("--altaz", action="store_true",
                    help="an alt-azimuth mount (azimuth and altitude axes, tracking by streamed rates) "
                         "instead of the German equatorial MTM-500")
    g = ap.add_argument_group("guide camera optics (docs/cameras.md)")
    g.add_argument("--guide-seeing", type=float, default=2.5, metavar="ARCSEC",
                   help="seeing FWHM, arcsec (default 2.5)")
    g.add_argument("--guide-focus-offset", type=float, default=0.06, metavar="MM",
                   help="sensor distance from focus, mm: the blur disc is this over the focal ratio "
                        "(default 0.06: stars 2.5 px wide, as PHD2 wants them; 0: in focus, 1.0 px, which "
                        "PHD2 rejects)")
    g.add_argument("--guide-aperture", type=float, default=60.0, metavar="MM",
                   help="guide scope aperture, mm (default 60; diffraction 0.42 lambda/D)")
    g.add_argument("--guide-focal", type=float, default=240.0, metavar="MM",
                   help="guide scope focal length, mm (default 240: 3.22\"/px with 3.75 um pixels)")
    g.add_argument("--guide-aberration", type=float, default=0.0, metavar="ARCSEC",
                   help="the guide scope's own blur, FWHM arcsec (default 0)")
    ap.add_argument("--every", type=float, default=1.0,
                    help="status line interval, simulated seconds (default 1; 0: no status lines)")
    # the bridge's own options, the same as skyaxis-bridge's (host/bridge.py composes both)
    from host import config
    from host.bridge import add_bridge_arguments
    add_bridge_arguments(ap)
    ap.set_defaults(state=os.path.expanduser("~/.config/skyaxis/bridge-sim.json"),
                    pointing_model=os.path.expanduser("~/.config/skyaxis/pointing-sim.json"),
                    pec_model=os.path.expanduser("~/.config/skyaxis/pec-sim.json"))
    args = config.parse(ap, argv)
    if args.altaz:
        args.mount_type = "altaz"
    elif args.mount_type == "altaz":
        ap.error("--mount-type altaz: give --altaz, so that the simulated board has alt-azimuth axes too")
    if args.speed <= 0:
        ap.error("--speed must be positive")
    if not 1 <= args.unit <= 247:
        ap.error("--unit must be 1..247")
    if args.goto and not (-12 <= args.goto[0] <= 12 and -90 <= args.goto[1] <= 90):
        ap.error("--goto: hour angle must be within -12..12 h and Dec within -90..90 deg")
    if args.goto and args.cold:
        ap.error("--goto needs the start-up sequence: leave out --cold")

    if args.altaz:
        from sim.board import altaz_axes
        if args.goto:
            ap.error("--goto takes an hour angle: an equatorial mount's; leave it out with --altaz")
        b = Board(*altaz_axes(), link=True, unit_id=args.unit, baud=args.baud, config_dir=args.config_dir)
        print("skyaxis virtual board: alt-azimuth mount on MTM-500 drive trains, firmware unchanged", flush=True)
    else:
        b = Board(link=True, unit_id=args.unit, baud=args.baud, config_dir=args.config_dir)
        print("skyaxis virtual board: MTM-500 RA axis profile (seed 000), firmware unchanged", flush=True)
    if not args.cold:
        print("calibrating from the 12-bit absolute encoders (simulated, faster than real time)...",
              flush=True)
        t_cal = b.calibrate()
        for name in ("ra", "dec"):
            ax = getattr(b.mount, name)
            err = b.machine_arcsec(name) - b.true_angle_arcsec(name)
            print(f"  {name}: {ax.calib.edges_used} encoder edges, estimated uncertainty "
                  f"{ax.calib_sigma_mas / 1000:.1f}\", true error {err:+.1f}\" ({t_cal:.1f} s simulated)",
                  flush=True)
        now = dt.datetime.now(dt.UTC)
        b.set_time(now, args.lon)
        print(f"board UT1 set to {now:%Y-%m-%d %H:%M:%S} UTC (DUT1 taken as 0), "
              f"longitude {args.lon} E; tracking", flush=True)
        b.mount.set_tracking(True)
    try:
        srv = VirtualBoardServer(b, pty=not args.no_pty, tcp_port=args.tcp, speed=args.speed)
    except OSError as e:
        print(f"cannot serve the link: {e}", file=sys.stderr)
        return 2
    if srv.pty_path:
        print(f"Modbus RTU (unit {args.unit}, {args.baud} baud) on pseudo-terminal {srv.pty_path}",
              flush=True)
    if srv.tcp_port is not None:
        print(f"Modbus RTU frames over TCP on 127.0.0.1:{srv.tcp_port}", flush=True)
    bridge = None
    if not args.no_bridge:
        if not srv.pty_path:
            print("the bridge needs the pseudo-terminal: leave out --no-pty", file=sys.stderr)
            return 2
        bridge = start_bridge(srv, args)
        if bridge is None:
            return 2
    state = {"next": 0.0, "goto": args.goto}
    sim0 = b.clock.t_us

    def each_second(bd: Board) -> None:
        elapsed = (bd.clock.t_us - sim0) / 1e6
        if state["goto"] and elapsed >= 3:
            ha, dec = state["goto"]
            err = bd.mount.goto_ha_dec(int(ha * 54_000_000), int(dec * 3_600_000), True)
            print(f"goto HA {ha} h Dec {dec} deg: {C.ERR_NAMES[err]}", flush=True)
            state["goto"] = None
        if args.every and elapsed >= state["next"]:
            print(status(bd, args.altaz), flush=True)
            state["next"] += args.every

    srv.on_second = each_second
    # the board runs in its own thread, so that on Ctrl-C the bridge is stopped first, while the
    # board still answers (no "board not answering" after "stopped"), and the board last
    import threading
    board_thread = threading.Thread(target=srv.run, kwargs={"seconds": args.seconds or None},
                                    name="virtual-board", daemon=True)
    board_thread.start()
    interrupted = False
    try:
        while board_thread.is_alive():
            board_thread.join(0.2)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bridge is not None:
            bridge.stop()
        srv.stop()
        if interrupted:
            print("\nstopped", flush=True)
    return 0


def start_bridge(srv, args):
    """The bridge on the virtual board's pty, in this process (its own threads), composed by
    host/bridge.py from the same options as skyaxis-bridge, with the simulated dome and cameras as
    its equipment (the guide camera and the finder see the simulated sky through the mount's true
    pointing)."""
    from host import bridge as composition
    from host import wiring
    from host.dome.model import DomeModel
    from sim.camera import sim_cameras
    from sim.dome import SimDome
    from sim.serve import SimUtcClock
    from sim.sky import Sky
    clock = wiring.WallClock()
    optics = dict(seeing_fwhm_arcsec=args.guide_seeing, focus_offset_mm=args.guide_focus_offset,
                  aperture_mm=args.guide_aperture, focal_mm=args.guide_focal,
                  aberration_fwhm_arcsec=args.guide_aberration)

    def equipment(mount):
        sky = Sky(mount.astro.site, mount="altaz" if args.altaz else "equatorial")
        cams = sim_cameras(srv, sky, SimUtcClock(srv, clock.utc()).now, st4=not args.altaz, guide_optics=optics)
        dome = DomeModel(mount, SimDome(), name="skyaxis dome (simulated)", short_name="skyaxis dome")
        return composition.Equipment(cameras=cams, domes=[dome])
    try:
        bridge = composition.build(args, wiring.board_client(srv.pty_path, clock=clock), clock, equipment)
        bridge.start_alpaca()
    except (OSError, ValueError) as e:
        print(f"cannot start the Alpaca bridge on port {args.alpaca_port}: {e} "
              "(another bridge running? use --alpaca-port or --no-bridge)", file=sys.stderr)
        return None
    server = bridge.alpaca
    where = "every interface (LAN exposed!)" if args.lan else "127.0.0.1 only"
    print(f"ASCOM Alpaca dome (simulated, slavable) at http://127.0.0.1:{server.port}/api/v1/dome/0", flush=True)
    print(f"ASCOM Alpaca cameras (simulated, images follow the mount): guide camera "
          f"http://127.0.0.1:{server.port}/api/v1/camera/0 (3.22\"/px{'' if args.altaz else ', ST-4 port'}), "
          f"finder /camera/1 (14.1\"/px)",
          flush=True)
    print(f"ASCOM Alpaca telescope at http://127.0.0.1:{server.port}/api/v1/telescope/0 ({where}; "
          f"UDP discovery on {server.discovery_port})", flush=True)
    print(
        "  PHD2 (Linux/macOS): Mount -> 'Alpaca Mount (Experimental)', Camera -> 'Alpaca Camera (Experimental)'"
        " (or Discover); PHD2 on Windows: the ASCOM Platform's Alpaca dynamic clients; "
        "N.I.N.A.: Equipment -> Telescope ->"
        " Alpaca; Windows apps: ASCOM Platform 'Alpaca dynamic clients'. Connecting runs the bridge's"
        " clock setting; the board is already calibrated unless --cold.",
        flush=True,
    )
    if server.web is not None:
        print(f"web console (3D mount and sky, goto, guide graph) at http://127.0.0.1:{server.port}/console/",
              flush=True)
    print(bridge.access.describe(args.lan), flush=True)
    return bridge.start_faces()


if __name__ == "__main__":
    sys.exit(main())

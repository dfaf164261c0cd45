"""`skyaxis-bridge` (`python -m host.bridge`): the mount bridge for a skyaxis board.

Connects to a board over Modbus RTU (a serial port, or the virtual board's pseudo-terminal or
TCP port) and serves the one mount domain through every face at once: ASCOM Alpaca (the
telescope, with the Management API, UDP discovery and the web console), LX200 over TCP (and, with
--lx200-serial, on a serial line), INDI (port 7624) and, with --epics PREFIX, EPICS Channel Access.
Every face listens on 127.0.0.1 only unless --lan is given: an exposed port lets anyone on the
network slew, park and guide the telescope.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
from dataclasses import dataclass, field

from host import wiring

# The composition is the only module that knows every face: each face drives the mount domain's
# public API and none imports another (tests/host/test_import_rules.py); the simulator reaches the
# faces only through here.
from host.ascom_bridge.alpaca import DISCOVERY_PORT, AlpacaServer
from host.ascom_bridge.camera import CameraDevice
from host.ascom_bridge.dome import DomeDevice
from host.ascom_bridge.telescope import TelescopeDevice
from host.indi.server import add_indi_arguments, start_indi
from host.lx200.server import add_lx200_arguments, start_lx200
from host.observatory.mount_epics import add_epics_arguments, start_mount_epics


@dataclass
class Equipment:
    """What the observatory has beside the mount, as domains every face shares: cameras
    (host.camera.Camera) and domes (host.dome.model.DomeModel), in the order Alpaca numbers them."""
    cameras: list = field(default_factory=list)
    domes: list = field(default_factory=list)


class Bridge:
    """The faces on one mount: the Alpaca server (built here, started by start()) and the LX200,
    EPICS and INDI servers the options ask for (started by start())."""

    def __init__(self, args, mount, equipment: Equipment | None = None):
        from host.access import AccessPolicy
        self.args = args
        self.mount = mount
        self.equipment = equipment or Equipment()
        self.host = wiring.listen_host(args)
        self.access = AccessPolicy.from_args(args, mount.clock)
        web = None
        if not args.no_console:
            from host.console.app import ConsoleApp
            web = ConsoleApp(mount, hz=args.console_hz)
        devs = {("telescope", 0): TelescopeDevice(mount)}
        devs.update({("camera", i): CameraDevice(c, c.name) for i, c in enumerate(self.equipment.cameras)})
        devs.update({("dome", i): DomeDevice(d, d.name) for i, d in enumerate(self.equipment.domes)})
        self.alpaca = AlpacaServer(devs, host=self.host, port=args.alpaca_port,
                                   discovery_port=None if args.no_discovery else args.discovery_port, web=web,
                                   access=self.access)
        self.lx200: list = []
        self.epics: list = []
        self.indi: list = []

    def start_alpaca(self) -> Bridge:
        self.alpaca.start()
        return self

    def start_faces(self) -> Bridge:
        """LX200, EPICS and INDI as the options ask (each prints where it listens)."""
        self.lx200 = start_lx200(self.mount, self.args, self.host, self.access)
        self.epics = start_mount_epics(self.mount, self.args, self.host, self.access)
        eq = self.equipment
        self.indi = start_indi(self.mount, self.args, self.host, self.access,
                               cameras=[(c.short_name, c) for c in eq.cameras],
                               dome=(eq.domes[0].short_name, eq.domes[0]) if eq.domes else None)
        return self

    def start(self) -> Bridge:
        return self.start_alpaca().start_faces()

    def stop(self) -> None:
        """Every face, then the mount's link (the board keeps tracking: a silent host stops only a slew)."""
        for srv in self.lx200 + self.epics + self.indi:
            srv.stop()
        self.alpaca.stop()
        self.mount.disconnect()


def build(args, link, clock, equipment=None) -> Bridge:
    """The bridge from its options on a board link and a clock (not started). equipment: an
    Equipment, or a function of the mount returning one (the simulator's cameras see the sky
    through the mount's true pointing)."""
    mount = wiring.build_mount(args, link, clock)
    return Bridge(args, mount, equipment(mount) if callable(equipment) else equipment)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    add_link_arguments(ap)
    add_bridge_arguments(ap)


def bridge_options(argv=()) -> argparse.Namespace:
    """The bridge's options as parsed from argv (the defaults for the rest): for programs that build
    a bridge of their own (the soak, benches, tests)."""
    ap = argparse.ArgumentParser()
    add_bridge_arguments(ap)
    return ap.parse_args(list(argv))


def add_link_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("board link")
    g.add_argument("--port", help="serial device of the board (e.g. /dev/ttyUSB0 or the virtual board's pty)")
    g.add_argument("--tcp", metavar="HOST:PORT", help="the virtual board's RTU-over-TCP port instead")
    g.add_argument("--unit", type=int, default=1, help="Modbus unit id, 1..247 (default 1)")
    g.add_argument("--auto-calibrate", action="store_true",
                   help="run the power-on calibration by itself when the board reports it uncalibrated (at "
                        "connect and after a power cut: the axes move with no client asking); default: it waits "
                        "for a client's FindHome or Unpark (IEC 60204-1 7.5, no unexpected start-up)")
    g.add_argument("--no-auto-calibrate", action="store_true", help=argparse.SUPPRESS)   # the default now


def add_bridge_arguments(ap: argparse.ArgumentParser) -> None:
    """The bridge's own options (the simulator's bridge takes the same: python -m sim)."""
    g = ap.add_argument_group("Alpaca")
    g.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this computer only)")
    g.add_argument("--alpaca-port", type=int, default=11111, help="Alpaca HTTP port (default 11111)")
    g.add_argument("--discovery-port", type=int, default=DISCOVERY_PORT, help="UDP discovery port (default 32227)")
    g.add_argument("--no-discovery", action="store_true", help="do not answer Alpaca discovery")
    g.add_argument("--lan", action="store_true",
                   help="listen on every network interface: anyone on the LAN can then move the telescope")
    g = ap.add_argument_group("web console (docs/console.md)")
    g.add_argument("--no-console", action="store_true",
                   help="do not serve the web console at http://HOST:ALPACA_PORT/console/")
    g.add_argument("--console-hz", type=float, default=10.0,
                   help="live updates per second sent to each open console page, 1..50 (default 10)")
    g = ap.add_argument_group("site and air (refraction)")
    g.add_argument("--lat", type=float, default=44.7277, help="site latitude, degrees north (default CrAO)")
    g.add_argument("--lon", "--longitude", dest="lon", type=float, default=34.0160,
                   help="site longitude, degrees east (default CrAO)")
    g.add_argument("--elevation", type=float, default=600.0, help="site elevation, m (default 600)")
    g.add_argument("--pressure", type=float, default=950.0, help="air pressure, hPa (0: no refraction)")
    g.add_argument("--temperature", type=float, default=5.0, help="air temperature, deg C")
    g.add_argument("--humidity", type=float, default=0.6, help="relative humidity, 0..1")
    g.add_argument("--dut1", type=float, default=0.0, help="UT1 - UTC, s (IERS Bulletin A; |DUT1| < 0.9)")
    g.add_argument("--time-check", type=float, default=60.0, metavar="S",
                   help="re-check the board's clock this often, s (default 60; 0: never)")
    g.add_argument("--state", default=os.path.expanduser("~/.config/skyaxis/bridge.json"),
                   help="file keeping the park position and site between runs")
    g.add_argument("--mount-type", choices=("german", "altaz"), default="german",
                   help="German equatorial (the board's RA/Dec axes) or alt-azimuth (azimuth/altitude axes; "
                        "tracking by rates streamed every second)")
    g.add_argument("--track-correction", choices=("off", "refraction", "full"), default="full",
                   help="tracking rates along the refracted (and pointing-model corrected: full) path of "
                        "the target, updated every 10 s; off: the board's sidereal rate (docs/pointing.md)")
    g.add_argument("--pointing-model", default=os.path.expanduser("~/.config/skyaxis/pointing.json"),
                   help="file keeping the pointing model and its Sync points (docs/pointing.md)")
    g.add_argument("--sync-radius", type=float, default=2.0, metavar="DEG",
                   help="refuse a Sync farther than this from where the model says the mount points, degrees "
                        "(default 2; the first Sync after connecting, and the action skyaxis:sync.rezero, "
                        "re-zero at any distance)")
    g = ap.add_argument_group("limits (docs/limits.md)")
    g.add_argument("--min-alt", type=float, default=0.0,
                   help="lowest altitude a goto may target and tracking may reach, degrees (default 0)")
    g.add_argument("--horizon", metavar="FILE",
                   help="horizon profile: one 'azimuth altitude' pair of degrees per line (azimuth from north "
                        "through east), linear between points; gotos below it are refused, tracking stops at it")
    g.add_argument("--max-alt", type=float, default=90.0,
                   help="overhead limit: highest altitude allowed, degrees (default 90: none)")
    g.add_argument("--meridian-past", type=float, metavar="DEG",
                   help="German mount: how far past the meridian (degrees of hour angle, 15 per hour) it may track "
                        "on the flipped side before the board stops it (default: no limit); a new goto flips")
    g.add_argument("--meridian-before", type=float, metavar="DEG",
                   help="German mount: how far before the meridian it may point on the normal side, degrees "
                        "(default: no limit)")
    g = ap.add_argument_group("periodic error and backlash (docs/pec.md, docs/backlash.md)")
    g.add_argument("--pec-model", default=os.path.expanduser("~/.config/skyaxis/pec.json"),
                   help="file keeping the learned RA periodic-error correction (reloaded after a board restart)")
    g.add_argument("--pec-parts", default="",
                   help="extra rotating parts as name:turns_per_axis_turn, comma separated (a gearbox stage, "
                        "a belt pulley); the worm and the motor come from the board's profile")
    g.add_argument("--backlash-ra", type=float, default=0.0,
                   help="RA backlash taken up by the board on every reversal, arcsec of axis (default 0: off)")
    g.add_argument("--backlash-dec", type=float, default=0.0,
                   help="Dec backlash taken up on every reversal, arcsec of axis (default 0: off; measure it "
                        "with python -m host.tools backlash; do not also enable PHD2's backlash compensation)")
    g.add_argument("--backlash-rate", type=float, default=150.0,
                   help="backlash take-up speed, arcsec of axis per second (default 150)")
    add_lx200_arguments(ap)
    add_epics_arguments(ap)
    add_indi_arguments(ap)
    from host.access import add_access_arguments
    add_access_arguments(ap)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="skyaxis-bridge", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(ap)
    from host import config
    args = config.parse(ap, argv)
    if (args.port is None) == (args.tcp is None):
        ap.error("give the board's link: --port DEVICE or --tcp HOST:PORT")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    tcp = None
    if args.tcp:
        host, _, port = args.tcp.rpartition(":")
        tcp = (host or "127.0.0.1", int(port))
    clock = wiring.WallClock()
    try:
        bridge = build(args, wiring.board_client(args.port, tcp, clock=clock, unit_id=args.unit), clock)
        bridge.start_alpaca()
    except (ValueError, OSError) as e:
        print(f"cannot start: {e}", file=sys.stderr)
        return 2
    server = bridge.alpaca
    where = "ALL interfaces (LAN exposed)" if args.lan else server.host
    print(f"Alpaca telescope on http://{where}:{server.port}/api/v1/telescope/0 "
          f"(discovery {'off' if server.udp is None else f'UDP {server.discovery_port}'})", flush=True)
    if server.web is not None:
        from host.console.app import console_url
        print(f"web console at {console_url(server)}", flush=True)
    print(bridge.access.describe(args.lan), flush=True)
    bridge.start_faces()
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *a: stop.set())
    signal.signal(signal.SIGTERM, lambda *a: stop.set())
    stop.wait()
    bridge.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())

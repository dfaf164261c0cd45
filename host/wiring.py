"""The one place that builds what the host runs on: its clock and its ports to boards.

It also builds the mount domain (``build_mount``) from the bridge's configuration -- the options of
``skyaxis-bridge`` and of ``python -m sim``, the same ones, from the command line or a TOML file
(host/config.py) -- on a board link and a clock it is given; host/bridge.py puts the faces on it.

Every other host module is handed a clock (``monotonic()``, ``sleep()``,
``wait(event, s)``, ``utc()``) and a board link (``host.link.BoardClient`` on a port) and never
reads the wall clock or opens a line itself, so the whole stack runs as well
on the simulator's virtual clock in-process (``sim/inproc.py``) as on a real
serial line, and a fault can be put in anywhere between.
"""

from __future__ import annotations

import datetime as dt
import time

from host.link.client import BoardClient
from host.link.ports import SerialPort, TcpPort


class WallClock:
    """The host computer's clocks: monotonic for intervals, UTC (NTP-disciplined) for the sky."""
    speed = 1.0

    @staticmethod
    def monotonic() -> float:
        return time.monotonic()

    @staticmethod
    def sleep(seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)

    @staticmethod
    def wait(event, seconds: float) -> bool:
        """Sleep up to `seconds` or until `event` is set (a stop); True if it was set."""
        return event.wait(max(0.0, seconds))

    @staticmethod
    def utc() -> dt.datetime:
        return dt.datetime.now(dt.UTC)

    now = utc

    @staticmethod
    def at_wall(t_s: float) -> dt.datetime:
        """The UTC of a time.time() stamp."""
        return dt.datetime.fromtimestamp(t_s, dt.UTC)


def board_port(path: str | None = None, tcp: tuple[str, int] | None = None, baudrate: int = 115200):
    """A serial line (path) or RTU over TCP ((host, port)): exactly one."""
    if (path is None) == (tcp is None):
        raise ValueError("give exactly one of a serial device path or tcp=(host, port)")
    if path is not None:
        return SerialPort(path, baudrate)
    return TcpPort(*tcp)


def board_client(path: str | None = None, tcp: tuple[str, int] | None = None, *, clock=None,
                 unit_id: int = 1, baudrate: int = 115200, **kw) -> BoardClient:
    """A board link on a serial line or TCP, on the wall clock unless told otherwise."""
    return BoardClient(board_port(path, tcp, baudrate), clock or WallClock(), unit_id=unit_id, **kw)


def build_mount(args, link: BoardClient, clock):
    """The mount domain from the bridge's options (host/bridge.py): the site and its air, the limits
    and horizon, the mount model on this link and clock (not connected)."""
    from host.astro.astrometry import Site
    from host.mount.limits import Horizon, Limits
    from host.mount.model import MountModel
    site = Site(latitude_deg=args.lat, longitude_deg=args.lon, elevation_m=args.elevation,
                pressure_hpa=args.pressure, temperature_c=args.temperature, humidity=args.humidity,
                dut1_s=args.dut1)
    site.validate()
    limits = Limits(min_alt_deg=args.min_alt, horizon=Horizon.load(args.horizon) if args.horizon else None,
                    max_alt_deg=args.max_alt, meridian_past_deg=args.meridian_past,
                    meridian_before_deg=args.meridian_before)
    limits.validate()
    return MountModel(link, clock, site=site, state_path=args.state,
                      auto_calibrate=getattr(args, "auto_calibrate", False), min_altitude_deg=args.min_alt,
                      pointing_path=args.pointing_model,
                      track_correction=("full" if args.mount_type == "altaz" and args.track_correction == "off"
                                        else args.track_correction), mount_type=args.mount_type,
                      pec_path=args.pec_model, backlash_arcsec=(args.backlash_ra, args.backlash_dec),
                      backlash_rate_arcsec_s=args.backlash_rate, pec_parts=args.pec_parts, limits=limits,
                      sync_radius_deg=args.sync_radius, time_check_s=args.time_check)


def listen_host(args) -> str:
    """Where the faces listen: every interface with --lan, else --host (this computer by default)."""
    return "0.0.0.0" if args.lan else args.host

"""Integer sidereal time: absolute GMST/LMST from UT1, and the board's running clock.

Owns two things:
  gmst_ms(day, ms): Greenwich mean sidereal time (IAU 2006: Earth rotation
    angle plus the precession polynomial to t^2, as ERFA gmst06) from UT1 given
    as whole days since 2000-01-01 0h and ms of day; exact integer arithmetic
    in 1e-9 ms units (long ints: called at set-up and on commands, never in a
    tick).  Error against ERFA below 0.01 ms over 2000-2100 (tests).
  SiderealClock: seed 000 eq (10) S = R_t * K_st + S_ad, run in the tick.
    R_t is the board's ms count since the host set the time, K_st an exact
    fraction (46879/46751, 1.1e-4 ms a day from 1.002737909350795), S_ad the
    absolute LMST at R_t = 0.  Remainders are carried, nothing is rounded.
"""

try:
    from micropython import const
except ImportError:
    def const(x):
        return x

MS_PER_DAY = const(86400000)
K_ST_NUM = const(46879)           # K_st = 46879 / 46751 sidereal ms per UT1 ms
K_ST_DEN = const(46751)
_U = 1000000000                    # internal units per ms (1e-9 ms)
_DAY_U = 86400000 * _U
_T_DEN = 86400000 * 36525          # ms in a Julian century
# ERA = 2*pi*(0.7790572732640 + 0.00273781191135448*Du + frac(Du)), Du in days
_ERA0_U = 7790572732640 * 86400000 * _U // 10 ** 13
_ERA1_NUM = 273781191135448        # per 10**17, times Du in ms gives ms
# precession, arcsec: 0.014506 + 4612.156534 t + 1.3915817 t^2 (arcsec -> ms: *200/3)
_P0_U = 14506 * 200 * _U // (3 * 10 ** 6)


def gmst_u(day, ms):
    """GMST in 1e-9 ms units (0 .. 86400000e9) at UT1 = day, ms."""
    dm = day * 86400000 - 43200000 + ms        # ms since J2000.0 (UT1)
    era = _ERA0_U + _ERA1_NUM * dm * 10 // 10 ** 9 + (dm % 86400000) * _U
    p1 = 4612156534 * 200 * 1000 * dm // (3 * _T_DEN)
    p2 = 13915817 * 200 * 100 * dm * dm // (3 * _T_DEN * _T_DEN)
    return (era + _P0_U + p1 + p2) % _DAY_U


def gmst_ms(day, ms):
    return gmst_u(day, ms) // _U


def lmst_u(day, ms, longitude_mas):
    """Local mean sidereal time (1e-9 ms); longitude east positive, mas."""
    return (gmst_u(day, ms) + longitude_mas * _U // 15) % _DAY_U


class SiderealClock:
    def __init__(self):
        self.time_set = False
        self.day = 0              # UT1 day since 2000-01-01
        self.ms = 0               # UT1 ms of day
        self.rt_ms = 0            # R_t: ms since the time was set
        self.lst_ms = 0           # S, ms of sidereal time, 0..86399999
        self.longitude_mas = 0
        self._us = 0              # sub-ms carry of the tick clock (read by the status block)
        self._s_acc = 0           # K_st remainder, 0..K_ST_DEN-1

    def set_ut1(self, day, ms, longitude_mas, since_tick_us=0):
        """Set UT1 (day, ms of day) and the site longitude; computes S_ad.

        since_tick_us: how long ago the last tick ran.  The next tick adds the
        whole interval since that tick, so that part is subtracted in advance
        (otherwise a setting between ticks would run up to one tick ahead).
        """
        self.day = day
        self.ms = ms
        self.longitude_mas = longitude_mas
        s = lmst_u(day, ms, longitude_mas)
        self.lst_ms = s // _U
        self._s_acc = (s % _U) * K_ST_DEN // _U    # keep the sub-ms phase
        self._us = -since_tick_us
        self.rt_ms = 0
        self.time_set = True

    def shift_us(self, d_us):
        """Move UT1 by d_us (a command, not the tick: long ints allowed) and recompute S from it; R_t
        and the sub-ms carry run on, so the next tick advances as it would have."""
        total = self.ms * 1000 + self._us + d_us
        days = total // (MS_PER_DAY * 1000)
        total -= days * MS_PER_DAY * 1000
        self.day += days
        self.ms = total // 1000
        self._us = total - self.ms * 1000
        s = lmst_u(self.day, self.ms, self.longitude_mas)
        self.lst_ms = s // _U
        self._s_acc = (s % _U) * K_ST_DEN // _U

    def tick(self, dt_us):
        us = self._us + dt_us
        dms = us // 1000
        self._us = us - dms * 1000
        if dms == 0:
            return
        rt = self.rt_ms + dms
        if rt >= 0x3FFFFFFF:          # wraps after 12.4 days: stays a small int
            rt -= 0x3FFFFFFF
        self.rt_ms = rt
        ms = self.ms + dms
        if ms >= MS_PER_DAY:
            ms -= MS_PER_DAY
            self.day += 1
        self.ms = ms
        # eq (10): S advances by dms * K_st, remainder carried
        a = self._s_acc + dms * K_ST_NUM
        q = a // K_ST_DEN
        self._s_acc = a - q * K_ST_DEN
        s = self.lst_ms + q
        if s >= MS_PER_DAY:
            s -= MS_PER_DAY
        self.lst_ms = s

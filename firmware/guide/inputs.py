"""The operator's inputs: an ST-4 guide port and a hand pad (docs/wiring.md, docs/safety.md).

Both are sampled once a control tick (hal: ``read()`` -> the active inputs as bits, -1 when the
I/O expander does not answer) and act on edges only, so a press refused - slewing, parked,
faulted, the E-stop, the input switched off - stays ignored until it is released and pressed
again; every refusal is counted and the last one kept for the host (regmap IN_INPUT_*).

ST-4 (seed 000 §4.4's guide input, wired): while RA+/RA-/Dec+/Dec- is held the axis's guide engine
runs a held pulse (GuideEngine.hold), counted in the same guide counters as a Modbus pulse; the
tick that sees the release ends it, so a press of T s moves guide rate x T within one tick's
worth (half a pulse at the default 50 pulses/s and 10 ms ticks).  Both directions of one axis
at once are none.  RA+ is west (+RA axis, hour angle up), Dec+ the +Dec axis, as the Modbus
pulse's GUIDE_WEST and GUIDE_NORTH: the guider's calibration measures the rest.

Hand pad: the same four directions on a second connector move the axis at the selected rate
(Axis.pad_hz: guide, centre, slew), on top of the sky's rate while tracking; release brakes.
Its rate key steps guide -> centre -> slew -> guide.
"""

try:
    from micropython import const
except ImportError:  # CPython (simulator, tests)
    def const(x):
        return x

from axis import codes as C

# input bits, as regmap.IN_INPUTS has them (active = 1)
# bits 0-1 the ST-4's RA+ RA-, 2-3 its Dec+ Dec-
_PAD_SHIFT = const(4)            # bits 4-7 the pad's W E N S, 8 its rate key
_RATE_KEY = const(0x10)          # the rate key in the pad's own bits
_UNREACHABLE = const(0x8000)     # reported in IN_INPUTS when the expander does not answer

# two bits of one axis (+ then -) -> the direction: none, +, -, both = none
_DIR = (0, 1, -1, 0)


class OperatorInputs:
    def __init__(self):
        self.st4_on = True               # set_inputs: off on an alt-az mount (the host decides)
        self.pad_on = True
        self.pad_rate = 1                # 0 guide, 1 centre, 2 slew
        self.levels = 0                  # the bits at the last tick (+ _UNREACHABLE)
        self.refused = 0                 # presses refused since power-up, wraps at 65536
        self.last_refusal = 0            # (input bit << 8) | codes.ERR_* of the last refusal

    def set(self, st4_on, pad_on, pad_rate):
        if pad_rate < 0 or pad_rate > 2:
            return C.ERR_RANGE
        self.st4_on = st4_on
        self.pad_on = pad_on
        self.pad_rate = pad_rate
        return C.OK

    def sample(self, bits, ra, dec):
        """One tick's reading: -1 (no answer) counts as everything released."""
        if bits < 0:
            bits = _UNREACHABLE
        old = self.levels
        if bits == old:
            return
        self.levels = bits
        ch = bits ^ old
        if ch & 0x03:
            self._st4(ra, bits & 3, 0)
        if ch & 0x0C:
            self._st4(dec, (bits >> 2) & 3, 2)
        pad = bits >> _PAD_SHIFT
        pch = ch >> _PAD_SHIFT
        if pch & _RATE_KEY and pad & _RATE_KEY:
            self.pad_rate = self.pad_rate + 1 if self.pad_rate < 2 else 0
        if pch & 0x03:
            self._pad(ra, pad & 3, 4)
        if pch & 0x0C:
            self._pad(dec, (pad >> 2) & 3, 6)

    def _st4(self, ax, lv, bit):
        ax.guide.release()               # any change ends the press held so far (a reversal too)
        d = _DIR[lv]
        if d == 0:
            return
        err = ax.guide_hold(d) if self.st4_on else C.ERR_INPUT_OFF
        if err:
            self._refuse(bit if d > 0 else bit + 1, err)

    def _pad(self, ax, lv, bit):
        d = _DIR[lv]
        if d == 0:
            ax.pad_release()
            return
        err = ax.pad_move(d, self.pad_rate) if self.pad_on else C.ERR_INPUT_OFF
        if err:
            ax.pad_release()
            self._refuse(bit if d > 0 else bit + 1, err)

    def _refuse(self, bit, err):
        self.refused = (self.refused + 1) & 0xFFFF
        self.last_refusal = (bit << 8) | err

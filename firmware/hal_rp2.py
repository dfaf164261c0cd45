"""RP2040 board HAL (Raspberry Pi Pico): builds the two axes, the RS-485 Modbus UART
and the board services from the pin table below (docs/wiring.md shows it wired).

``build(ra_profile, dec_profile, baud)`` -> ``(ra_hal, dec_hal, uart, services, safety, inputs)``
as main.py expects.  Only this file, hal_rp2_axis.py and hal_rp2_pio.py import
``machine``/``rp2``; the rest of the firmware receives what they build.
"""

import machine
from time import ticks_diff, ticks_ms

from bootcount import BOOT_COUNT_FILE  # noqa: F401  (the counter's file, for tests and tools)
from hal_rp2_axis import Debounced, IndexSensor, PioStepAxis, SsiEncoder

# GPIO numbers (docs/wiring.md).  State machines 0..3 are PIO0's.
PINS = {
    "uart_id": 0, "uart_tx": 0, "uart_rx": 1, "rs485_de": 2,
    "ra_step": 3, "ra_dir": 4, "dec_step": 5, "dec_dir": 6,
    "ra_lim_pos": 7, "ra_lim_neg": 8, "dec_lim_pos": 9, "dec_lim_neg": 10,
    "ra_alarm": 11, "dec_alarm": 13,
    "ra_ssi_spi": 0, "ra_ssi_sck": 18, "ra_ssi_data": 16,
    "dec_ssi_spi": 1, "dec_ssi_sck": 14, "dec_ssi_data": 12,
    # SSI needs no data out, but machine.SPI claims a TX pin whatever: left out, the rp2 port
    # takes its default (SPI0 -> GPIO 19, SPI1 -> GPIO 11, the RA drive alarm!).  SPI1's goes to
    # the free GPIO 15; SPI0's TX can only be GPIO 3, 7 or 19, all taken, so it is GPIO 19 and
    # given straight back to the RA index input (SsiEncoder's reclaim_mosi).
    "ra_ssi_mosi": 19, "dec_ssi_mosi": 15,        # 15 then goes on to the I/O expander's SCL
    "ra_torque_adc": 26, "dec_torque_adc": 27,
    "ra_index": 19, "dec_index": 20,            # optional PEC index sensors (None: not fitted)
    "led": 25,
    # the emergency-stop loop (normally closed to GND through an optocoupler; open or a cut wire
    # reads high through the pull-up: stop) and the drives' enable output (SON: low from reset,
    # an external pull-down keeps it low through a reset or a watchdog reboot) - docs/wiring.md
    "estop": 28, "ra_enable": 17, "dec_enable": 21,
    # the operator inputs - ST-4 guide port, hand pad - on an MCP23017 I/O expander on I2C1
    # (SDA 22, SCL 15: SPI1 claims GPIO 15 as its unused TX first, the I2C takes it over);
    # io_addr None: no expander fitted
    "io_i2c": 1, "io_sda": 22, "io_scl": 15, "io_addr": 0x20,
}

# Servo-driver timing (configurable per installation; the defaults suit common
# AC-servo pulse inputs, e.g. 500 kHz-class line receivers with >= 2.5 us pulses
# and >= 5 us direction setup).
STEP_TIMING = {"min_pulse_us": 3, "dir_setup_us": 5}
LIMIT_ASSERT_MS = 2            # a limit becomes active after 2 ms stable (stop fast)
LIMIT_RELEASE_MS = 50          # and releases only after 50 ms stable (no chatter)
WATCHDOG_MS = 2000             # machine.WDT: a hung main loop resets the board
# the main loop's wait between passes (runloop.py): on rp2 a WFE until an interrupt - a UART
# byte, the RS-485 release timer, USB - or at most 1 ms
idle = machine.idle

TORQUE_FULL_MNM = 3820         # drive torque-monitor full scale, mN*m (HANPOSE 60SS40: 3x rated 1.27 N*m)


# the timer fires this much before the last stop bit: the latency of a hard timer IRQ into its
# Python callback, measured on the emulated RP2040 with the flash timed through the XIP cache at
# 170-270 us after the end when armed for the wire time exactly (docs/rp2.md); the callback
# then polls the UART's busy flag through the rest
RS485_LEAD_US = 300


class Rs485Uart:
    """UART for Modbus RTU on an RS-485 transceiver: DE high while sending, released as soon
    as the last stop bit has left.

    The release is timed by a one-shot hard timer armed, before the bytes are handed to the
    UART, for the reply's wire time (10 bits a byte at 8N1) less RS485_LEAD_US, so the bus is
    free within a few microseconds of the last stop bit even when the end falls inside a
    control tick (a master may send its next request after the 3.5-character silence; a driver
    still on would collide with it, and on a multi-drop bus with the next board's reply). The
    lead is the hard IRQ's own latency into the Python callback, which then waits on the
    UART's busy flag (txdone); ``poll`` (a main-loop service) releases it too if the timer
    could not."""

    def __init__(self, uart_id, baud, tx, rx, de):
        self.uart = machine.UART(uart_id, baudrate=baud, bits=8, parity=None, stop=1,
                                 tx=machine.Pin(tx), rx=machine.Pin(rx), txbuf=512, rxbuf=512)
        self.de = machine.Pin(de, machine.Pin.OUT, value=0)
        self.sending = False
        self.char_us = 10_000_000 // baud + 1          # 8N1: start + 8 data + stop
        self.timer = machine.Timer()
        self._cb = self._release                      # bound once: no allocation per reply
        self.late_releases = 0                        # released by poll: the timer did not

    def any(self):
        return self.uart.any()

    def readinto(self, buf):
        return self.uart.readinto(buf)

    def write(self, buf):
        self.de.value(1)
        self.sending = True
        period = len(buf) * self.char_us - RS485_LEAD_US
        self.timer.init(mode=machine.Timer.ONE_SHOT, tick_hz=1_000_000, period=period if period > 1 else 1,
                        callback=self._cb, hard=True)
        return self.uart.write(buf)

    def _release(self, t):
        k = 0
        while not self.uart.txdone() and k < 3000:   # the lead and a character or two, then poll's turn
            k += 1
        if self.uart.txdone():
            self.de.value(0)
            self.sending = False

    def poll(self):
        if self.sending and self.uart.txdone():
            self.de.value(0)
            self.sending = False
            self.late_releases += 1

    def release(self):
        """Let go of the RS-485 bus (maintenance stop)."""
        self.de.value(0)
        self.sending = False


class WatchdogService:
    """Feeds machine.WDT from the main loop and blinks the LED (1 Hz: the loop runs)."""

    def __init__(self, timeout_ms, led_pin):
        self.wdt = machine.WDT(timeout=timeout_ms)
        self.led = machine.Pin(led_pin, machine.Pin.OUT, value=0)
        self.blink_ms = ticks_ms()
        self.led_on = 0

    def keep_fed(self, period_ms=500):
        """Feed the watchdog from a soft timer: the REPL after a maintenance stop (main.py).
        The rp2 watchdog cannot be stopped once started; a timer keeps the board alive while a
        person or mpremote works at the REPL, and machine.reset() ends it."""
        wdt = self.wdt
        self.timer = machine.Timer(period=period_ms, mode=machine.Timer.PERIODIC, callback=lambda t: wdt.feed())

    def poll(self):
        self.wdt.feed()
        now_ms = ticks_ms()
        if ticks_diff(now_ms, self.blink_ms) >= 500:
            self.blink_ms = now_ms
            self.led_on ^= 1
            self.led.value(self.led_on)


def _axis(prefix, profile, sm_step, sm_count, pins):
    lim_pos = Debounced(pins[prefix + "_lim_pos"], True, LIMIT_ASSERT_MS, LIMIT_RELEASE_MS)
    lim_neg = Debounced(pins[prefix + "_lim_neg"], True, LIMIT_ASSERT_MS, LIMIT_RELEASE_MS)
    alarm = Debounced(pins[prefix + "_alarm"], True, LIMIT_ASSERT_MS, LIMIT_RELEASE_MS)
    mosi = pins[prefix + "_ssi_mosi"]
    enc = SsiEncoder(pins[prefix + "_ssi_spi"], pins[prefix + "_ssi_sck"], pins[prefix + "_ssi_data"],
                     profile["abs_encoder_bits"], mosi=mosi,
                     reclaim_mosi=mosi in [v for k, v in pins.items() if k != prefix + "_ssi_mosi"])
    adc = machine.ADC(pins[prefix + "_torque_adc"])
    idx_pin = pins.get(prefix + "_index")
    index = IndexSensor(idx_pin) if idx_pin is not None else None
    return PioStepAxis(sm_step, sm_count, pins[prefix + "_step"], pins[prefix + "_dir"],
                       profile["tick_ms"] * 1000, profile["pulse_max_hz"],
                       STEP_TIMING["min_pulse_us"], STEP_TIMING["dir_setup_us"], False,
                       lim_pos, lim_neg, alarm, enc, adc, TORQUE_FULL_MNM, index)


def boot_id(fs=None):
    """A number that changes at every power-up (bootcount.py): the ring oscillator's noise
    (os.urandom) mixed with a power-up counter kept in the flash filesystem."""
    import os
    from bootcount import next_boot_id
    if fs is None:
        from config_store import FileFs
        fs = FileFs()
    return next_boot_id(fs, os.urandom(4))


ESTOP_ASSERT_MS = 1            # an opened loop is believed after 1 ms stable (within one tick)
ESTOP_RELEASE_MS = 200         # a closed one only after 200 ms stable (a bouncing contact)


class Safety:
    """The board's safety I/O for mount.py: the emergency-stop loop, debounced like the limits
    (a cut wire or a lost optocoupler supply reads 'open': fail safe), and the drives' enable
    outputs (one a drive: SON), low until the firmware's first tick turns them on."""

    def __init__(self, pins=PINS):
        self.loop = Debounced(pins["estop"], True, ESTOP_ASSERT_MS, ESTOP_RELEASE_MS, machine.Pin.PULL_UP)
        self.enables = (machine.Pin(pins["ra_enable"], machine.Pin.OUT, value=0),
                        machine.Pin(pins["dec_enable"], machine.Pin.OUT, value=0))

    def estop_open(self):
        return self.loop.active()

    def drive(self, axis, on):
        self.enables[axis].value(1 if on else 0)


# MCP23017 registers, IOCON.BANK = 0 (its reset state; datasheet DS20001952C table 3-5)
_MCP_IODIRA = 0x00
_MCP_GPPUA = 0x0C
_MCP_GPIOA = 0x12
IO_I2C_HZ = 400000             # the MCP23017's fast mode: a 2-byte read is ~115 us of bus time
IO_I2C_TIMEOUT_US = 2000       # a stuck bus costs the tick at most this (then: unreachable)
IO_RETRY_TICKS = 100           # an expander that did not answer is tried again once a second


class Mcp23017:
    """A lean MCP23017 driver: all 16 pins inputs with their pull-ups, read as GPIOA and GPIOB in
    one sequential 2-byte read into a buffer made once (no allocation while it answers)."""

    def __init__(self, i2c, addr):
        self.i2c = i2c
        self.addr = addr
        self.buf = bytearray(2)
        self.cfg = bytearray(b"\xff\xff")
        self.ok = False
        self.wait = 0

    def setup(self):
        """IODIR all inputs (the reset value, written again after a brown-out of the expander
        alone) and GPPU all on: True if the expander acknowledged."""
        try:
            self.i2c.writeto_mem(self.addr, _MCP_IODIRA, self.cfg)
            self.i2c.writeto_mem(self.addr, _MCP_GPPUA, self.cfg)
        except OSError:
            return False
        return True

    def read(self):
        """The 16 pin levels (GPB7..GPA0), or -1 while it does not answer."""
        if not self.ok:
            if self.wait > 0:
                self.wait -= 1
                return -1
            self.ok = self.setup()
            if not self.ok:
                self.wait = IO_RETRY_TICKS
                return -1
        try:
            self.i2c.readfrom_mem_into(self.addr, _MCP_GPIOA, self.buf)
        except OSError:
            self.ok = False
            return -1
        b = self.buf
        return b[0] | (b[1] << 8)


class OperatorIo:
    """The ST-4 guide port and the hand pad for mount.py (guide/inputs.py), on the expander:
    GPA0-3 ST-4 RA+ RA- Dec+ Dec-, GPA4-7 hand pad W E N S, GPB0 its rate key, every one active
    low (an ST-4 optocoupler or a key pulls the pin to GND against its pull-up)."""

    def __init__(self, pins=PINS):
        i2c = machine.I2C(pins["io_i2c"], scl=machine.Pin(pins["io_scl"]), sda=machine.Pin(pins["io_sda"]),
                          freq=IO_I2C_HZ, timeout=IO_I2C_TIMEOUT_US)
        self.exp = Mcp23017(i2c, pins["io_addr"])

    def read(self):
        v = self.exp.read()
        if v < 0:
            return -1
        return ~v & 0x1FF


def build(ra_profile, dec_profile, baud, pins=PINS):
    """(ra, dec, uart, services, safety, inputs): the axes' HALs, the Modbus UART, the loop's
    services, the safety I/O and the operator inputs (None: no expander), every pin as
    docs/wiring.md's table has it.  The axes first: SPI1 must claim GPIO 15 before the I2C."""
    ra = _axis("ra", ra_profile, 0, 1, pins)
    dec = _axis("dec", dec_profile, 2, 3, pins)
    uart = Rs485Uart(pins["uart_id"], baud, pins["uart_tx"], pins["uart_rx"], pins["rs485_de"])
    services = (uart, WatchdogService(WATCHDOG_MS, pins["led"]))
    safety = Safety(pins)
    inputs = OperatorIo(pins) if pins.get("io_addr") is not None else None
    return ra, dec, uart, services, safety, inputs

# lane: cpython
"""A stand-in for MicroPython's ``machine`` module on an RP2040, backed by pio_emu:
pins are the emulator's GPIO levels, ``mem32`` writes to SMx_INSTR execute on the
emulated state machines, and UART/SPI/ADC/WDT record what the HAL configures.
``reset()`` gives every test a fresh board."""

import pio_emu

PIO_BASES = {0x50200000: 0, 0x50300000: 4}
SYS_HZ = 125_000_000


# Each GPIO's function select (the RP2040's FUNCSEL), as the rp2 port sets it: "SIO" when a Pin
# is initialised with a mode, "UART"/"SPI" when a peripheral claims it - its *default* pins too
# when a pin argument is left out (ports/rp2/machine_spi.c, machine_uart.c) -, "PIO0"/"PIO1" for
# a state machine's out/set/side-set pins, "ADC" for an analog input.
FUNCTIONS = {}
SPI_DEFAULT_PINS = {0: {"sck": 18, "mosi": 19, "miso": 16}, 1: {"sck": 10, "mosi": 11, "miso": 8}}
UART_DEFAULT_PINS = {0: {"tx": 0, "rx": 1}, 1: {"tx": 4, "rx": 5}}


def reset():
    FUNCTIONS.clear()
    Pin.registry = {}
    UART.instances = []
    SPI.instances = {}
    I2C.instances = {}
    ADC.values = {}
    WDT.instances = []
    Timer.instances = []
    mem32.writes = []
    idle.calls = 0


def freq(hz=None):
    return SYS_HZ


def idle():
    """machine.idle() on rp2: WFE until an interrupt or at most 1 ms (MICROPY_INTERNAL_WFE(1));
    here always the whole 1 ms, the longest a wait can take."""
    pio_emu.current().run_us(1000)
    idle.calls += 1


idle.calls = 0


class Pin:
    IN, OUT, OPEN_DRAIN = 0, 1, 2
    PULL_UP, PULL_DOWN = 1, 2
    registry = {}

    def __init__(self, pin_id, mode=-1, pull=None, value=None):
        self.id, self.mode, self.pull = pin_id, mode, pull
        if mode != -1:                       # initialised: the pin is software's (SIO) again
            FUNCTIONS[pin_id] = "SIO"
            Pin.registry[pin_id] = self
        elif pin_id not in Pin.registry:
            Pin.registry[pin_id] = self
        if value is not None:
            self.value(value)

    def value(self, v=None):
        emu = pio_emu.current()
        if v is None:
            return emu.level[self.id]
        emu.set_pin(self.id, 1 if v else 0)

    __call__ = value


class _Mem32:
    writes = []

    def __setitem__(self, addr, value):
        self.writes.append((addr, value))
        for base, first in PIO_BASES.items():
            off = addr - base - 0x0D8
            if 0 <= off < 4 * 0x18 and off % 0x18 == 0:
                pio_emu.current().sms[first + off // 0x18].exec_now(value)
                return
        raise ValueError(f"mem32 write to {addr:#x}: not an SMx_INSTR register")

    def __getitem__(self, addr):
        raise NotImplementedError


mem32 = _Mem32()


class UART:
    instances = []

    def __init__(self, uart_id, baudrate=9600, bits=8, parity=None, stop=1, tx=None, rx=None,
                 txbuf=None, rxbuf=None):
        self.cfg = dict(id=uart_id, baudrate=baudrate, bits=bits, parity=parity, stop=stop,
                        tx=tx.id if tx else None, rx=rx.id if rx else None, txbuf=txbuf, rxbuf=rxbuf)
        for role, p in (("tx", tx), ("rx", rx)):
            FUNCTIONS[p.id if p else UART_DEFAULT_PINS[uart_id][role]] = "UART"
        self.inbox = bytearray()
        self.sent = []
        self.busy_until_t = 0
        UART.instances.append(self)

    def feed(self, data):
        self.inbox.extend(data)

    def any(self):
        return len(self.inbox)

    def readinto(self, buf):
        k = min(len(buf), len(self.inbox))
        buf[:k] = self.inbox[:k]
        del self.inbox[:k]
        return k

    def write(self, buf):
        emu = pio_emu.current()
        self.sent.append(bytes(buf))
        bits = len(buf) * (2 + self.cfg["bits"] + self.cfg["stop"] - 1)
        self.busy_until_t = max(self.busy_until_t, emu.t) + emu.us_to_t(bits * 1_000_000 // self.cfg["baudrate"])
        return len(buf)

    def txdone(self):
        """The UART's busy flag; reading it while busy takes a microsecond (a polling loop's pass)."""
        emu = pio_emu.current()
        if emu.t < self.busy_until_t:
            emu.run_us(1)
        return emu.t >= self.busy_until_t


class SPI:
    instances = {}

    def __init__(self, spi_id, baudrate=1_000_000, polarity=0, phase=0, bits=8, sck=None, miso=None, mosi=None):
        self.cfg = dict(id=spi_id, baudrate=baudrate, polarity=polarity, phase=phase, bits=bits,
                        sck=sck.id if sck else None, miso=miso.id if miso else None,
                        mosi=mosi.id if mosi else None)
        for role, p in (("sck", sck), ("mosi", mosi), ("miso", miso)):
            FUNCTIONS[p.id if p else SPI_DEFAULT_PINS[spi_id][role]] = "SPI"
        self.stream = lambda nbits: [0] * nbits     # the device: returns the bits it clocks out
        SPI.instances[spi_id] = self

    def readinto(self, buf, write=0):
        bits = self.stream(8 * len(buf))
        for i in range(len(buf)):
            v = 0
            for b in bits[8 * i:8 * i + 8]:
                v = (v << 1) | b
            buf[i] = v


class I2C:
    """machine.I2C with devices attached by address (``devices[addr]``: read(reg, n) -> bytes,
    write(reg, data)); a missing device NACKs as the rp2 port reports it: OSError(ENODEV)."""
    instances = {}

    def __init__(self, i2c_id, scl=None, sda=None, freq=400000, timeout=50000):
        self.cfg = dict(id=i2c_id, scl=scl.id, sda=sda.id, freq=freq, timeout=timeout)
        FUNCTIONS[scl.id] = FUNCTIONS[sda.id] = "I2C"
        self.devices = {}
        I2C.instances[i2c_id] = self

    def _dev(self, addr):
        dev = self.devices.get(addr)
        if dev is None:
            raise OSError(19)
        return dev

    def writeto_mem(self, addr, reg, buf):
        self._dev(addr).write(reg, bytes(buf))

    def readfrom_mem_into(self, addr, reg, buf):
        data = self._dev(addr).read(reg, len(buf))
        for i, b in enumerate(data):
            buf[i] = b


class Mcp23017:
    """The expander as its datasheet has it, IOCON.BANK = 0: registers from 0x00, sequential
    access, GPIOA/GPIOB (0x12/0x13) read the pins; ``low`` is the pins pulled to GND outside."""

    def __init__(self):
        self.regs = bytearray(0x16)
        self.regs[0] = self.regs[1] = 0xFF          # IODIR: inputs after reset
        self.low = 0

    def write(self, reg, data):
        for i, b in enumerate(data):
            self.regs[reg + i] = b

    def read(self, reg, n):
        out = []
        for r in range(reg, reg + n):
            if r in (0x12, 0x13):
                port = r - 0x12
                pull = self.regs[0x0C + port]
                low = (self.low >> (8 * port)) & 0xFF
                out.append(pull & ~low & 0xFF)      # pulled up unless held low (floating reads 0)
            else:
                out.append(self.regs[r])
        return bytes(out)


class ADC:
    values = {}

    def __init__(self, pin):
        self.pin = pin if isinstance(pin, int) else pin.id
        FUNCTIONS[self.pin] = "ADC"

    def read_u16(self):
        return ADC.values.get(self.pin, 32768)


class Timer:
    """machine.Timer: init() records the request; fire() runs the callback (a test calls it when
    the emulated time has reached ``due_t``)."""
    PERIODIC, ONE_SHOT = 1, 0
    instances = []

    def __init__(self, id=-1, **kw):
        self.period = self.mode = self.callback = None
        self.tick_hz, self.hard, self.due_t = 1000, False, None
        Timer.instances.append(self)
        if kw:
            self.init(**kw)

    def init(self, mode=1, period=-1, tick_hz=1000, callback=None, hard=False, freq=None):
        self.mode, self.period, self.tick_hz, self.callback, self.hard = mode, period, tick_hz, callback, hard
        emu = pio_emu.current()
        self.due_t = emu.t + emu.us_to_t(period * 1_000_000 // tick_hz)

    def fire(self):
        self.callback(self)


class WDT:
    instances = []

    def __init__(self, id=0, timeout=5000):
        self.timeout = timeout
        self.feeds = 0
        WDT.instances.append(self)

    def feed(self):
        self.feeds += 1

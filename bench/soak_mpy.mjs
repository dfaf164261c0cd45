// Firmware soak under MicroPython 1.27 (WebAssembly port): the mount tracking with the
// encoder watch armed and a guide pulse every 6 s, the Modbus link answering a status read
// every 10 ticks, for N simulated minutes (argument, default 10); prints every byte the
// ticks and the link allocated over the run, and the heap before and after.
// (The heap figures are exact; the wasm interpreter's speed is not an RP2040's.)
import { loadFirmware } from "./mpy_board.mjs";
const minutes = Number(process.argv[2] || 10);
const mp = await loadFirmware();
try {
mp.runPython(`
import sys, gc, micropython
sys.path[:0] = ['/fw', '/tests']
import regmap as R
from modbus.crc import crc16
from fw_fakes import make_link, step
m, link, uart0, clock, hals = make_link()
m.set_ut1(9843, 64800000, 122457600)
m.set_tracking(True)
dec = m.dec
dec.enc_watch = True
x = hals[1].count() + dec.x_offset
code = 0
while dec.calib.code_to_x_small(code + 1) <= x:
    code += 1
hals[1].code = code
req = bytearray([1, 4, 0, 0, 0, R.STATUS_COUNT])
c = crc16(req, 6)
req.append(c & 0xFF); req.append(c >> 8)

class Uart:                      # allocation-free: replays the request, counts the replies
    def __init__(self, req):
        self.req = req
        self.pending = 0
        self.writes = 0
        self.nbytes = 0
    def any(self):
        return self.pending
    def readinto(self, buf):
        n = self.pending
        for i in range(n):
            buf[i] = self.req[i]
        self.pending = 0
        return n
    def write(self, buf):
        self.writes += 1
        self.nbytes += len(buf)
        return len(buf)

uart = Uart(req)
link.slave.uart = uart
ticks = ${minutes} * 6000
n_req = len(req)
gc.collect()
used0 = gc.mem_alloc()
print('heap before: %d bytes used, %d free' % (used0, gc.mem_free()))
# This port's gc does not reclaim during one runPython call, so gc.mem_alloc() only grows:
# its growth over the run is every byte allocated.  The guide-pulse commands (commands may
# allocate; the tick and the link may not) are measured apart and taken out.
cmd_bytes = 0
k = 0
while k < ticks:                 # (a for loop allocates its iterator)
    step(m, clock, hals, 1)
    if k % 10 == 0:
        uart.pending = n_req
        link.poll()
        clock.advance(2000)
        link.poll()
    if k % 600 == 0:
        a = gc.mem_alloc()
        m.pulse_guide(3 if (k // 600) % 2 else 2, 200)
        cmd_bytes += gc.mem_alloc() - a
    k += 1
grown = gc.mem_alloc() - used0 - cmd_bytes
print('after %d simulated minutes (%d ticks, %d status replies, %d guide pulses): the ticks and the '
      'link allocated %d bytes (the guide commands %d); heap %d bytes used, %d free; RA %s, X_d %d'
      % (${minutes}, ticks, uart.writes, ticks // 600, grown, cmd_bytes, gc.mem_alloc(), gc.mem_free(),
         ('tracking' if m.ra.mode == 4 else 'mode %d' % m.ra.mode), m.ra.xd))
`);
} catch (e) {
  console.log("MicroPython error: " + String(e.message || e).slice(-1500));
  process.exit(1);
}

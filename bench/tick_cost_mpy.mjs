// Firmware control tick under MicroPython 1.27 (WebAssembly port): time and heap per tick.
// A wasm interpreter on a PC is not an RP2040: the figure is a relative one
// (bytecode count), to compare changes; the heap figure is exact.
import { loadFirmware } from "./mpy_board.mjs";
const mp = await loadFirmware();
mp.runPython(`
import sys, gc, time
sys.path[:0] = ['/fw', '/tests']
from fw_fakes import FakeClock, make_mount, step
m, rh, dh = make_mount()
c = FakeClock()
m.tick(c.now)
m.set_tracking(True)
hals = (rh, dh)
step(m, c, hals, 100)
n = 5000
gc.collect(); a0 = gc.mem_alloc(); t0 = time.ticks_us()
step(m, c, hals, n)
dt = time.ticks_diff(time.ticks_us(), t0)
print('MicroPython %s (wasm): %d us per tick incl. fake hardware, heap growth %d bytes over %d ticks'
      % (sys.version.split(';')[1].split()[1], dt // n, gc.mem_alloc() - a0, n))
`);

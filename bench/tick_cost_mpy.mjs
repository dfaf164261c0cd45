// Firmware control tick under MicroPython 1.27 (WebAssembly port): time and heap per tick.
// A wasm interpreter on a PC is not an RP2040: the figure is a relative one
// (bytecode count), to compare changes; the heap figure is exact.
import { loadMicroPython } from "@micropython/micropython-webassembly-pyscript";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
const mp = await loadMicroPython({ stdout: (t) => process.stdout.write(t + "\n") });
function cp(src, dst) {
  for (const e of fs.readdirSync(src, { withFileTypes: true })) {
    const s = path.join(src, e.name), d = dst + "/" + e.name;
    if (e.isDirectory()) { if (e.name !== "__pycache__") { try { mp.FS.mkdir(d); } catch (x) {} cp(s, d); } }
    else if (e.name.endsWith(".py")) mp.FS.writeFile(d, fs.readFileSync(s));
  }
}
mp.FS.mkdir("/fw"); mp.FS.mkdir("/tests");
cp(path.join(root, "firmware"), "/fw"); cp(path.join(root, "tests", "firmware"), "/tests");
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

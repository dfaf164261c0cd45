# Runs ON the (emulated) board, at the REPL after the firmware's maintenance stop (mpremote run):
# the control tick's cost in each mode, the heap it allocates, and a status read's cost.
# Printed as "mode name: mean_us max_us alloc_bytes ticks" lines for bench/rp2_tick.py.
import gc
import time
from array import array

from config_store import ConfigStore, FileFs
import regmap as R

store = ConfigStore(FileFs())
ra_p, dec_p = store.load()
fast = {"calib_mdeg_s": 500, "accel_mdeg_s2": 2000}
if any(ra_p[k] != v or dec_p[k] != v for k, v in fast.items()):
    ra_p.update(fast)
    dec_p.update(fast)
    store.save(ra_p, dec_p)             # short calibration and slews: the bench's own settings

import main as M  # noqa: E402  (after the sys.path set-up above)

loop = M.main(5)                        # the firmware's own stack, built as at boot
mount = loop.mount
link = loop.services[0]
T = time.ticks_us
D = time.ticks_diff
cost = array("i", [0] * 512)
state = [0]
real_tick = mount.tick


def timed_tick(now):
    t0 = T()
    real_tick(now)
    i = state[0]
    if i < 512:
        cost[i] = D(T(), t0)
        state[0] = i + 1


mount.tick = timed_tick


def run(name, ticks, until=None):
    gc.collect()
    state[0] = 0
    f0 = gc.mem_free()
    while state[0] < ticks:
        loop.poll()
        if until is not None and until():
            break
    n = state[0]
    alloc = f0 - gc.mem_free()
    if n:
        print("mode %s: %d %d %d %d" % (name, sum(cost[:n]) // n, max(cost[:n]), alloc, n))


def moving(ax):
    return ax.mode in (1, 3, 6)         # calibrating, slewing, stopping


run("uncalibrated", 100)
mount.calibrate()
run("calibration", 300, lambda: not moving(mount.ra) and not moving(mount.dec))
while moving(mount.ra) or moving(mount.dec):
    loop.poll()
run("idle", 100)
mount.goto_axes(mount.ra.x + 40000, mount.dec.x - 40000, False)
run("slewing", 150)
while moving(mount.ra) or moving(mount.dec):
    loop.poll()
mount.set_tracking(True)
for _ in range(50):
    loop.poll()
run("tracking", 300)
mount.pulse_axis(0, 0, 1, 5000)
mount.pulse_axis(1, 0, 1, 5000)
run("guiding", 300)

bank = link.bank
from modbus.crc import crc16  # noqa: E402  (after the sys.path set-up above)

buf = bytearray(200)
rbuf = bytearray(5 + 2 * R.STATUS_COUNT)
gc.collect()
f0 = gc.mem_free()
t0 = T()
bank._fill_status()
t1 = T()
crc16(buf, 179)
t2 = T()
a_fill = f0 - gc.mem_free()
gc.collect()
f0 = gc.mem_free()
t3 = T()
bank.read_regs(True, 0, R.STATUS_COUNT, rbuf, 3)       # the whole register read: the fill and the copy
t4 = T()
print("status fill_us %d crc179_us %d alloc %d" % (D(t1, t0), D(t2, t1), a_fill))
print("status read_regs_us %d alloc %d" % (D(t4, t3), f0 - gc.mem_free()))
print("overruns %d late_max_us %d" % (loop.overruns, loop.max_late_us))
gc.collect()
print("heap free %d of %d B" % (gc.mem_free(), gc.mem_free() + gc.mem_alloc()))

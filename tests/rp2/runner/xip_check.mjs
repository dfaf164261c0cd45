// The XIP cache model's own checks (run by tests/rp2/test_xip_model.py): prints one JSON line of
// figures for the test to assert on.
import { XipCache, MISS_CYCLES, XIP_BASE } from './xip.mjs';

function loop(cache, base, bytes, passes) {
  // a straight-line loop body: 16-bit instruction fetches one after the other
  const out = [];
  for (let p = 0; p < passes; p++) {
    const m0 = cache.stats.misses, c0 = cache.stats.extra_cycles;
    for (let a = 0; a < bytes; a += 2) cache.access(base + a);
    out.push({ misses: cache.stats.misses - m0, extra_cycles: cache.stats.extra_cycles - c0 });
  }
  return out;
}

const r = { miss_cycles: MISS_CYCLES };
r.fits_4k = loop(new XipCache(), XIP_BASE + 0x20000, 4096, 2);
r.fits_16k = loop(new XipCache(), XIP_BASE, 16384, 3);
r.over_20k = loop(new XipCache(), XIP_BASE, 20480, 3);
// the no-allocate alias looks up but does not fill; the no-cache alias always goes to the flash
const c = new XipCache();
r.noalloc = loop(c, 0x11000000, 1024, 2);
r.then_alloc = loop(c, XIP_BASE, 1024, 1);
r.noalloc_after = loop(c, 0x11000000, 1024, 1);
const u = new XipCache();
r.nocache = loop(u, 0x12000000, 1024, 2);
r.nocache_noalloc = loop(u, 0x13000000, 1024, 1);
r.nocache_stats = { ...u.stats };
const f = new XipCache();
loop(f, XIP_BASE, 1024, 1);
f.flush();
r.after_flush = loop(f, XIP_BASE, 1024, 1);
console.log(JSON.stringify(r));

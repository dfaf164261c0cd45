// The RP2040's XIP flash cache as a timing model for rp2040js (which charges every flash access
// one cycle, as if flash were SRAM).
//
// RP2040 datasheet 2.6.3 "Flash" / 2.6.3.1 "XIP Cache": 16 kB, two-way set-associative, 8-byte
// (64-bit) lines; a hit costs what an SRAM access costs, a miss makes the XIP block fetch the
// whole line from the QSPI flash through the SSI. The four aliases of the flash window
// (datasheet table 2.6.3 "XIP address aliases"):
//   0x10000000 XIP           cached, allocating
//   0x11000000 XIP_NOALLOC   cached, a miss does not allocate
//   0x12000000 XIP_NOCACHE   bypasses the cache: every access goes to the flash
//   0x13000000 XIP_NOCACHE_NOALLOC  the same
//
// The cost of a miss is the SSI transfer MicroPython's boot2 (pico-sdk boot2_w25q080.S, the
// RPI_PICO board's W25Q16JV) sets up: quad-I/O fast read (0xEB) in continuous-read mode, so no
// command byte - 24 address bits on four lines (6 SCK), the mode byte (2 SCK), 4 dummy clocks
// and 64 data bits on four lines (16 SCK): 28 SCK at PICO_FLASH_SPI_CLKDIV 2, i.e. 56 system
// clocks at 125 MHz, plus the one cycle rp2040js already charges. (A measurement on hardware,
// oberon-rtk.org "Flash Memory": about 400 ns per uncached load at 125 MHz, 50 cycles.)
// The datasheet does not say which way a miss evicts: this model replaces the way used least
// recently (one bit per set), which a loop that fits the cache cannot tell from any other choice.

export const XIP_BASE = 0x10000000;
export const XIP_CACHE_BYTES = 16 * 1024;
export const XIP_LINE_BYTES = 8;
export const XIP_WAYS = 2;
export const XIP_SETS = XIP_CACHE_BYTES / (XIP_LINE_BYTES * XIP_WAYS); // 1024
export const SSI_CLKDIV = 2;
export const MISS_SCK = 6 + 2 + 4 + 16; // address, mode, dummy, 64 data bits, all on four lines
export const MISS_CYCLES = MISS_SCK * SSI_CLKDIV; // extra system clocks of a miss (56)

export class XipCache {
  constructor(missCycles = MISS_CYCLES) {
    this.missCycles = missCycles;
    this.tags = new Int32Array(XIP_SETS * XIP_WAYS).fill(-1);
    this.lru = new Uint8Array(XIP_SETS); // the way to replace next
    this.pending = 0; // extra cycles not yet charged to the core
    this.stats = { accesses: 0, hits: 0, misses: 0, uncached: 0, extra_cycles: 0 };
  }

  flush() {
    this.tags.fill(-1);
  }

  // One flash access at a bus address (0x10000000..0x13ffffff); returns the extra cycles.
  access(address) {
    const alias = (address >>> 24) & 0x3;
    const offset = address & 0xffffff;
    const st = this.stats;
    st.accesses++;
    if (alias >= 2) { // no cache: a line fetch every time
      st.uncached++;
      return this.charge(this.missCycles);
    }
    const line = offset >>> 3;
    const set = line & (XIP_SETS - 1);
    const tag = line >>> 10;
    const i = set * XIP_WAYS;
    if (this.tags[i] === tag) { this.lru[set] = 1; st.hits++; return 0; }
    if (this.tags[i + 1] === tag) { this.lru[set] = 0; st.hits++; return 0; }
    st.misses++;
    if (alias === 0) { // allocate in the way used least recently
      const way = this.lru[set];
      this.tags[i + way] = tag;
      this.lru[set] = way ^ 1;
    }
    return this.charge(this.missCycles);
  }

  charge(cycles) {
    this.pending += cycles;
    this.stats.extra_cycles += cycles;
    return cycles;
  }

  // The extra cycles since the last call (the runner adds them to the instruction's own).
  take() {
    const c = this.pending;
    this.pending = 0;
    return c;
  }

  hitRate() {
    const cached = this.stats.accesses - this.stats.uncached;
    return cached ? this.stats.hits / cached : 1;
  }

  resetStats() {
    for (const k in this.stats) this.stats[k] = 0;
  }
}

// Wrap an rp2040js RP2040's read functions so that every flash read (an instruction fetch, a
// literal pool load, MicroPython's frozen bytecode and tables) goes through the cache.
export function attachXip(mcu, cache) {
  const FLASH_END = XIP_BASE + 0x04000000; // the four aliases
  const r32 = mcu.readUint32.bind(mcu);
  const r16 = mcu.readUint16.bind(mcu);
  const r8 = mcu.readUint8.bind(mcu);
  const inFlash = (a) => (a >>> 0) >= XIP_BASE && (a >>> 0) < FLASH_END;
  mcu.readUint32 = (a) => { if (inFlash(a)) cache.access(a >>> 0); return r32(a); };
  mcu.readUint16 = (a) => {
    if (inFlash(a)) { cache.access(a >>> 0); a >>>= 0; return a < XIP_BASE + mcu.flash.length ? r16(a) : (r32(a & ~3) >>> ((a & 2) * 8)) & 0xffff; }
    return r16(a);
  };
  mcu.readUint8 = (a) => {
    if (inFlash(a)) { cache.access(a >>> 0); a >>>= 0; return a < XIP_BASE + mcu.flash.length ? r8(a) : (r32(a & ~3) >>> ((a & 3) * 8)) & 0xff; }
    return r8(a);
  };
}

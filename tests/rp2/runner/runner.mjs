// rp2040js runner for a MicroPython RPI_PICO build (skyaxis firmware check).
// Carried from ../shared/rp2040/runner (the emulator gaps it fixes are listed there and below);
// changed here: the 'uart' op also returns the emulated time (ns) at its end; the runner exits
// when its stdin closes (the harness gone); an empty host side NAKs a USB OUT transfer instead
// of completing it with zero bytes (the interrupt storm that kept the core from sleeping); the
// PIO state machines advance together in 1 us steps while the core sleeps; 'core_stats' says
// how much of the emulated time the core slept.
//
//   node runner.mjs --uf2 firmware.uf2 [--fs littlefs.img] [--flash-out flash.bin]
//                   [--ctl-port 7777] [--log events.log]
//
// * USB CDC (the MicroPython REPL) <-> this process's stdin/stdout (raw bytes):
//   pty_bridge.py puts that on a pseudo-terminal for mpremote.
// * PIO state machines are clocked from the emulated system clock (125 MHz),
//   honouring each SM's CLKDIV (stock rp2040js free-runs PIO on a JS timer,
//   1000 steps per macrotask, ignoring CLKDIV).
// * GPIO pads loop their driven output back to their input (as real pads do;
//   stock rp2040js does not), so a PIO program can watch its own output pin.
// * Flash erase/program: the bootrom's flash_range_erase / flash_range_program
//   are intercepted and applied to the flash array (rp2040js does not emulate
//   the QSPI flash commands), so littlefs writes (mpremote fs cp) persist.
// * Watchdog / machine.reset(): a fresh RP2040 is booted with the same flash.
// * UART0 (GPIO0/1): bytes are fed and timed at the UART's baud rate in
//   emulated time; TX bytes are timestamped.
// * SPI0/SPI1: an SSI absolute-encoder model (Gray code) driven by the
//   counted step pulses, optional (control op "encoder").
// * Step pins: every STEP rising edge on GPIO3 (RA) and GPIO5 (Dec) is
//   counted, signed by the DIR pin (GPIO4 / GPIO6), with emulated timestamps.
// * Flash timing: every flash access goes through a model of the XIP cache (xip.mjs: 16 kB,
//   two-way, 8-byte lines, a miss 56 extra cycles of QSPI transfer); --no-xip charges one cycle
//   per flash access as stock rp2040js does. Control op 'xip' reads (and resets) its counts.
// * A JSON-lines control server on 127.0.0.1:<ctl-port>.
import fs from 'fs';
import net from 'net';
import { Simulator, USBCDC, GPIOPinState, ConsoleLogger, LogLevel } from 'rp2040js';
import { decodeBlock } from 'uf2';
import { bootromB1 } from './bootrom.mjs';
import { XipCache, attachXip } from './xip.mjs';

const args = {};
for (let i = 2; i < process.argv.length; i++) {
  const a = process.argv[i];
  if (a.startsWith('--')) {
    const k = a.slice(2);
    const v = process.argv[i + 1] && !process.argv[i + 1].startsWith('--') ? process.argv[++i] : true;
    args[k] = v;
  }
}
const FLASH_START = 0x10000000;
const FS_OFFSET = 0xa0000; // RPI_PICO: 2 MiB flash, 1408 KiB littlefs at the end
const CYCLE_NS = 8; // 125 MHz
const PIO_STEP_NS = 1000; // while the core sleeps: a counter SM sees each level of a >= 2 us pulse
const cdcLog = args['cdc-log'] ? fs.createWriteStream(args['cdc-log'], { flags: 'a' }) : null;
const logStream = args.log ? fs.createWriteStream(args.log, { flags: 'a' }) : null;
function log(...a) {
  const s = `[t=${(emuNanos() / 1e6).toFixed(3)}ms] ` + a.join(' ');
  if (logStream) logStream.write(s + '\n');
  else process.stderr.write(s + '\n');
}

// ---------------- flash image (persists across emulated resets) ----------------
let flash = new Uint8Array(2 * 1024 * 1024).fill(0xff);
function loadUF2(filename) {
  const buf = fs.readFileSync(filename);
  for (let off = 0; off + 512 <= buf.length; off += 512) {
    const block = decodeBlock(buf.subarray(off, off + 512));
    flash.set(block.payload, block.flashAddress - FLASH_START);
  }
}
loadUF2(args.uf2 || 'firmware.uf2');
if (args['flash-image']) {
  const img = fs.readFileSync(args['flash-image']);
  flash.set(img.subarray(0, flash.length), 0);
}
if (args.fs) {
  const img = fs.readFileSync(args.fs);
  flash.set(img, FS_OFFSET);
}

// ---------------- the board ----------------
let sim, mcu, clock, cdc;
let cdcPendingRead = null;     // an armed OUT buffer waiting for the host's next bytes
let timeBase = 0; // emulated ns of earlier boots
let boots = 0;
let rebootPending = false;
let romErase = -1, romProgram = -1;
function emuNanos() { return timeBase + (clock ? clock.nanos : 0); }
const xip = args['no-xip'] ? null : new XipCache(args['xip-miss-cycles'] ? Number(args['xip-miss-cycles']) : undefined);

function romFunc(c1, c2) {
  const b = new Uint8Array(bootromB1.buffer);
  const rd16 = (a) => b[a] | (b[a + 1] << 8);
  let p = rd16(0x14);
  const code = c1.charCodeAt(0) | (c2.charCodeAt(0) << 8);
  for (;;) {
    const c = rd16(p);
    if (!c) return -1;
    if (c === code) return rd16(p + 2) & ~1;
    p += 4;
  }
}
romErase = romFunc('R', 'E');
romProgram = romFunc('R', 'P');

// step counting state (kept across resets)
const axes = {
  ra: { step: 3, dir: 4, rises: 0, net: 0, first: null, last: null, times: [] },
  dec: { step: 5, dir: 6, rises: 0, net: 0, first: null, last: null, times: [] },
};
const MAX_TIMES = 200000;
// external input levels we drive (pin -> bool); default low (limits closed, no alarm); --low
// PIN,PIN... holds pins low from power-up against their pull-ups (the board's wiring: a closed
// emergency-stop loop pulls GPIO 28 down through its optocoupler)
const extInputs = new Map();
for (const p of String(args.low || '').split(',').filter((x) => x !== '')) extInputs.set(Number(p), false);
// pin change trace (pins -> count of changes)
const pinChanges = new Array(30).fill(0);
const traced = new Set([2, 25]);
const pinTrace = [];

// UART0
const uartTx = []; // {t, b}
const uartRxQueue = [];
let uartRxBusy = false;
let uartBaud = 115200;

// encoders: per SPI bus
const encoders = [null, null];

// the MCP23017 I/O expander on I2C1 (docs/wiring.md: the ST-4 port and the hand pad), as its
// datasheet has it with IOCON.BANK = 0: a register pointer set by the first byte written,
// sequential reads and writes; GPIOA/GPIOB (0x12/0x13) read each input pin pulled up (GPPU)
// unless held low outside (op 'expander': low = the pins held low, for_us = for that long, then
// `then`; present = false: no answer).
// Kept across a reset of the RP2040: the expander has its own power-on reset.
const expander = { addr: 0x20, present: true, regs: new Uint8Array(0x16), ptr: 0, first: false, low: 0, reads: 0,
  pressedNs: null, releasedNs: null };
expander.regs[0] = expander.regs[1] = 0xff;
function attachExpander(i2c) {
  const e = expander;
  i2c.onStart = () => i2c.completeStart();
  i2c.onConnect = (addr, mode) => {
    e.first = mode === 0; // I2CMode.Write: the next byte is the register pointer
    i2c.completeConnect(e.present && addr === e.addr);
  };
  i2c.onWriteByte = (v) => {
    if (e.first) { e.ptr = v % 0x16; e.first = false; } else { e.regs[e.ptr] = v; e.ptr = (e.ptr + 1) % 0x16; }
    i2c.completeWrite(true);
  };
  i2c.onReadByte = () => {
    const r = e.ptr;
    let v = e.regs[r];
    if (r === 0x12 || r === 0x13) {
      const port = r - 0x12;
      v = e.regs[0x0c + port] & ~(e.low >> (8 * port)) & 0xff;
      e.reads++;
    }
    e.ptr = (r + 1) % 0x16;
    i2c.completeRead(v);
  };
  i2c.onStop = () => i2c.completeStop();
}

// USB CDC input queue (stdin -> device)
const cdcQueue = [];
let cdcConnected = false;

let lastMemLog = 0;
setInterval(() => {
  const m = process.memoryUsage();
  if (m.heapUsed > 1e9 || Date.now() - lastMemLog > 60000) {
    lastMemLog = Date.now();
    log('mem heapUsed MB', (m.heapUsed / 1e6).toFixed(0), 'rss MB', (m.rss / 1e6).toFixed(0), 'pc', mcu.core.PC.toString(16));
  }
}, 2000).unref();
function boot() {
  if (sim) log('reboot: new RP2040, flash kept');
  sim = new Simulator();
  mcu = sim.rp2040;
  clock = sim.clock;
  mcu.loadBootrom(bootromB1); // resets (and wipes the flash array)
  mcu.flash.set(flash);
  flash = mcu.flash; // share
  mcu.logger = new ConsoleLogger(LogLevel.Error);
  mcu.clkPeri = 48e6; // MicroPython rp2: set_sys_clock_khz() puts clk_peri on PLL_USB (48 MHz)
  if (xip) { xip.flush(); attachXip(mcu, xip); } // a reset empties the cache
  boots++;
  // PIO: no free-running JS timer; we clock it below
  for (const pio of mcu.pio) {
    pio.run = () => {};
    for (const sm of pio.machines) sm._acc = 0;
  }
  // pads: output -> input loopback; external inputs; pull-ups
  mcu.gpio.forEach((pin, i) => {
    pin.addListener((value) => {
      pinChanges[i]++;
      if (traced.has(i) && pinTrace.length < 100000) pinTrace.push([i, emuNanos(), value]);
      if (value === GPIOPinState.High || value === GPIOPinState.Low) {
        const v = value === GPIOPinState.High;
        if (pin.rawInputValue !== v) pin.setInputValue(v);
      } else {
        let v = extInputs.has(i) ? extInputs.get(i) : value === GPIOPinState.InputPullUp;
        if (pin.rawInputValue !== v) pin.setInputValue(v);
      }
      for (const k in axes) {
        const ax = axes[k];
        if (i === ax.step && value === GPIOPinState.High) {
          const dirHigh = mcu.gpio[ax.dir].value === GPIOPinState.High;
          ax.rises++;
          ax.net += dirHigh ? 1 : -1;
          const t = emuNanos();
          if (ax.first === null) ax.first = t;
          ax.last = t;
          if (ax.times.length < MAX_TIMES) ax.times.push(t);
        }
      }
    });
  });
  for (const [i, v] of extInputs) mcu.gpio[i].setInputValue(v);
  // UART0
  patchUart(mcu.uart[0], 0);
  patchUart(mcu.uart[1], 1);
  mcu.uart[0].onByteTimed = (b, tStart, tEnd) => {
    uartTx.push({ t: tEnd, t0: tStart, b });
  };
  mcu.uart[0].onBaudRateChange = (baud) => { uartBaud = baud; log('uart0 baud', baud); };
  mcu.uart[1].onByteTimed = (b) => { log('uart1 tx', b); };
  attachExpander(mcu.i2c[1]);
  // SPI encoders
  [0, 1].forEach((bus) => {
    const spi = mcu.spi[bus];
    let idx = 0, lastT = -1e12, word = 0;
    spi.onTransmit = (v) => {
      const enc = encoders[bus];
      const t = emuNanos();
      if (t - lastT > 20000) idx = 0; // > 20 us gap: a new SSI frame (monoflop)
      lastT = t;
      if (idx === 0) word = enc ? encoderWord(enc) : 0xffffffff;
      const byte = (word >>> (24 - 8 * Math.min(idx, 3))) & 0xff;
      idx++;
      spi.completeTransmit(idx <= 4 ? byte : 0xff);
    };
  });
  // watchdog / machine.reset
  const wd = mcu.peripherals[0x40058];
  wd.onWatchdogTrigger = () => {
    // rp2040js keeps re-firing the expired watchdog alarm at the same instant (an endless
    // loop inside clock.tick()): stop its timer at once, then reboot at the end of the slice.
    wd.alarm.enable = false;
    wd.timer.enable = false;
    if (rebootPending) return;
    log('WATCHDOG/RESET trigger, reason', wd.reason);
    rebootPending = true;
  };
  // USB CDC
  cdc = new USBCDC(mcu.usbCtrl);
  // A bulk OUT transfer completes only when the host has data for it: a real host NAKs an armed
  // OUT buffer while it has nothing to send.  Stock rp2040js completes every armed buffer 10 us
  // later, with zero bytes if need be, and tinyusb re-arms it at once: a USB interrupt every
  // ~30 us, for ever, so the core never slept (a WFE returned at once) and a third of its time
  // went to the USB handler.  Here an empty host side leaves the buffer armed until a byte comes.
  const cdcRead = cdc.usb.onEndpointRead;
  cdcPendingRead = null;
  cdc.usb.onEndpointRead = (endpoint, size) => {
    if (endpoint === cdc.outEndpoint && cdc.txFIFO.itemCount === 0) {
      cdcPendingRead = () => cdcRead(endpoint, size);
      return;
    }
    cdcRead(endpoint, size);
  };
  cdcConnected = false;
  cdc.onDeviceConnected = () => {
    cdcConnected = true;
    log('usb cdc connected (boot', boots + ')');
  };
  cdc.onSerialData = (value) => {
    process.stdout.write(Buffer.from(value));
    if (cdcLog) cdcLog.write(Buffer.from(value));
  };
  mcu.core.PC = 0x10000000; // as the rp2040js demo: run boot2 from flash directly
}

// A PL011 closer to the real one than rp2040js's (which re-asserts the TX
// interrupt on every checkInterrupts() call: an interrupt storm once
// MicroPython enables TXIM): 32-byte TX FIFO drained at the programmed baud
// rate in emulated time, FR.TXFF/TXFE/BUSY, the TX interrupt asserted when
// the FIFO level crosses the IFLS trigger level.
function patchUart(u, idx) {
  u.txq = [];
  u.txBusy = false;
  u.ifls = 0x12;
  const TXINTR = 1 << 5;
  u.checkInterrupts = function () {
    this.rp2040.setInterrupt(this.irq, !!(this.interruptStatus & this.interruptMask));
  };
  const charNs = () => {
    const lcr = u.lineCtrlRegister;
    const bits = 1 + u.wordLength + (lcr & 2 ? 1 : 0) + (lcr & 8 ? 2 : 1);
    return (bits * 1e9) / u.baudRate;
  };
  const trig = () => [4, 8, 16, 24, 28][u.ifls & 7] ?? 16;
  const startNext = () => {
    if (u.txBusy || !u.txq.length) return;
    const before = u.txq.length;
    const b = u.txq.shift();
    if (before > trig() && u.txq.length <= trig()) {
      u.interruptStatus |= TXINTR;
      u.checkInterrupts();
    }
    u.txBusy = true;
    const tStart = emuNanos();
    const alarm = clock.createAlarm(() => {
      u.txBusy = false;
      if (u.onByteTimed) u.onByteTimed(b, tStart, emuNanos());
      startNext();
    });
    alarm.schedule(charNs());
  };
  const origRead = u.readUint32.bind(u);
  const origWrite = u.writeUint32.bind(u);
  u.readUint32 = (off) => {
    if (off === 0x18) {
      let fr = (u.rxFIFO.full ? 1 << 6 : 0) | (u.rxFIFO.empty ? 1 << 4 : 0);
      if (!u.txq.length) fr |= 1 << 7;
      if (u.txq.length >= 32) fr |= 1 << 5;
      if (u.txBusy || u.txq.length) fr |= 1 << 3;
      return fr;
    }
    if (off === 0x34) return u.ifls;
    return origRead(off);
  };
  u.writeUint32 = (off, v) => {
    if (off === 0) {
      if (u.txq.length < 32) u.txq.push(v & 0xff);
      if (u.txq.length > trig()) {
        u.interruptStatus &= ~TXINTR;
        u.checkInterrupts();
      }
      startNext();
      return;
    }
    if (off === 0x34) { u.ifls = v; return; }
    origWrite(off, v);
  };
}

function encoderWord(enc) {
  const ax = axes[enc.axis];
  // axis angle in codes: (X + x0) * 2^bits / ppr
  const pos = (ax.net + enc.x0) * enc.ppr_den;
  const span = enc.ppr_num;
  let code = Math.floor((pos * 2 ** enc.bits) / span);
  // noise-free; wrap
  const n = 2 ** enc.bits;
  code = ((code % n) + n) % n;
  const gray = code ^ (code >> 1);
  // 1 leading clock (bit 31), then bits data bits MSB first, then ones
  const lead = 1;
  const shift = 32 - lead - enc.bits;
  let w = (gray << shift) >>> 0;
  w |= ((1 << shift) - 1) >>> 0; // trailing bits high
  w |= 0x80000000; // leading bit high
  enc.reads = (enc.reads || 0) + 1;
  return w >>> 0;
}

// ---------------- the execution loop ----------------
function stepPIO(cycles) {
  // Each enabled SM advances by its CLKDIV share of `cycles` system clocks.  An SM
  // stalled on WAIT/PULL/PUSH is skipped: rp2040js wakes it itself (GPIO input change,
  // FIFO access, IRQ), so skipping it changes nothing but the cost.
  const pios = mcu.pio;
  for (let p = 0; p < 2; p++) {
    const pio = pios[p];
    if (pio.stopped) continue;
    const ms = pio.machines;
    for (let i = 0; i < 4; i++) {
      const sm = ms[i];
      if (!sm.enabled) continue;
      if (sm.waiting) { sm._acc = 0; continue; }
      const div = sm.clockDivInt === 0 ? 65536 * 256 : sm.clockDivInt * 256 + sm.clockDivFrac;
      sm._acc += 256 * cycles;
      while (sm._acc >= div) {
        sm._acc -= div;
        sm.step();
        pio.checkChangedPins();
        if (sm.waiting) { sm._acc = 0; break; }
      }
    }
  }
}

function romCall() {
  const core = mcu.core;
  const pc = core.PC;
  if (pc === romErase) {
    const addr = core.registers[0], count = core.registers[1];
    flash.fill(0xff, addr, addr + count);
    if (xip) xip.flush(); // MicroPython flushes the XIP cache after every erase/program
    core.PC = core.LR & ~1;
    romOps.erase++;
    return true;
  }
  if (pc === romProgram) {
    const addr = core.registers[0], data = core.registers[1], count = core.registers[2];
    for (let i = 0; i < count; i++) flash[addr + i] &= mcu.readUint8(data + i);
    if (xip) xip.flush();
    core.PC = core.LR & ~1;
    romOps.program++;
    return true;
  }
  return false;
}
const romOps = { erase: 0, program: 0 };
const coreStats = { wait_ns: 0, run_ns: 0 };   // emulated time the core slept (WFI/WFE) and ran

let waiters = []; // {ns, resolve}
let paused = false;
function slice() {
  if (rebootPending) {
    rebootPending = false;
    timeBase += clock.nanos;
    boot();
  }
  const core = mcu.core;
  const end = clock.nanos + 4e6; // 4 ms of emulated time per slice
  let guard = 0;
  const wall0 = Date.now();
  while (clock.nanos < end) {
    if (++guard > 20000000 || ((guard & 0xfffff) === 0 && Date.now() - wall0 > 20000)) {
      log('slice guard: stuck? pc', core.PC.toString(16), 'waiting', core.waiting, 'nanos', clock.nanos, 'toNext', clock.nanosToNextAlarm);
      break;
    }
    if (core.waiting) {
      let dt = clock.nanosToNextAlarm;
      if (dt <= 0) dt = CYCLE_NS;
      if (!mcu.pio[0].stopped || !mcu.pio[1].stopped) {
        // The state machines advance together, PIO_STEP_NS at a time, the clock with them.
        // Stepped one after the other over a whole chunk (as this runner did, 80 us), a
        // generator's pulse could rise and fall before its counter ran at all: the counter,
        // woken by the rising edge, then found the pin low again and two pulses in a chunk
        // counted as one (found once the firmware idled between ticks: calibration 156 pulses
        // off) - and every edge carried the chunk's start time.
        dt = Math.min(dt, 80000);
        let done = 0;
        while (done < dt) {
          const ns = Math.min(PIO_STEP_NS, dt - done);
          stepPIO(Math.max(1, Math.round(ns / CYCLE_NS)));
          clock.tick(ns);
          done += ns;
          if (!core.waiting) break;          // a PIO or GPIO interrupt woke the core
        }
        dt = done;
      } else {
        clock.tick(dt);
      }
      coreStats.wait_ns += dt;
    } else {
      if ((core.PC === romErase || core.PC === romProgram) && romCall()) continue;
      const cycles = core.executeInstruction() + (xip ? xip.take() : 0);
      if (!mcu.pio[0].stopped || !mcu.pio[1].stopped) stepPIO(cycles);
      clock.tick(cycles * CYCLE_NS);
      coreStats.run_ns += cycles * CYCLE_NS;
    }
    if (rebootPending) break;
  }
  // feed USB CDC from the stdin queue
  if (cdcConnected) {
    while (cdcQueue.length && cdc.txFIFO.itemCount < 500) cdc.sendSerialByte(cdcQueue.shift());
    if (cdcPendingRead && cdc.txFIFO.itemCount) {
      const read = cdcPendingRead;
      cdcPendingRead = null;
      read();
    }
  }
  const now = emuNanos();
  if (waiters.length) {
    const still = [];
    for (const w of waiters) (now >= w.ns ? w.resolve() : still.push(w));
    waiters = still;
  }
  setImmediate(slice);
}
function waitEmu(us) {
  return new Promise((resolve) => waiters.push({ ns: emuNanos() + us * 1000, resolve }));
}

// UART RX: one byte per (1 start + 8 + 1 stop) bit times at the current baud
function feedUart(bytes) {
  const bitNs = 1e9 / uartBaud;
  let lastFeed = emuNanos();
  return new Promise((resolve) => {
    let i = 0;
    const next = () => {
      if (i >= bytes.length) { resolve(lastFeed); return; }
      const alarm = clock.createAlarm(() => {
        mcu.uart[0].feedByte(bytes[i++]); // at the end of the byte's stop bit
        lastFeed = emuNanos();
        next();
      });
      alarm.schedule(10 * bitNs);
    };
    next();
  });
}

// ---------------- stdin -> CDC ----------------
process.stdin.on('data', (chunk) => {
  for (const b of chunk) cdcQueue.push(b);
});
// the parent (the test harness) gone: stop, never run on as an orphan eating a core
process.stdin.on('end', () => process.exit(0));

// ---------------- control server ----------------
const ctlPort = +(args['ctl-port'] || 0);
async function handle(req) {
  switch (req.op) {
    case 'time':
      return { ns: emuNanos(), boots, cdcConnected, romOps, pinChanges };
    case 'wait':
      await waitEmu(req.us);
      return { ns: emuNanos() };
    case 'steps': {
      const out = { ns: emuNanos() };
      for (const k in axes) {
        const a = axes[k];
        out[k] = { rises: a.rises, net: a.net, first: a.first, last: a.last };
        if (req.times) {
          out[k].times = a.times.slice(req.from || 0);
        }
        if (req.reset) { a.rises = 0; a.net = a.net; a.first = null; a.last = null; a.times = []; }
      }
      return out;
    }
    case 'uart': {
      // send a frame, collect the reply: bytes until 3 ms of emulated silence after the first byte
      const bytes = Buffer.from(req.hex, 'hex');
      const startIdx = uartTx.length;
      const t0 = emuNanos();
      const tEndRx = await feedUart(bytes); // emulated time of the request's last stop bit
      const deadline = tEndRx + (req.timeout_us || 200000) * 1000;
      for (;;) {
        await waitEmu(500);
        const got = uartTx.slice(startIdx);
        const now = emuNanos();
        if (got.length && now - got[got.length - 1].t > 3e6) break;
        if (!got.length && now > deadline) break;
      }
      const got = uartTx.slice(startIdx);
      const de = pinTrace.filter((e) => e[0] === 2 && e[1] >= t0);
      return {
        de_edges_us: de.map((e) => [(e[1] - tEndRx) / 1000, e[2]]),
        reply_start_us: got.length ? (got[0].t0 - tEndRx) / 1000 : null,
        reply_end_us: got.length ? (got[got.length - 1].t - tEndRx) / 1000 : null,
        reply: Buffer.from(got.map((x) => x.b)).toString('hex'),
        sent_us: (tEndRx - t0) / 1000,
        first_byte_after_us: got.length ? (got[0].t0 - tEndRx) / 1000 : null,
        baud: uartBaud,
        ns: emuNanos(),
      };
    }
    case 'encoder':
      encoders[req.bus] = { axis: req.axis, ppr_num: req.ppr_num, ppr_den: req.ppr_den, bits: req.bits || 12, x0: req.x0 || 0, reads: 0 };
      return { ok: true };
    case 'encoder_stats':
      return { enc: encoders.map((e) => (e ? { axis: e.axis, reads: e.reads } : null)) };
    case 'input':
      extInputs.set(req.pin, !!req.value);
      mcu.gpio[req.pin].setInputValue(!!req.value);
      // the STEP counts at the very instant the level changed (the emulator runs on between two
      // control requests: a count read by a separate request is late by a loaded host's delay)
      return { ok: true, ns: emuNanos(), net: { ra: axes.ra.net, dec: axes.dec.net } };
    case 'expander':
      if (req.low !== undefined) {
        expander.low = req.low;
        expander.pressedNs = emuNanos();
        if (req.for_us) {
          // a timed press: released by an alarm of the emulated clock, for_us to the nanosecond
          const alarm = clock.createAlarm(() => { expander.low = req.then || 0; expander.releasedNs = emuNanos(); });
          alarm.schedule(req.for_us * 1000);
        }
      }
      if (req.present !== undefined) expander.present = !!req.present;
      return { ns: emuNanos(), net: { ra: axes.ra.net, dec: axes.dec.net }, low: expander.low, reads: expander.reads,
               pressed_ns: expander.pressedNs,
               released_ns: expander.releasedNs, iodir: [expander.regs[0], expander.regs[1]], gppu: [expander.regs[0x0c], expander.regs[0x0d]] };
    case 'peek':
      return { value: mcu.readUint32(req.addr) >>> 0 };
    case 'gpio': {
      const p = mcu.gpio[req.pin];
      return { value: p.value, ctrl: p.ctrl, funcsel: p.functionSelect, input: p.inputValue, outputEnable: p.outputEnable };
    }
    case 'pio': {
      return mcu.pio.map((pio) => ({
        stopped: pio.stopped,
        instr: Array.from(pio.instructions).map((x) => x.toString(16)),
        sms: pio.machines.map((sm) => ({ en: sm.enabled, pc: sm.pc, x: sm.x >>> 0, y: sm.y >>> 0, div: [sm.clockDivInt, sm.clockDivFrac], tx: sm.txFIFO.itemCount, rx: sm.rxFIFO.itemCount, waiting: sm.waiting })),
      }));
    }
    case 'pintrace':
      return { trace: pinTrace.filter((e) => e[0] === req.pin).slice(-(req.n || 50)) };
    case 'cpu': {
      const core = mcu.core;
      return { pc: core.PC >>> 0, lr: core.LR >>> 0, sp: core.SP >>> 0, regs: Array.from(core.registers), waiting: core.waiting, ipsr: core.IPSR };
    }
    case 'core_stats':
      return coreStats;
    case 'xip': {
      if (!xip) return { model: false };
      const out = { model: true, miss_cycles: xip.missCycles, ...xip.stats, hit_rate: xip.hitRate() };
      if (req.reset) xip.resetStats();
      return out;
    }
    case 'save_flash':
      fs.writeFileSync(req.path, flash);
      return { ok: true };
    case 'quit':
      setTimeout(() => process.exit(0), 50);
      return { ok: true };
  }
  return { error: 'unknown op' };
}
if (ctlPort) {
  net.createServer((sock) => {
    let buf = '';
    sock.on('data', (d) => {
      buf += d.toString();
      let nl;
      while ((nl = buf.indexOf('\n')) >= 0) {
        const line = buf.slice(0, nl);
        buf = buf.slice(nl + 1);
        let req;
        try { req = JSON.parse(line); } catch (e) { sock.write(JSON.stringify({ error: 'bad json' }) + '\n'); continue; }
        handle(req).then((r) => sock.write(JSON.stringify(r) + '\n'), (e) => sock.write(JSON.stringify({ error: String(e) }) + '\n'));
      }
    });
    sock.on('error', () => {});
  }).listen(ctlPort, '127.0.0.1', () => log('control server on 127.0.0.1:' + ctlPort));
}

boot();
log('booting', args.uf2, 'romErase', romErase.toString(16), 'romProgram', romProgram.toString(16));
setImmediate(slice);

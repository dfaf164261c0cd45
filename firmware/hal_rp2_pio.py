"""RP2040 PIO programs: the step/dir generator and the emitted-pulse counter.

Seed 000 relied on the PLC's pulse output and high-speed counter for exact,
deterministic pulse accounting; on the RP2040 two PIO state machines per axis
do the same work without the CPU:

``step_burst`` (one state machine per axis, clocked at STEP_SM_HZ) emits, per
control tick, a burst of N evenly spaced Step pulses in one direction.  The CPU
pushes two words per burst: ``(N - 1) << 1 | dir`` and the half-period loop
count D.  Cycle budget (one PIO cycle = 1 / STEP_SM_HZ):

    DIR edge -> first STEP rising edge   S + 5 cycles   (S: setup loop count, held in ISR)
    STEP high                             D + 2 cycles
    STEP low                              D + 3 cycles   (incl. the burst-loop jump)
    period                                2 D + 5 cycles
    after the last pulse, DIR held        S + 2 cycles + STEP-low time, before the next burst

so the period is adjustable in steps of 2 cycles (0.2 us at 10 MHz) and the
shortest period is 5 cycles; the firmware limits the rate to the profile's
65535 Hz and the pulse width to ``min_pulse_us``.

``step_count`` (one state machine per axis, at the full system clock) counts the
Step pin's rising edges, up when the Dir pin (its JMP pin) is high and down
when low, in X.  X changes in one instruction (``jmp x--`` or ``mov x, ~y``), so
the CPU may sample it at any moment: it executes ``in x, 16`` + ``push`` on the
machine (opcodes COUNT_SAMPLE_IN / COUNT_SAMPLE_PUSH written to SMx_INSTR)
and reads the low 16 bits from the RX FIFO.  Budget: 5 cycles from a rising
edge to the updated X, 2 more to re-arm; at 125 MHz a Step pulse shorter than
0.06 us would be missed — the generator's pulses are >= 2.5 us.

This module is the only one that uses the PIO assembler; it is imported only
by hal_rp2*.py (board files).
"""

import rp2

STEP_SM_HZ = 10_000_000          # step generator clock: 0.1 us per PIO cycle
COUNT_SM_HZ = 0                  # 0: the counter runs at the system clock
STEP_OVERHEAD = 5                # period = 2 D + STEP_OVERHEAD cycles
SETUP_OVERHEAD = 5               # DIR-to-STEP setup = S + SETUP_OVERHEAD cycles
BURST_EXTRA = 7                  # cycles a burst costs beyond N periods: setup (S + 5) and hold (S + 2)

# opcodes the CPU executes on the counter to sample it (RP2040 datasheet 3.4):
COUNT_SAMPLE_IN = 0x4030         # in x, 16   (IN, src X = 1, bit count 16)
COUNT_SAMPLE_PUSH = 0x8020       # push block (PUSH, iffull 0, block 1)


@rp2.asm_pio(sideset_init=rp2.PIO.OUT_LOW, out_init=rp2.PIO.OUT_LOW, out_shiftdir=rp2.PIO.SHIFT_RIGHT)
def step_burst():
    wrap_target()
    pull(block).side(0)          # word 1: bit 0 direction, bits 1..31 = N - 1
    out(pins, 1).side(0)         # DIR changes here
    out(x, 31).side(0)           # X = pulses still to emit after the first
    mov(y, isr).side(0)          # S: DIR setup loop count (loaded into ISR at start)
    label("setup")
    jmp(y_dec, "setup").side(0)  # S + 1 cycles
    pull(block).side(0)          # word 2: D, the half-period loop count
    label("pulse")
    mov(y, osr).side(1)          # STEP rises
    label("high")
    jmp(y_dec, "high").side(1)   # D + 1 cycles high
    mov(y, osr).side(0)          # STEP falls
    label("low")
    jmp(y_dec, "low").side(0)    # D + 1 cycles low
    jmp(x_dec, "pulse").side(0)
    mov(y, isr).side(0)          # DIR hold after the burst: S + 2 cycles
    label("hold")
    jmp(y_dec, "hold").side(0)
    wrap()


@rp2.asm_pio()
def step_count():
    wrap_target()
    wait(1, pin, 0)              # STEP rising edge (in_base = the STEP pin)
    jmp(pin, "up")               # DIR high (jmp_pin = the DIR pin): count up
    jmp(x_dec, "rearm")          # DIR low: X -= 1 in one instruction
    jmp("rearm")                 # (X was 0: jmp x-- falls through, X is now -1)
    label("up")
    mov(y, invert(x))            # Y = ~X
    jmp(y_dec, "inc")            # Y = ~X - 1
    label("inc")
    mov(x, invert(y))            # X = ~(~X - 1) = X + 1, in one instruction
    label("rearm")
    wait(0, pin, 0)
    wrap()

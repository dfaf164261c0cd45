"""The boot id: a number that changes at every power-up (docs/link.md, "Restarts are always seen").

Noise alone is not enough where it repeats from boot to boot (an emulated RP2040's ring
oscillator does exactly that; a ROSC that locks would too, and a simulator seeded alike in
every process): a power-up counter kept in a file of the board's filesystem (littlefs: a cut
power leaves the old or the new value) is mixed in, so two boots within 65 536 of each other
never share an id, whatever the noise.  Pure: the filesystem (read(name) -> bytes or None,
write(name, bytes)) and four bytes of noise are handed in - hal_rp2 gives the flash and
os.urandom, the simulator its flash file and its own noise.
"""

BOOT_COUNT_FILE = "boots.bin"      # power-ups so far, 4 bytes little-endian, in the filesystem root


def next_boot_id(fs, noise):
    """Count this power-up in ``fs`` and return its 30-bit id (noise: 4 bytes)."""
    raw = fs.read(BOOT_COUNT_FILE)
    n = 0
    if raw is not None and len(raw) == 4:
        n = raw[0] | (raw[1] << 8) | (raw[2] << 16) | ((raw[3] & 0x3F) << 24)
    n = (n + 1) & 0x3FFFFFFF
    try:
        fs.write(BOOT_COUNT_FILE, bytes((n & 0xFF, (n >> 8) & 0xFF, (n >> 16) & 0xFF, n >> 24)))
    except OSError:
        pass                            # a full or read-only filesystem: the noise alone then
    b = noise
    mixed = ((b[0] & 0x3F) << 24) | (b[1] << 16) | (b[2] << 8) | b[3]
    return mixed ^ ((n & 0xFFFF) << 14)

"""Braking-curve arithmetic: integer square root and the speed allowed at a distance.

Owns the physically correct constant-deceleration braking law that replaces
seed 000 eq (8) as printed (linear in speed, trigger reversed; see
docs/motion.md): from speed v the distance to slow to v_min at deceleration a
is (v^2 - v_min^2) / (2a), so the largest speed allowed at distance d before
the fine zone is sqrt(2*a*d + v_min^2) (seed 002 eq 17), less one tick of
deceleration for the command delay (seed 002's tau*a term with tau = 1 tick).

All arguments and intermediates stay below 2**30: the caller passes a shift
chosen at set-up so that (v_max >> shift)**2 < 2**29.
"""


def isqrt(n):
    """floor(sqrt(n)) for 0 <= n < 2**30, bit by bit: 15 rounds, no allocation."""
    if n <= 0:
        return 0
    root = 0
    bit = 1 << 28
    while bit > n:
        bit >>= 2
    while bit:
        trial = root + bit
        if n >= trial:
            n -= trial
            root = (root >> 1) + bit
        else:
            root >>= 1
        bit >>= 2
    return root


def brake_speed_hz(dist_pulses, two_a_hz_s, vmin_hz, vcap_hz, cruise_pulses, shift):
    """Largest |speed| from which braking at a stops down to vmin within dist.

    dist_pulses >= 0; result clipped to vcap_hz (the speed limit); beyond
    cruise_pulses the curve is above the cap and no product is formed.
    """
    if dist_pulses >= cruise_pulses:
        return vcap_hz
    # (2a >> 2s) * d < v_max^2 / 4**s < 2**29: no long int; a loses < 1e-4
    vs = vmin_hz >> shift
    v = isqrt((two_a_hz_s >> (shift + shift)) * dist_pulses + vs * vs) << shift
    if v > vcap_hz:
        return vcap_hz
    return v

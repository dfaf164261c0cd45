"""Every reading dated by the board's clock: the same goto, track and guide
scenario with the host made late - 0 to 300 ms of delay at random before it reads each reply, as a
loaded telescope computer is - lands and tracks to the same 0.1", because positions are computed
from the board's own instant of each status, not from when the host happened to receive it.

In virtual time (tests/host/vstack.py): the delays are virtual seconds, the runs deterministic."""

import math
import random

from test_link_health import alpaca
from vstack import vstack

from host.ascom_bridge.telescope import TelescopeDevice


class LateHost:
    """A port wrapper: before each read, the host dawdles 0..max_s (its clock runs on meanwhile)."""

    def __init__(self, inner, clock, max_s, seed):
        self.inner, self.clock, self.max_s = inner, clock, max_s
        self.rng = random.Random(seed)
        self.baudrate, self.where = inner.baudrate, inner.where + " (late host)"

    def open(self):
        self.inner.open()

    def close(self):
        self.inner.close()

    def write(self, data):
        self.inner.write(data)

    def read(self, n, timeout_s):
        if self.max_s:
            self.clock.sleep(self.rng.uniform(0, self.max_s))
        return self.inner.read(n, timeout_s)

    def discard_input(self):
        return self.inner.discard_input()


def scenario(tmp_path, late_s):
    st = vstack(tmp_path, seed=4, timeout_s=1.0, track_correction="full")
    if late_s:
        st.link.t.port = LateHost(st.link.t.port, st.clock, late_s, seed=9)
    m = st.mount
    m.slews.landing_arcsec = 0.05                 # touch up to below a pulse: the comparison is at 0.1"
    dev = TelescopeDevice(m)
    m.set_tracking(True)
    st.poll(3.0)
    ra = (alpaca(dev, "GET", "siderealtime") - 1.5) % 24
    alpaca(dev, "PUT", "slewtocoordinatesasync", RightAscension=ra, Declination=35.0)
    st.poll(200.0)
    assert m.motion.live_intent() is None and alpaca(dev, "GET", "slewing") is False
    for d in (0, 3, 1, 2):
        alpaca(dev, "PUT", "pulseguide", Direction=d, Duration=500)
        st.poll(1.5)
    st.poll(30.0)
    errs = []                       # over 30 s of tracking: one pulse (0.15") of quantisation averages out
    for _ in range(60):
        s = m.refresh()
        pt = m.pointing(s)
        # where the target is at the instant of that status (the sky's own motion accounted for)
        _, _, ha, dec = m.astro.apparent_to_observed(math.radians(ra * 15), math.radians(35.0), m.status_utc)
        errs.append(((pt.ha - ha) * math.cos(dec) * 206264.806, (pt.dec - dec) * 206264.806))
        st.clock.sleep(0.5)
    e_ra = sum(e[0] for e in errs) / len(errs)
    e_dec = sum(e[1] for e in errs) / len(errs)
    return e_ra, e_dec


def test_a_late_host_lands_and_tracks_as_a_prompt_one(tmp_path):
    prompt = scenario(tmp_path / "a", 0.0)
    late = scenario(tmp_path / "b", 0.3)
    print(
        f"\nmean pointing error (RA, Dec) over 30 s of tracking after a goto and guiding: prompt host "
        f'{prompt[0]:+.3f}", {prompt[1]:+.3f}"; host late by 0-300 ms at every read {late[0]:+.3f}", {late[1]:+.3f}"'
    )
    assert all(abs(v) < 0.5 for v in prompt + late)          # on the target
    assert abs(late[0] - prompt[0]) < 0.1 and abs(late[1] - prompt[1]) < 0.1

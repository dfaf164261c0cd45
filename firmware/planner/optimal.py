"""Optimal few-speed planning: dynamic programming over a receding horizon (seed 001 done better).

Owns the same job as levels.py -- per control period, stop, run the whole period
at a speed level, or run and stop inside it, keeping |reference - p| within the
limit at every period end -- but chooses by minimising the start/stops over the
next ``horizon`` periods instead of by a fixed rule.  The paper's rule always
lands on the target (error 0); the optimum uses the whole error band: it lands
near the far edge of the band in the direction the reference is going, so the
motor can then stand still for as long as the band allows.

State at a period end: the error e = r - p on a grid of ``grid_q`` (within the
limit tightened by one grid step, so rounding never breaks the true limit) and
the motion (stopped, running +, running -).  Actions: stay stopped; run the
whole period at a level (either direction; a level change while running is not
a stop); run and stop inside the period, landing on any grid error within reach
(cost 1).  A motor stopping at a period boundary also costs 1.  The value of a
state is stops * S + |e| / grid summed over the horizon, S larger than any such
sum (fewest stops first, then the smallest errors).  Backward induction over the window of reference
samples the caller supplies; the first action is executed exactly (p in q, the
run time in ms), and the next period plans again.

Units as levels.py: positions q, levels q/s.  Integer only; the value table is
allocated once, ``step`` allocates nothing.
"""

_BIG = 1 << 28


def min3(a, b, c):
    m = a if a < b else b
    m = m if m < c else c
    return m if m < _BIG else _BIG


class OptimalPlanner:
    def __init__(self, levels_q_s, limit_q, period_ms, grid_q, horizon):
        if not levels_q_s or horizon < 1 or horizon > 200 or grid_q < 1:
            raise ValueError("levels, a horizon 1..200 and a grid >= 1 q are needed")
        for v in levels_q_s:
            if v * period_ms % 1000:
                raise ValueError("level %d q/s x period %d ms is not a whole q" % (v, period_ms))
        self.levels = tuple(levels_q_s)
        self.full_q = tuple(v * period_ms // 1000 for v in levels_q_s)
        self.reach_q = self.full_q[len(self.full_q) - 1]
        self.limit_q = limit_q
        self.period_ms = period_ms
        self.grid_q = grid_q
        self.horizon = horizon
        self.lt = (limit_q // grid_q - 1) * grid_q           # tightened limit, on the grid
        if self.lt < grid_q:
            raise ValueError("the grid must be finer than half the limit")
        self.k_n = 2 * (self.lt // grid_q) + 1
        self.V = [0] * ((horizon + 1) * self.k_n * 3)
        # one stop outweighs any sum of error terms over the horizon
        self.stop_cost = (horizon + 1) * (self.k_n // 2 + 1) + 1
        self.p_q = 0
        self.mode = 0                # 0 stopped, 1 running +, 2 running -
        self.level = 0
        self.dir = 0
        self.run_ms = 0
        self.break_n = 0
        self.k0 = 0
        self.k1 = 0
        self.kn = 0
        self.violations = 0          # periods that ended outside the limit (no feasible plan)

    def reset(self, p_q):
        self.p_q = p_q
        self.mode = 0

    def _k(self, e):
        """Grid index of error e (rounded), or -1 outside the tightened band."""
        lt = self.lt
        if e < -lt - self.grid_q // 2 or e > lt + self.grid_q // 2:
            return -1
        k = (e + lt + self.grid_q // 2) // self.grid_q
        if k < 0:
            k = 0
        elif k >= self.k_n:
            k = self.k_n - 1
        return k

    def _plan(self, refs):
        """Backward induction over refs[0..horizon] (reference at the period ends)."""
        V = self.V
        K = self.k_n
        H = self.horizon
        g = self.grid_q
        lt = self.lt
        S = self.stop_cost
        mid = K >> 1
        base = H * K * 3
        for j in range(K * 3):
            V[base + j] = 0
        for h in range(H - 1, -1, -1):
            d_ref = refs[h + 1] - refs[h]
            nxt = (h + 1) * K * 3
            cur = h * K * 3
            for k in range(K):
                e_stay = -lt + k * g + d_ref
                ks = self._k(e_stay)
                # stopped landings within reach: below e_stay (a + run), above (a - run)
                part_up = _BIG
                part_dn = _BIG
                lo = self._k_clamped(e_stay - self.reach_q + 1)
                hi = self._k_clamped(e_stay + self.reach_q - 1)
                for k2 in range(lo, hi + 1):
                    c = V[nxt + k2 * 3]
                    if c >= _BIG or k2 == ks:
                        continue
                    a = k2 - mid
                    c += S + (a if a >= 0 else -a)
                    if -lt + k2 * g < e_stay:
                        if c < part_up:
                            part_up = c
                    elif c < part_dn:
                        part_dn = c
                stay = _BIG
                if ks >= 0 and V[nxt + ks * 3] < _BIG:
                    a = ks - mid
                    stay = V[nxt + ks * 3] + (a if a >= 0 else -a)
                full_up = _BIG
                full_dn = _BIG
                for f in self.full_q:
                    ku = self._k(e_stay - f)
                    if ku >= 0 and V[nxt + ku * 3 + 1] < _BIG:
                        a = ku - mid
                        c = V[nxt + ku * 3 + 1] + (a if a >= 0 else -a)
                        if c < full_up:
                            full_up = c
                    kd = self._k(e_stay + f)
                    if kd >= 0 and V[nxt + kd * 3 + 2] < _BIG:
                        a = kd - mid
                        c = V[nxt + kd * 3 + 2] + (a if a >= 0 else -a)
                        if c < full_dn:
                            full_dn = c
                # a running motor that stops, or reverses, stops once more
                up = part_up if part_up < full_up else full_up
                dn = part_dn if part_dn < full_dn else full_dn
                V[cur + k * 3] = min3(stay, up, dn)
                V[cur + k * 3 + 1] = min3(stay + S, up, dn + S)
                V[cur + k * 3 + 2] = min3(stay + S, up + S, dn)

    def _k_clamped(self, e):
        lt = self.lt
        if e < -lt:
            return 0
        if e > lt:
            return self.k_n - 1
        return (e + lt + self.grid_q // 2) // self.grid_q

    def step(self, refs):
        """refs[0] is the reference now, refs[h] h periods on (h = 0..horizon).  Plans, executes
        the first period exactly and returns the planned position at its end."""
        self._plan(refs)
        K = self.k_n
        V = self.V
        S = self.stop_cost
        m = self.mode
        nxt = K * 3
        p = self.p_q
        r1 = refs[1]
        e_stay = r1 - p
        g = self.grid_q
        best = _BIG
        kind = 0                   # 0 stay stopped, +1/-1 full period, 2 run and stop
        li = 0
        land = 0
        ks = self._k(e_stay)
        if ks >= 0 and V[nxt + ks * 3] < _BIG:
            best = V[nxt + ks * 3] + (S if m else 0)
        for i in range(len(self.full_q)):
            f = self.full_q[i]
            for d in (1, -1):
                k2 = self._k(e_stay - d * f)
                m2 = 1 if d > 0 else 2
                if k2 < 0 or V[nxt + k2 * 3 + m2] >= _BIG:
                    continue
                c = V[nxt + k2 * 3 + m2] + (S if m and m != m2 else 0)
                if c < best:
                    best = c
                    kind = d
                    li = i
        for k2 in range(K):
            e2 = -self.lt + k2 * g
            x = e_stay - e2                       # the move that lands there
            if x == 0 or x >= self.reach_q or x <= -self.reach_q or V[nxt + k2 * 3] >= _BIG:
                continue
            c = V[nxt + k2 * 3] + S + (S if (m == 1 and x < 0) or (m == 2 and x > 0) else 0)
            if c < best:
                best = c
                kind = 2
                land = e2
        T = self.period_ms
        if best >= _BIG:
            # nothing keeps the limit: run at full speed toward the target (counted)
            self.violations += 1
            kind = 1 if e_stay > 0 else -1
            li = len(self.full_q) - 1
        if kind == 0:
            self.k0 += 1
            if m:
                self.break_n += 1
            self.mode = 0
            self.level = 0
            self.dir = 0
            self.run_ms = 0
        elif kind == 2:
            x = e_stay - land
            ax = x if x > 0 else -x
            lv = self.levels[len(self.levels) - 1]
            for i in range(len(self.levels)):
                if self.full_q[i] >= ax:
                    lv = self.levels[i]
                    break
            d = 1 if x > 0 else -1
            if m and m != (1 if d > 0 else 2):
                self.break_n += 1                 # reversing a running motor stops it first
            self.kn += 1
            self.break_n += 1
            self.level = lv
            self.dir = d
            self.run_ms = ax * 1000 // lv
            p = r1 - land
            self.mode = 0
        else:
            m2 = 1 if kind > 0 else 2
            if m and m != m2:
                self.break_n += 1
            self.k1 += 1
            self.level = self.levels[li]
            self.dir = kind
            self.run_ms = T
            p += kind * self.full_q[li]
            self.mode = m2
        self.p_q = p
        return p

"""The register map is self-consistent (both lanes)."""

import regmap as R

WORDS = {"u16": 1, "s16": 1, "u32": 2, "s32": 2, "u64": 4}


def spans(rows, base=0):
    out = []
    for name, addr, kind, _unit, _meaning in rows:
        out.append((base + addr, base + addr + WORDS[kind], name))
    return sorted(out)


def test_status_fields_do_not_overlap_and_fit_one_read():
    rows = (spans(R.INPUTS) + spans(R.AXIS_INPUTS, R.IN_AXIS_RA) + spans(R.AXIS_INPUTS, R.IN_AXIS_DEC)
            + spans(R.AFTER_AXES))
    rows.sort()
    for (_a0, a1, n1), (b0, _b1, n2) in zip(rows, rows[1:]):
        assert a1 <= b0, (n1, n2)
    assert rows[-1][1] <= R.STATUS_COUNT <= 125
    assert spans(R.INPUTS)[-1][1] <= R.IN_AXIS_RA
    for _lo, hi, name in spans(R.AXIS_INPUTS):
        assert hi <= R.AXIS_BLOCK, name
    assert R.IN_AXIS_DEC == R.IN_AXIS_RA + R.AXIS_BLOCK


def test_commands_fit_the_argument_block_and_codes_are_unique():
    codes = [c[0] for c in R.COMMANDS]
    names = [c[1] for c in R.COMMANDS]
    assert len(set(codes)) == len(codes) and len(set(names)) == len(names)
    for _code, name, layout, _meaning in R.COMMANDS:
        assert sum(WORDS[k] for a, k in layout) <= R.HR_ARGS, name


def test_holding_blocks_are_disjoint():
    assert R.HR_ARG0 + R.HR_ARGS <= R.HR_WATCHDOG_MS < R.HR_UNIT_ID < R.HR_UNLOCK
    assert R.HR_CONFIG_CMD < R.HR_CONFIG_RA
    assert R.HR_CONFIG_RA + R.CONFIG_BLOCK <= R.HR_CONFIG_DEC
    assert R.HR_CONFIG_DEC + R.CONFIG_BLOCK <= R.HOLDING_END

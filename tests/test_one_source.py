"""One source per fact: the physical and astronomical constants and the unit conversions live in
host/units.py, the board's own facts (a turn in mas, the clock-shift range) in firmware/regmap.py;
every other module imports them. Walks host/, sim/ and firmware/ and fails on a copy: a
definition of one of those names elsewhere, one of their values written as a literal, or the
pixel-scale formula written out instead of host.units.pixel_scale_arcsec()."""

import ast
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
UNITS = "host/units.py"
REGMAP = "firmware/regmap.py"

# name -> its one home (SHIFT_CLOCK_MAX_MS: once a copy in ms on the host)
HOMES = {"AS_PER_RAD": UNITS, "MAS_PER_RAD": UNITS, "MAS_PER_DEG": UNITS, "ARCSEC": UNITS,
         "SIDEREAL_DAY_S": UNITS, "SIDEREAL_PER_SOLAR": UNITS, "SIDEREAL_ARCSEC_S": UNITS,
         "SIDEREAL_RAD_S": UNITS, "SIDEREAL_DEG_S": UNITS,
         "REV_MAS": REGMAP, "SHIFT_CLOCK_MAX_US": REGMAP, "SHIFT_CLOCK_MAX_MS": REGMAP}
# values that are one of those facts, written out (floats by their leading digits)
LITERALS = {"206264.8": "AS_PER_RAD", "57.2957": "math.degrees / AS_PER_RAD", "86164.09": "SIDEREAL_DAY_S",
            "1.0027379": "SIDEREAL_PER_SOLAR", "15.04106": "SIDEREAL_ARCSEC_S", "1296000000": "REV_MAS",
            "10000000": "SHIFT_CLOCK_MAX_US"}
# ... and the integer literals only where they mean that fact (10 000 000 is a clock shift's
# limit only next to the word; elsewhere a count)
INT_CONTEXT = {"10000000": "shift"}


def modules():
    for top in ("host", "sim", "firmware"):
        for d, _, files in os.walk(os.path.join(ROOT, top)):
            if "vendor" in d or "__pycache__" in d:
                continue
            for f in files:
                if f.endswith(".py"):
                    p = os.path.join(d, f)
                    yield os.path.relpath(p, ROOT).replace(os.sep, "/"), p


def copies(rel, path):
    """Every copy of a fact in one module: (line, what)."""
    src = open(path, encoding="utf-8").read()
    tree = ast.parse(src, path)
    lines = src.splitlines()
    out = []
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, (ast.AnnAssign, ast.AugAssign)):
            targets = [node.target]
        for t in targets:
            if isinstance(t, ast.Name) and t.id in HOMES and HOMES[t.id] != rel:
                out.append((node.lineno, f"{t.id} defined here (its home: {HOMES[t.id]})"))
        if isinstance(node, ast.Constant) and type(node.value) in (int, float) and rel not in (UNITS, REGMAP):
            text = repr(node.value).replace("_", "")
            for lead, name in LITERALS.items():
                if text.startswith(lead) and (type(node.value) is float or text == lead):
                    word = INT_CONTEXT.get(lead)
                    near = " ".join(lines[max(0, node.lineno - 3):node.lineno]).lower()
                    if word and word not in near:
                        continue
                    out.append((node.lineno, f"{text} written out: {name}"))
        if isinstance(node, ast.BinOp) and rel != UNITS:
            names = {n.id.lower() if isinstance(n, ast.Name) else n.attr.lower()
                     for n in ast.walk(node) if isinstance(n, (ast.Name, ast.Attribute))}
            pixel = any("pixel" in n for n in names)
            focal = any("focal" in n for n in names)
            if pixel and focal and any(n in ("as_per_rad", "arcsec") for n in names) | _has_rad_literal(node):
                out.append((node.lineno, "the pixel scale written out: host.units.pixel_scale_arcsec()"))
    return sorted(set(out))


def _has_rad_literal(node) -> bool:
    return any(isinstance(n, ast.Constant) and repr(n.value).startswith("206") for n in ast.walk(node))


def test_every_constant_and_board_fact_has_one_home():
    found = {rel: c for rel, p in modules() if (c := copies(rel, p))}
    assert found == {}


def test_the_rule_sees_each_kind_of_copy(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("import math\nSIDEREAL_DAY_S = 86164.0905\nAS = 206264.806\n"
                 "def f(a):\n    scale = a.pixel_um * 1e-3 / a.focal_mm * 206264.806\n"
                 "    return math.pi / 86164.0905, 1296000000, 10_000_000  # a clock shift\n"
                 "\n\n\nN = 10_000_000   # samples\n")
    got = [w.split(":")[0].split(" (")[0] for _, w in copies("host/x.py", str(p))]
    assert got == ["86164.0905 written out", "SIDEREAL_DAY_S defined here", "206264.806 written out",
                   "206264.806 written out", "the pixel scale written out", "10000000 written out",
                   "1296000000 written out", "86164.0905 written out"]

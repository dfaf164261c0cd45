"""The host reaches a board only through a port, never by importing the simulator.

Walks every host module's imports (the AST, imports inside functions included).  The simulated
studies the tools once ran in-process live in sim/scenarios and hand their measurements to the host
tools, never the other way round."""

import ast
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HOST = os.path.join(ROOT, "host")



def imports(path):
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def host_modules():
    for d, _, files in os.walk(HOST):
        for f in files:
            if f.endswith(".py"):
                p = os.path.join(d, f)
                yield os.path.relpath(p, ROOT).replace(os.sep, "/"), p


def sim_importers():
    return {rel for rel, p in host_modules() if any(m == "sim" or m.startswith("sim.") for m in imports(p))}


def test_no_host_module_imports_the_simulator():
    assert sim_importers() == set()


def test_the_rule_catches_an_import_inside_a_function(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("def f():\n    from sim.board import Board\n    return Board\n")
    assert "sim.board" in set(imports(str(p)))


WIRING = "host/wiring.py"            # the one module that builds the clock and the ports
WALL_CALLS = {"now", "utcnow", "today"}  # datetime's readings of the wall clock


def wall_clock_reads(path):
    """(line, what) of every wall-clock reading in a module: an import of time, or datetime.now/utcnow/today."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(a.name == "time" for a in node.names):
            yield node.lineno, "import time"
        elif isinstance(node, ast.ImportFrom) and node.module == "time":
            yield node.lineno, "from time import"
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in WALL_CALLS
              and ast.unparse(node.func.value).split(".")[-1] in ("datetime", "date")):
            yield node.lineno, ast.unparse(node.func)


def test_no_host_module_but_the_wiring_reads_the_wall_clock():
    """Time is handed in (host/wiring.py's WallClock, a simulation's, a virtual one), never read."""
    found = {
        f"{rel}:{line}: {what}" for rel, p in host_modules() if rel != WIRING for line, what in wall_clock_reads(p)
    }
    assert found == set()


def test_the_clock_rule_catches_every_form(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("import datetime as dt\nfrom time import sleep\n\ndef f():\n    import time\n"
                 "    return dt.datetime.now(), dt.datetime.utcnow(), dt.date.today()\n")
    assert [w for _, w in wall_clock_reads(str(p))] == ["from time import", "import time", "dt.datetime.now",
                                                         "dt.datetime.utcnow", "dt.date.today"]


def copied_register_constants(path):
    """Module-level NAME = <int> for register-map names (HR_*, IN_*, STATE_*): a copy of a map the firmware owns."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant) and type(node.value.value) is int:
            for t in node.targets:
                if isinstance(t, ast.Name) and t.id.startswith(("HR_", "IN_", "STATE_")):
                    yield f"{t.id} = {node.value.value}"


def test_register_maps_are_imported_never_copied(tmp_path):
    """firmware/regmap.py and firmware/actuator/bank.py are the maps; the host imports them."""
    found = {f"{rel}: {c}" for rel, p in host_modules() for c in copied_register_constants(p)}
    assert found == set()
    p = tmp_path / "m.py"                    # the rule sees a copy (as actuators.py once had)
    p.write_text("STATE_AT = 100\nSTATE_N = A.STATE_COUNT\n")
    assert list(copied_register_constants(str(p))) == ["STATE_AT = 100"]


FACES = ("host.ascom_bridge", "host.lx200", "host.observatory.mount_epics", "host.console", "host.indi")
COMPOSITION = "host.bridge"          # the one module that puts the faces together
READS_A_FACE = {"host.tools.lx200doc": "renders docs/lx200.md from the LX200 face's own command table"}
SIM = os.path.join(ROOT, "sim")


def _under(mod, pkgs):
    return next((p for p in pkgs if mod == p or mod.startswith(p + ".")), None)


def modules(top):
    """(dotted name, path) of every module under a source folder (host/ or sim/)."""
    for d, _, files in os.walk(top):
        for f in files:
            if f.endswith(".py"):
                p = os.path.join(d, f)
                rel = os.path.relpath(p, ROOT).replace(os.sep, "/")[:-3]
                yield (rel[:-9] if rel.endswith("/__init__") else rel).replace("/", "."), p


def face_imports(top):
    """{module: [faces it imports]} for modules under top that import a face other than their own,
    the composition excepted."""
    out = {}
    for mod, p in modules(top):
        if mod == COMPOSITION or mod in READS_A_FACE:
            continue
        own = _under(mod, FACES)
        bad = sorted({m for m in imports(p) if _under(m, FACES) and _under(m, FACES) != own})
        if bad:
            out[mod] = bad
    return out


def test_only_the_composition_imports_faces():
    """Alpaca, LX200, EPICS, INDI and the console each drive the domain's public API; no face imports
    another, neither the domain nor the wiring imports one, and the simulator provides camera, dome and
    board drivers without importing a face: host/bridge.py alone puts them together (for
    skyaxis-bridge and python -m sim alike)."""
    assert face_imports(HOST) == {}
    assert face_imports(SIM) == {}


def test_the_face_rule_catches_a_face_importing_another_and_the_simulator_importing_one(tmp_path):
    host = tmp_path / "host"
    (host / "indi").mkdir(parents=True)
    (host / "indi" / "telescope.py").write_text("from host.indi.vectors import OK\n"
                                                "def f():\n    from host.ascom_bridge.alpaca import Params\n")
    (host / "bridge.py").write_text("from host.lx200.server import start_lx200\n")
    sim = tmp_path / "sim"
    sim.mkdir()
    (sim / "camera.py").write_text(
        "from host.ascom_bridge.camera import CameraDevice\nfrom host.camera import camera\n"
    )
    global ROOT
    saved, ROOT = ROOT, str(tmp_path)
    try:
        assert face_imports(str(host)) == {"host.indi.telescope": ["host.ascom_bridge.alpaca"]}
        assert face_imports(str(sim)) == {"sim.camera": ["host.ascom_bridge.camera"]}
    finally:
        ROOT = saved


def kind_branches(path):
    """Lines of the mount domain that branch on the mount's kind (``if ... altaz``, ``... if
    self.altaz else ...``) instead of asking its axes strategy (host/mount/axes.py)."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.If, ast.IfExp, ast.While)):
            for n in ast.walk(node.test):
                if isinstance(n, ast.Attribute) and n.attr == "altaz":
                    out.append(node.lineno)
    return out


def test_the_mount_domain_asks_its_axes_strategy_instead_of_branching_on_the_kind(tmp_path):
    mount = os.path.join(HOST, "mount")
    found = {f: kind_branches(os.path.join(mount, f)) for f in os.listdir(mount) if f.endswith(".py")}
    assert {f: v for f, v in found.items() if v} == {}
    bad = tmp_path / "model.py"
    bad.write_text("def f(self):\n    if self.altaz:\n        pass\n    return 1 if m.altaz else 2\n")
    assert kind_branches(str(bad)) == [2, 4]


# reaches into a private attribute that are the library's documented way, with the reason
PRIVATE_ALLOWED = {
    ("os", "_exit"): "os._exit is the documented exit without clean-up (a stuck library thread)",
    ("ap", "_actions"): "argparse has no public list of a parser's options (host/config.py maps a TOML file on them)",
}


def private_reaches(path):
    """``x._name`` where x is not ``self``/``cls``: a module reading or writing another object's
    private attribute (dunders excepted), as (line, text)."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    out = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Attribute) and n.attr.startswith("_") and not n.attr.endswith("__"):
            v = n.value
            if isinstance(v, ast.Name) and (v.id in ("self", "cls") or (v.id, n.attr) in PRIVATE_ALLOWED):
                continue
            out.append((n.lineno, ast.unparse(n)))
    return sorted(out)


def test_no_host_module_reaches_into_another_objects_private_attributes(tmp_path):
    """The domain's parts own their state behind small public APIs (host/mount/model.py): no module
    reads or writes another object's ``_private`` attribute (the mount model's helpers once took
    57 such reaches: ``m._cmd(m._need().abort)``, ``m._window_zero = None``)."""
    found = {rel: v for rel, p in host_modules() if (v := private_reaches(p))}
    assert found == {}
    bad = tmp_path / "poller.py"
    bad.write_text("def f(m):\n    m._cmd(m._need().abort)\n    m._window_zero = None\n    self._ok = 1\n"
                   "    self.m._stop.set()\n    os._exit(0)\n")
    assert [t for _, t in private_reaches(bad)] == ["m._cmd", "m._need", "m._window_zero", "self.m._stop"]

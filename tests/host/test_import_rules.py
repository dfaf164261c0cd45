"""The host reaches a board only through a port, never by importing the simulator (issue 22).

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


def test_no_host_module_but_the_wiring_reads_the_wall_clock_in_the_link_and_the_mount():
    """The link and the mount model are handed their clock: no time.* in them."""
    for rel in ("host/link/client.py", "host/link/rtu.py", "host/link/timesync.py", "host/ascom_bridge/mount.py"):
        assert "time" not in set(imports(os.path.join(ROOT, rel))), rel

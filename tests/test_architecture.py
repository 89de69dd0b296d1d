"""docs/ARCHITECTURE.md stays true: every import between the project's packages is one its
layer table allows, and the twin's command line never loads the simulator."""

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def rules() -> dict[str, set[str]]:
    """The table between the layer markers of docs/ARCHITECTURE.md: package -> may import."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    table = text.split("<!-- layers -->")[1].split("<!-- /layers -->")[0]
    out = {}
    for row in table.splitlines():
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`"):
            pkg = cells[0].strip("`")
            out[pkg] = set(re.findall(r"`([\w.]+)`", cells[1]))
    return out


def owner(module: str, table: dict) -> str | None:
    best = None
    for pkg in table:
        if (module == pkg or module.startswith(pkg + ".")) and (best is None or len(pkg) > len(best)):
            best = pkg
    return best


def imports(path: Path, module: str) -> set[str]:
    """Every project module this file imports, at any depth of the code."""
    tree = ast.parse(path.read_text())
    pkg = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module
            found.add(name)
            found |= {f"{name}.{a.name}" for a in node.names}
    return {n for n in found if n.split(".")[0] in ("mavtwin", "sim_vehicles")}


def modules():
    for top in ("mavtwin", "sim_vehicles"):
        for p in sorted((ROOT / top).rglob("*.py")):
            rel = p.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield p, ".".join(parts)


def violations(table: dict, files) -> list[str]:
    """Every import of ``files`` ((path, module) pairs) that the layer table does not allow."""
    bad = []
    for path, mod in files:
        me = owner(mod, table)
        assert me is not None, f"{mod} belongs to no package of docs/ARCHITECTURE.md's layer table"
        for dep in imports(path, mod):
            them = owner(dep, table)
            if them is None or them == me:
                continue
            if them not in table[me]:
                bad.append(f"{mod} imports {dep} ({me} may not import {them})")
    return bad


def test_every_import_is_one_the_layer_table_allows():
    table = rules()
    assert {"sim_vehicles.wire", "sim_vehicles", "mavtwin.model", "mavtwin.agent", "mavtwin.cli"} <= set(table)
    bad = violations(table, modules())
    assert not bad, "\n".join(bad)


def test_the_layer_test_refuses_an_agent_that_imports_the_truth(tmp_path):
    """The truth is its own layer: only the in-process stand-in (envs), evaluation and
    experiments may import it; the agent is judged through ``envs.physical_space``."""
    table = rules()
    allowed = {pkg for pkg, deps in table.items() if "mavtwin.oracle" in deps}
    assert allowed == {"mavtwin.envs", "mavtwin.evaluation", "mavtwin.experiments"}, allowed
    f = tmp_path / "probe.py"
    f.write_text("from mavtwin.oracle.truth import truth_of\n")
    assert sorted(violations(table, [(f, "mavtwin.agent.probe")])) == [
        "mavtwin.agent.probe imports mavtwin.oracle.truth (mavtwin.agent may not import mavtwin.oracle)",
        "mavtwin.agent.probe imports mavtwin.oracle.truth.truth_of (mavtwin.agent may not import mavtwin.oracle)"]
    assert violations(table, [(f, "mavtwin.evaluation.probe")]) == []


def import_circles(files) -> list[list[str]]:
    """The strongly connected groups of two or more modules in the graph of ``files``' imports
    (TYPE_CHECKING and function-level imports included): each is an import circle."""
    files = list(files)
    names = {mod for _, mod in files}
    edges = {mod: {d for d in imports(p, mod) if d in names and d != mod} for p, mod in files}
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_no_module_is_in_an_import_circle():
    circles = import_circles(modules())
    assert not circles, circles


def test_the_circle_check_finds_one(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from mavtwin.probe.b import X\n")
    b.write_text("def f():\n    from mavtwin.probe.a import Y\n")
    assert import_circles([(a, "mavtwin.probe.a"), (b, "mavtwin.probe.b")]) == [["mavtwin.probe.a", "mavtwin.probe.b"]]


LONGEST = 60


def long_functions(files) -> list[str]:
    out = []
    for path, mod in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > LONGEST:
                out.append(f"{mod}.{node.name}: {node.end_lineno - node.lineno + 1} lines")
    return out


def test_no_function_is_longer_than_60_lines():
    """The house rule: a function reads in one screen, counted from its def to its last line,
    docstring included."""
    long = long_functions(modules())
    assert not long, long


def test_the_length_check_counts_from_def_to_the_last_line(tmp_path):
    f = tmp_path / "f.py"
    f.write_text("def short():\n" + "    x = 1\n" * 59 + "\n\ndef long():\n" + "    x = 1\n" * 60)
    assert long_functions([(f, "m")]) == ["m.long: 61 lines"]


def test_the_check_catches_a_forbidden_import(tmp_path):
    table = rules()
    # the model may not reach up into the trainer, nor the wire into the simulator
    assert "mavtwin.agent" not in table["mavtwin.model"] and "sim_vehicles" not in table["sim_vehicles.wire"]
    f = tmp_path / "probe.py"
    f.write_text("from mavtwin.agent.dqn import train\nimport sim_vehicles.server\n")
    assert imports(f, "mavtwin.model.probe") == {"mavtwin.agent.dqn", "mavtwin.agent.dqn.train", "sim_vehicles.server"}


def test_the_twin_never_loads_the_simulator():
    probe = ("import sys, mavtwin.cli, mavtwin.agent.dqn, mavtwin.evaluation.evaluate, mavtwin.tlog.replay; "
             "mavtwin.cli.build_parser(); "
             "print(sorted(m for m in sys.modules if m.startswith('sim_vehicles')))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    loaded = eval(out.stdout.strip())
    assert loaded and all(m == "sim_vehicles" or m.startswith("sim_vehicles.wire") for m in loaded), loaded
    assert "sim_vehicles.server" not in loaded and "sim_vehicles.vehicle" not in loaded

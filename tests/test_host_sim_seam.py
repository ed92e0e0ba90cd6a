"""The seam between host and simulator runs one way: the simulator imports the host and
plugs into it through its entry point; the host never imports the simulator."""
from __future__ import annotations

import ast
import json
import subprocess
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest
import serial

import mitotiani
from mitotiani import simulator as seam
from mitotiani.cli.main import main

SIM_PACKAGE = "mitotiani_sim"

# In a fresh interpreter: import every host module, build the CLI parser, report what of
# the simulator got loaded and where pyserial looks for URL handlers.
_PROBE = """
import importlib, json, pkgutil, sys
import serial
import mitotiani
from mitotiani.cli.main import build_parser

def fail(name):
    raise ImportError(name)

for info in pkgutil.walk_packages(mitotiani.__path__, "mitotiani.", onerror=fail):
    importlib.import_module(info.name)
build_parser()
print(json.dumps({"modules": sorted(sys.modules), "handlers": serial.protocol_handler_packages}))
"""


def test_importing_every_host_module_and_building_the_cli_loads_no_simulator(tmp_path):
    done = subprocess.run([sys.executable, "-c", _PROBE], cwd=tmp_path, capture_output=True,
                          text=True, check=True)
    seen = json.loads(done.stdout)
    leaked = [m for m in seen["modules"] if m.split(".")[0] == SIM_PACKAGE]
    assert leaked == []
    assert "mitotiani.cli.sim" in seen["modules"] and "mitotiani.runner.suite" in seen["modules"]
    assert not any(p.startswith(SIM_PACKAGE) for p in seen["handlers"])


def _docstrings(tree: ast.AST) -> set[int]:
    return {id(node.body[0].value) for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and node.body and isinstance(node.body[0], ast.Expr)
            and isinstance(node.body[0].value, ast.Constant)}


def test_no_host_source_imports_or_names_the_simulator_package():
    """Lazy imports and module names in strings never run in the probe above: read them."""
    offenders = []
    for path in sorted(Path(mitotiani.__path__[0]).rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        docs = _docstrings(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            elif (isinstance(node, ast.Constant) and isinstance(node.value, str)
                  and id(node) not in docs):
                names = [node.value]
            else:
                continue
            offenders += [f"{path.name}:{node.lineno}: {n!r}" for n in names if SIM_PACKAGE in n]
    assert offenders == []


def test_the_simulator_plugs_in_through_its_entry_point_and_registers_sim_urls():
    sim = seam.load_simulator()
    assert callable(sim.open_session) and callable(sim.serve_ports)
    assert any(p.startswith(SIM_PACKAGE) for p in serial.protocol_handler_packages)
    with pytest.raises(serial.SerialException, match="nobody"):
        serial.serial_for_url("sim://nobody")   # the handler answers: no such robot


@pytest.fixture
def no_simulator(monkeypatch):
    monkeypatch.setattr(seam, "entry_points", lambda group: [])


@pytest.mark.parametrize("argv", [
    ["sim", "--fast", "--only", "full", "--duration", "12", "--quiet"],
    ["robots", "--port", "sim://alpha", "--simulate", "--listen", "0"],
])
def test_commands_that_need_the_simulator_say_it_is_not_installed(no_simulator, argv, capsys,
                                                                  tmp_path):
    assert main(argv + (["--out", str(tmp_path)] if argv[0] == "sim" else [])) == 2
    err = capsys.readouterr().err
    assert f"mitotiani {argv[0]}: error: this command needs the simulator, which is not installed" in err
    assert "scripts/setup.sh" in err


def test_a_simulator_entry_point_that_does_not_load_is_reported(monkeypatch):
    broken = EntryPoint(name="sim", value="no_such_simulator_module", group=seam.ENTRY_POINT_GROUP)
    monkeypatch.setattr(seam, "entry_points", lambda group: [broken])
    with pytest.raises(seam.SimulatorUnavailable, match="no_such_simulator_module.*reinstall"):
        seam.load_simulator()


def test_several_simulators_are_refused_by_name(monkeypatch):
    eps = [EntryPoint(name=n, value="x", group=seam.ENTRY_POINT_GROUP) for n in ("b", "a")]
    monkeypatch.setattr(seam, "entry_points", lambda group: eps)
    with pytest.raises(seam.SimulatorUnavailable, match=r"several simulators .*\(a, b\)"):
        seam.load_simulator()

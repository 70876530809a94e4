"""The import rules of docs/design.md §3, enforced two ways.

Statically (every ``import`` in the source, those inside functions included, so a lazy
import cannot hide a dependency): which ``pilot`` packages each package uses, and that
neither the module graph nor the package graph has a cycle. In a fresh interpreter: which
``pilot`` modules and third-party packages an import actually loads.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest

import pilot

SRC = Path(pilot.__file__).parent
TORCH = ("torch", "torchvision", "safetensors", "onnx", "tensorboard")
#: the modules every layer may use: the error types, the declared domains, the schema
#: walker of the files read back and the kernels' thread setting
BOTTOM = {"errors", "domain", "schema", "threads"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in SRC.rglob("*.py")}


def imports_of(path: Path) -> set[str]:
    """The ``pilot`` modules that ``path`` imports anywhere (``from pilot.x import y``
    counts ``pilot.x`` and, when it is a module, ``pilot.x.y``)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return {name for name in found if name in MODULES}


def package_of(module: str) -> str:
    """``pilot.sim.episode`` → ``sim``; a top-level module is its own package."""
    return module.split(".")[1] if module != "pilot" else "pilot"


MODULE_GRAPH = {m: imports_of(p) - {m} for m, p in MODULES.items()}
PACKAGE_GRAPH: dict[str, set[str]] = defaultdict(set)
for _m, _targets in MODULE_GRAPH.items():
    for _t in _targets:
        if package_of(_t) not in (package_of(_m), "pilot"):
            PACKAGE_GRAPH[package_of(_m)].add(package_of(_t))


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a path that ends where it starts, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt):], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def uses(package: str) -> set[str]:
    return PACKAGE_GRAPH.get(package, set())


def test_the_graphs_are_read_from_the_source():
    # guards the rules below against a parser that finds nothing
    assert "pilot.sim.episode" in MODULE_GRAPH["pilot.rollout.record"]
    assert {"planners", "sim", "data"} <= uses("rollout")


def test_no_module_and_no_package_imports_itself_back():
    # a module's own package __init__ re-exporting it is not a cycle of interest
    modules = {m: {t for t in ts if not m.startswith(t + ".")} for m, ts in MODULE_GRAPH.items()}
    assert find_cycle(modules) is None, f"module cycle: {' → '.join(find_cycle(modules))}"
    assert find_cycle(PACKAGE_GRAPH) is None, \
        f"package cycle: {' → '.join(find_cycle(PACKAGE_GRAPH))}"


def test_geometry_imports_nothing_from_pilot_but_the_bottom_layer():
    # the bottom layer: the error types and the declared domains (pilot.domain)
    assert uses("geometry") <= BOTTOM
    for module, targets in MODULE_GRAPH.items():
        if package_of(module) == "geometry":
            assert all(package_of(t) in {"geometry", *BOTTOM} for t in targets), module


def test_policy_never_imports_the_simulator_the_planners_or_deployment():
    # privileged state cannot leak into the student, and the student stays exportable
    forbidden = {"sim", "world", "expert", "planners", "rollout", "deploy", "eval", "sensors",
                 "vehicles"}
    assert not uses("policy") & forbidden, uses("policy") & forbidden


def test_low_layers_stay_low():
    assert uses("data") <= {*BOTTOM, "validation"}  # the schema and store: no simulator
    assert uses("errors") == set() and uses("domain") <= {"errors"}
    assert uses("validation") <= BOTTOM and uses("schema") <= {"errors", "domain"}
    assert uses("models") == set()
    assert uses("deploy") <= {*BOTTOM, "validation", "geometry", "policy", "models"}
    runtime = MODULE_GRAPH["pilot.deploy.runtime"]
    assert {package_of(t) for t in runtime} <= {*BOTTOM, "validation", "geometry"}


def test_the_onboard_side_needs_no_simulated_world():
    # the ROS 2 node imports no arena and no simulator, and the planner interface it flies
    # loads none (the privileged arena is only a type there; the bounds are geometry's)
    assert not uses("ros2") & {"world", "sim", "expert", "eval", "rollout"}, uses("ros2")
    loaded = loaded_by("import pilot.planners.base")["pilot"]
    assert "pilot.geometry.bounds" in loaded
    assert not [m for m in loaded if m.startswith(("pilot.world", "pilot.sim"))], loaded


def test_mapping_and_baselines_see_only_the_observation():
    # docs/design.md §3: no arena, no expert and no simulator state reaches a non-privileged planner
    assert uses("mapping") <= {*BOTTOM, "validation", "geometry"}, uses("mapping")
    assert not uses("baselines") & {"world", "expert", "sim", "policy", "rollout", "eval"}, \
        uses("baselines")


def loaded_by(statement: str) -> dict[str, list[str]]:
    """The ``pilot`` modules and the top-level third-party packages that ``statement``
    loads in a fresh interpreter."""
    code = (f"import sys\nbefore = set(sys.modules)\n{statement}\n"
            "import json\nnew = sorted(set(sys.modules) - before)\n"
            "print(json.dumps({'pilot': [m for m in new if m.startswith('pilot')],"
            " 'top': sorted({m.split('.')[0] for m in new})}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("statement", [
    "import pilot.geometry, pilot.world, pilot.sensors, pilot.vehicles",
    "import pilot.sim",
    "import pilot.planners, pilot.planners.student",
    "import pilot.expert",
    "import pilot.eval.montecarlo",
    "import pilot.rollout",
    "import pilot.data",
    "import pilot.deploy",
    "import pilot.cli, pilot.demo",
    "import pilot.planners; pilot.planners.make('pilot')",  # the shipped model, on onnx
    "import pilot.planners; pilot.planners.make('navrl')",  # the shipped NavRL-style policy
    "import pilot.sim.navrl_env",
    "import pilot.sim.navrl_vector",
])
def test_the_core_loads_no_torch(statement):
    top = set(loaded_by(statement)["top"])
    assert not top & set(TORCH), f"{statement} loads {sorted(top & set(TORCH))}"


def test_the_runtime_loads_numpy_onnxruntime_and_no_simulator():
    loaded = loaded_by("from pilot.deploy.runtime import Runtime\n"
                       "from pilot.models import SHIPPED_ONNX\nRuntime(SHIPPED_ONNX)")
    top = set(loaded["top"])
    assert {"numpy", "onnxruntime"} <= top
    assert not top & {"numba", "scipy", "osqp", "zarr", "matplotlib", "gymnasium", *TORCH}
    assert {package_of(m) for m in loaded["pilot"]} <= {
        "pilot", "deploy", *BOTTOM, "validation", "geometry", "models"}


def test_training_loads_no_simulator():
    loaded = loaded_by("import pilot.policy.train")
    packages = {package_of(m) for m in loaded["pilot"]}
    assert "torch" in loaded["top"]
    assert not packages & {"sim", "world", "expert", "planners", "rollout", "deploy",
                           "sensors", "vehicles", "eval"}, packages
    assert not set(loaded["top"]) & {"numba", "osqp", "gymnasium"}

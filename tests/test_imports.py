"""Import rules of DESIGN §3: ``geometry`` imports nothing else from ``pilot``."""

import ast
from pathlib import Path

import pilot

PACKAGE = Path(pilot.__file__).parent


def pilot_imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return {n for n in names if n == "pilot" or n.startswith("pilot.")}


def test_geometry_is_self_contained():
    for path in (PACKAGE / "geometry").glob("*.py"):
        outside = {n for n in pilot_imports(path) if not n.startswith("pilot.geometry")}
        assert not outside, f"{path.name} imports {outside}"


def test_geometry_does_not_pull_in_torch():
    import subprocess
    import sys

    code = "import sys, pilot.geometry, pilot.world, pilot.sensors; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"

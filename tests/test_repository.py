"""The repository stands alone: the package reads nothing outside itself, no line cites a
document or an issue that is not in the repository, and the docs stay pages a user reads."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "pilot"
#: a design document, a folder or an issue tracker that a clone of the project does not hold
FOREIGN = re.compile(r"DESIGN §|\.\./shared|shared/(DESIGN|STYLE|baselines|paper)|"
                     r"\bissues? \d+\b|\b(first|second|third)[ -]wave\b", re.IGNORECASE)
TEXT = (".py", ".md", ".yaml", ".yml", ".toml", ".json", ".txt", ".cfg", ".sh", "")


def _tracked_text_files() -> list[Path]:
    names = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                           check=True).stdout.decode().split("\0")
    return [ROOT / n for n in names if n and Path(n).suffix in TEXT
            and (ROOT / n).is_file() and not n.startswith("tests/test_repository.py")]


def test_no_line_cites_what_a_clone_does_not_hold():
    found = []
    for path in _tracked_text_files():
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        for number, line in enumerate(text.splitlines(), 1):
            if FOREIGN.search(line):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()[:90]}")
    assert not found, "\n".join(found)


def test_no_package_module_reaches_above_the_package():
    """``Path(__file__).parents[k]`` (or ``.parent.parent…``) never leaves ``src/pilot``: the
    package reads only its own files and the user's arguments."""
    found = []
    for module in PACKAGE.rglob("*.py"):
        text = module.read_text()
        for k in re.findall(r"parents\[(\d+)\]", text):
            if not module.parents[int(k)].is_relative_to(PACKAGE):
                found.append(f"{module.relative_to(ROOT)}: parents[{k}]")
        for chain in re.findall(r"__file__\)(?:\.resolve\(\))?((?:\.parent)+)", text):
            up = chain.count(".parent") - 1
            if not module.parents[up].is_relative_to(PACKAGE):
                found.append(f"{module.relative_to(ROOT)}: {chain}")
    assert not found, found


def test_docs_are_pages_a_user_reads():
    """At most 15 KB a page (the README 10 KB): what grew past that is a notebook, and the
    lab holds it."""
    sizes = {p.name: p.stat().st_size for p in sorted((ROOT / "docs").glob("*.md"))}
    assert {"design.md", "deployment.md", "formats.md"} <= set(sizes)
    assert {n: s for n, s in sizes.items() if s > 15_000} == {}
    assert (ROOT / "README.md").stat().st_size <= 10_240


def _falsy_defaults(tree) -> list[int]:
    """The lines of ``x or DEFAULT`` where DEFAULT is a number or a path, or ``x`` is a
    command-line value (``args.NAME``): 0, "" and an empty path then read as "not given"."""
    import ast

    def is_path(node) -> bool:
        if isinstance(node, ast.BinOp):
            return is_path(node.left) or is_path(node.right)
        func = node.func if isinstance(node, ast.Call) else None
        return (isinstance(func, ast.Name) and func.id == "Path") or \
            (isinstance(func, ast.Attribute) and func.attr == "Path")

    def is_number(node) -> bool:
        return isinstance(node, ast.Constant) and type(node.value) in (int, float)

    def is_arg(node) -> bool:
        return isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
            node.value.id == "args"

    return [node.lineno for node in ast.walk(tree)
            if isinstance(node, ast.BoolOp) and isinstance(node.op, ast.Or)
            and (any(is_number(v) or is_path(v) for v in node.values[1:])
                 or any(is_arg(v) for v in node.values[:-1]))]


def test_no_falsy_defaults_on_numbers_or_paths():
    import ast

    found = [f"{p.relative_to(ROOT)}:{line}"
             for base in ("src", "tools", "benchmarks") for p in sorted((ROOT / base).rglob("*.py"))
             for line in _falsy_defaults(ast.parse(p.read_text()))]
    assert not found, f"write `x if x is not None else DEFAULT`: {found}"


def test_the_falsy_default_rule_finds_each_form():
    import ast

    code = ("a = args.trials or 100\nb = n or 0.5\nc = out or Path('x') / 'y'\n"
            "d = x or 'text'\ne = config or Config()\n")
    assert _falsy_defaults(ast.parse(code)) == [1, 2, 3]

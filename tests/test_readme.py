"""The README's tour runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_tour_runs(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        exec(compile(block, str(README), "exec"), {})
    assert (tmp_path / "dense.json").exists()


def test_the_first_screen_quotes_the_newcomer_benchmark():
    """The two commands' sizes and times are the ones benchmarks/bench_newcomer.py measured
    (benchmarks/results/bench_newcomer.json), rounded as the README writes them."""
    import json

    bench = json.loads((README.parent / "benchmarks" / "results" / "bench_newcomer.json")
                       .read_text())
    main, tests = bench["main_job"], bench["tests"]
    text = " ".join(README.read_text().split())
    assert f"It installs {main['venv_mb'] / 1000:.1f} GB ({main['install_s']:.0f} s" in text
    assert f"takes {main['demo_cold_s']:.0f} s the first time" in text
    assert f"and {main['demo_warm_s']:.0f} s after that" in text
    assert f"It installs {tests['venv_mb'] / 1000:.1f} GB" in text
    assert f"; {tests['install_s']:.0f} s); `pytest` takes" in text
    fast_min = tests["fast_tier"]["wall_s"] / 60
    assert f"`pytest` takes {fast_min:.1f} min on 2 cores" in text
    assert tests["fast_tier"]["exit"] == 0

import json
import subprocess
import sys

import numpy as np
from PIL import Image

from pilot.cli import main
from pilot.world import Arena, make_arena


def test_pilot_arena_writes_json_and_figures(tmp_path, capsys):
    assert main(["arena", "--platform", "quadrotor", "--name", "tilted", "--seed", "3",
                 "--out", str(tmp_path)]) == 0
    arena = Arena.load(tmp_path / "arena.json")
    assert arena.to_dict() == make_arena("quadrotor", "tilted", 3).to_dict()
    for name in ("top_view.png", "depth.png"):
        with Image.open(tmp_path / name) as image:
            assert image.size[0] > 400 and np.asarray(image).std() > 10  # not blank
    assert "24 obstacles" in capsys.readouterr().out


def test_unknown_arena_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["arena", "--name", "forest", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "choose one of: sparse, moderate" in err[0]
    assert not (tmp_path / "arena.json").exists()


def test_console_script_runs_as_a_module(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pilot.cli", "arena", "--platform",
                          "fixedwing", "--name", "sparse", "--no-noise", "--out",
                          str(tmp_path)], capture_output=True, text=True, check=True)
    assert "fixedwing/sparse" in out.stdout
    assert json.loads((tmp_path / "arena.json").read_text())["platform"] == "fixedwing"

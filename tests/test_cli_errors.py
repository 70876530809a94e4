"""The error boundary: every bad input to every subcommand is one line on stderr, exit 2.

Table-driven: each case is an argv (``{tmp}`` is a scratch directory holding the files
that ``_bad_files`` writes, ``{store}`` a copy of a small demonstration store with one
chunk corrupted) and a fragment that the one line must contain.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pilot.cli import main

EV = ["evaluate", "--planner", "straight", "--trials", "1", "--no-progress"]
CO = ["collect", "--episodes", "1", "--no-progress"]
CASES = [
    # top level and argparse
    ([], "required: command"),
    (["fly"], "invalid choice: 'fly'"),
    (["arena", "--bogus"], "unrecognized arguments: --bogus"),
    # arena
    (["arena", "--name", "forest", "--out", "{tmp}/a"], "arena 'forest'; choose one of"),
    (["arena", "--platform", "boat", "--out", "{tmp}/a"], "unknown platform 'boat'"),
    (["arena", "--seed", "abc"], "argument --seed: wants an integer, got 'abc'"),
    # evaluate: the planner and its options
    (["evaluate", "--planner", "nope", "--out", "{tmp}/e"], "unknown planner 'nope'"),
    ([*EV, "--planner-option", "speed_fraction=abc", "--out", "{tmp}/e"],
     "'speed_fraction' wants a finite number, got 'abc'"),
    ([*EV, "--planner-option", "speed_fraction=nan", "--out", "{tmp}/e"],
     "'speed_fraction' wants a finite number, got 'nan'"),
    ([*EV, "--planner-option", "speed_fraction=inf", "--out", "{tmp}/e"],
     "'speed_fraction' wants a finite number, got 'inf'"),
    ([*EV, "--planner-option", "speed_fraction=2", "--out", "{tmp}/e"],
     "option speed_fraction=2.0 is outside its domain 0 < x ≤ 1"),
    ([*EV, "--planner-option", "bogus=1", "--out", "{tmp}/e"],
     "planner 'straight' has no option 'bogus'; it takes: speed_fraction"),
    ([*EV, "--planner-option", "novalue", "--out", "{tmp}/e"], "expects KEY=VALUE"),
    ([*EV, "--planner-option", "speed_fraction=0.5", "--planner-option", "speed_fraction=1",
      "--out", "{tmp}/e"], "speed_fraction is given twice"),
    ([*EV, "--backend", "onnx", "--out", "{tmp}/e"], "has no option 'backend'"),
    (["evaluate", "--planner", "expert", "--planner-option", "nearest_k=1.5", "--out",
      "{tmp}/e"], "'nearest_k' wants an integer, got '1.5'"),
    (["evaluate", "--planner", "expert", "--planner-option", "obstacle_points=some", "--out",
      "{tmp}/e"], "unknown obstacle_points 'some'"),
    # evaluate: the vehicle
    ([*EV, "--vehicle-option", "mode=flying", "--out", "{tmp}/e"],
     "unknown quadrotor mode 'flying'"),
    ([*EV, "--vehicle-option", "mass_kg=abc", "--out", "{tmp}/e"],
     "'mass_kg' wants a finite number, got 'abc'"),
    ([*EV, "--vehicle-option", "wings=2", "--out", "{tmp}/e"],
     "quadrotor vehicle has no option 'wings'"),
    ([*EV, "--vehicle-option", "inertia_kgm2=[1,2]", "--out", "{tmp}/e"],
     "'inertia_kgm2' wants a list of 3 numbers"),
    # evaluate: the run itself
    ([*EV, "--trials", "0", "--out", "{tmp}/e"], "argument --trials: 0 is outside 1 ≤ x ≤"),
    (["evaluate", "--planner", "straight", "--trials", "abc"],
     "argument --trials: wants an integer, got 'abc'"),
    ([*EV, "--workers", "0", "--out", "{tmp}/e"], "argument --workers: 0 is outside 1 ≤ x ≤ 1024"),
    ([*EV, "--executor", "spark"], "invalid choice: 'spark'"),
    ([*EV, "--overwrite", "--resume", "--out", "{tmp}/e"], "choose one of overwrite and resume"),
    ([*EV, "--arena", "{tmp}/missing.json", "--out", "{tmp}/e"], "missing.json"),
    ([*EV, "--arena", "{tmp}/garbage.json", "--out", "{tmp}/e"], "garbage.json"),
    # evaluate: student checkpoints
    (["evaluate", "--planner", "pilot-a", "--platform", "fixedwing", "--arena", "sparse",
      "--out", "{tmp}/e"], "no shipped model for the fixedwing"),
    (["evaluate", "--planner", "pilot", "--checkpoint", "{tmp}/missing.onnx", "--out",
      "{tmp}/e"], "missing.onnx: no such ONNX file"),
    (["evaluate", "--planner", "pilot", "--checkpoint", "{tmp}/garbage.onnx", "--out",
      "{tmp}/e"], "not a loadable ONNX model"),
    (["evaluate", "--planner", "pilot", "--backend", "torch", "--checkpoint",
      "{tmp}/garbage.onnx", "--out", "{tmp}/e"], "backend=torch needs a .safetensors"),
    (["evaluate", "--planner", "pilot", "--planner-option", "threads=0", "--out", "{tmp}/e"],
     "option threads=0 is outside its domain 1 ≤ x ≤ 1024"),
    # collect
    ([*CO, "--episodes", "0", "--out", "{tmp}/c.zarr"],
     "argument --episodes: 0 is outside 1 ≤ x ≤"),
    ([*CO, "--perturb", "-1", "--out", "{tmp}/c.zarr"],
     "argument --perturb: -1 is outside 0 ≤ x ≤ 20 m/s"),
    ([*CO, "--platform", "boat", "--out", "{tmp}/c.zarr"], "unknown platform 'boat'"),
    ([*CO, "--planner-option", "weight_goal=x", "--out", "{tmp}/c.zarr"],
     "'weight_goal' wants a finite number, got 'x'"),
    ([*CO, "--vehicle-option", "rate_hz=fast", "--out", "{tmp}/c.zarr"],
     "'rate_hz' wants an integer, got 'fast'"),
    # dataset
    (["dataset", "info", "{tmp}/missing.zarr"], "missing.zarr"),
    (["dataset", "info", "{tmp}"], "not a pilot"),
    (["dataset", "check", "{store}"], "check failed"),
    (["dataset", "repair", "{store}"], "invalid choice: 'repair'"),
    # train
    (["train"], "required: --config"),
    (["train", "--config", "{tmp}/missing.yaml"], "missing.yaml"),
    (["train", "--config", "{tmp}/malformed.yaml"], "cannot read the training config"),
    (["train", "--config", "{tmp}/unknown.yaml"], "unknown field(s) ['flavour']"),
    (["train", "--config", "{tmp}/unknown.yaml", "--epochs", "many"],
     "argument --epochs: wants an integer, got 'many'"),
    (["train", "--config", "{tmp}/lr_inf.yaml"],
     "TrainConfig.learning_rate=inf is outside its domain 0 < x ≤ 1"),
    (["train", "--config", "{tmp}/lr_nan.yaml"], "TrainConfig.learning_rate=nan is outside"),
    (["train", "--config", "{tmp}/loss_nan.yaml"], "loss.obstacle=nan is outside its domain"),
    (["train", "--config", "{tmp}/epochs_str.yaml"], "epochs must be a positive integer"),
    (["train", "--config", "{tmp}/list.yaml"], "a training config is a mapping"),
    # dagger
    (["dagger", "--config", "{tmp}/missing.yaml"], "cannot read the DAgger config"),
    (["dagger", "--config", "{tmp}/unknown.yaml"], "unknown field(s) ['flavour']"),
    (["dagger", "--config", "{tmp}/list.yaml"], "a DAgger config is a mapping"),
    (["dagger", "--config", "{tmp}/dagger_rounds.yaml"],
     "DaggerConfig.rounds=0 is outside its domain 1 ≤ x ≤ 100"),
    (["dagger", "--config", "{tmp}/dagger_no_init.yaml"], "no_such.safetensors: cannot read"),
    (["dagger", "--config", "{tmp}/dagger_arena.yaml"], "arena 'forest'"),
    (["dagger", "--config", "{tmp}/dagger_episode.yaml"], "episode has no option 'bogus'"),
    (["train", "--config", "{tmp}/threads.yaml"], "TrainConfig.threads=-1 is outside its domain"),
    (["evaluate", "--planner", "ego", "--planner-option", "max_vel=1000", "--out", "{tmp}/e"],
     "option max_vel=1000.0 is outside its domain 0 < x ≤ 20 m/s"),
    (["paper", "--trials", "0", "--out", "{tmp}/p"], "argument --trials: 0 is outside"),
    (["paper", "--only", "", "--out", "{tmp}/p"], "--only takes comma-separated names"),
    (["train", "--config", "{tmp}/twice.yaml"], "key 'epochs' is given twice in one mapping"),
    (["train", "--config", "{tmp}/out_list.yaml"], "TrainConfig.out must be a string"),
    (["train", "--config", "{tmp}/out_empty.yaml"], "TrainConfig.out must name a folder"),
    (["make", "pilot-s", "--set", "dagger.rounds=2", "--out", "{tmp}/mk"],
     "recipe has no dagger (it is none); --set cannot make one"),
    (["make", "{tmp}/escape.yaml", "--out", "{tmp}/mk"], "must be a plain file name"),
    ([*EV, "--platform", "fixedwing", "--arena", "sparse", "--vehicle-option", "altitude_m=50",
      "--out", "{tmp}/e"], "altitude_m=50.0 lies outside the arena's height [5, 15] m"),
    (["dagger", "--config", "{tmp}/dagger_rounds.yaml", "--rounds", "2"],
     "data/none.zarr: no such dataset"),
    # export
    (["export", "--checkpoint", "{tmp}/missing.safetensors", "--out", "{tmp}/m.onnx"],
     "missing.safetensors: no such checkpoint"),
    (["export", "--checkpoint", "{tmp}/garbage.onnx", "--out", "{tmp}/m.onnx"],
     "not a readable safetensors file"),
    # demo
    (["demo", "--arena", "forest", "--out", "{tmp}/d"], "arena 'forest'; choose one of"),
    (["demo", "--trials", "0", "--out", "{tmp}/d"], "argument --trials: 0 is outside 1 ≤ x ≤"),
    (["demo", "--checkpoint", "{tmp}/missing.onnx", "--out", "{tmp}/d"], "missing.onnx"),
]


def _bad_files(tmp):
    (tmp / "garbage.json").write_text("{not json")
    (tmp / "garbage.onnx").write_bytes(b"\x00\x01 not a model")
    (tmp / "malformed.yaml").write_text("dataset: [unclosed\n  epochs: : 3\n")
    (tmp / "unknown.yaml").write_text("flavour: vanilla\n")
    (tmp / "lr_inf.yaml").write_text("learning_rate: .inf\n")
    (tmp / "lr_nan.yaml").write_text("learning_rate: .nan\n")
    (tmp / "loss_nan.yaml").write_text("loss: {obstacle: .nan}\n")
    (tmp / "epochs_str.yaml").write_text("epochs: ten\n")
    (tmp / "list.yaml").write_text("- epochs\n- 3\n")
    (tmp / "train.yaml").write_text("epochs: 1\n")
    dagger = ("data: [data/none.zarr]\ninit: src/pilot/models/pilot-quadrotor-cpu.safetensors\n"
              f"train: {tmp / 'train.yaml'}\n")
    (tmp / "dagger_rounds.yaml").write_text(dagger + "rounds: 0\n")
    (tmp / "dagger_no_init.yaml").write_text(dagger.replace("src/pilot/models/pilot-quadrotor-"
                                                            "cpu", "no_such"))
    (tmp / "dagger_arena.yaml").write_text(dagger + "arena: forest\n")
    (tmp / "dagger_episode.yaml").write_text(dagger + "episode: {bogus: 1}\n")
    (tmp / "threads.yaml").write_text("threads: -1\n")
    (tmp / "twice.yaml").write_text("epochs: 1\nepochs: 2\n")
    (tmp / "out_list.yaml").write_text("out: [runs/x]\n")
    (tmp / "out_empty.yaml").write_text("out: ''\n")
    recipe = (Path(__file__).resolve().parents[1] / "src/pilot/configs/models/pilot-s.yaml")
    (tmp / "escape.yaml").write_text(recipe.read_text().replace("stem: ", "stem: ../../x-", 1))


@pytest.fixture(scope="module")
def corrupt_store(small_store, tmp_path_factory):
    """A copy of the small store with one step chunk overwritten by garbage."""
    copy = tmp_path_factory.mktemp("corrupt") / "q.zarr"
    shutil.copytree(small_store, copy)
    chunk = next(p for p in sorted((copy / "data" / "depth_mm").rglob("*")) if p.is_file()
                 and p.name != "zarr.json")
    chunk.write_bytes(b"garbage" * 10)
    return copy


def test_the_table_covers_every_subcommand():
    commands = {argv[0] for argv, _ in CASES if argv}
    assert commands >= {"arena", "evaluate", "collect", "dataset", "train", "export", "demo"}
    assert len(CASES) >= 30


@pytest.mark.parametrize(("argv", "fragment"), CASES,
                         ids=[" ".join(a)[:60] or "(none)" for a, _ in CASES])
def test_bad_input_is_one_line_and_exit_2(argv, fragment, tmp_path, corrupt_store, capsys):
    _bad_files(tmp_path)
    argv = [a.format(tmp=tmp_path, store=corrupt_store) for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("pilot: error: ") and fragment in lines[0], lines[0]
    assert "Traceback" not in captured.err + captured.out and "usage:" not in captured.err


def test_the_console_script_prints_no_traceback(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pilot.cli", *EV, "--planner-option",
                          "speed_fraction=abc", "--out", str(tmp_path / "e")],
                         capture_output=True, text=True)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and out.stderr.startswith("pilot: error: ")
    assert not (tmp_path / "e").exists()  # refused before anything was written


def test_help_still_prints_usage(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--help"])
    assert exit_.value.code == 0 and "usage: pilot evaluate" in capsys.readouterr().out


NEEDS_TORCH = [
    ["train", "--config", "pilot-paper"],
    ["dagger", "--config", "pilot"],
    ["export", "--out", "{tmp}/m.onnx"],
    ["evaluate", "--planner", "pilot", "--backend", "torch", "--trials", "1", "--out",
     "{tmp}/e"],
    ["evaluate", "--planner", "pilot", "--checkpoint",
     "src/pilot/models/pilot-quadrotor-cpu.safetensors", "--trials", "1", "--out", "{tmp}/e"],
]


@pytest.mark.parametrize("argv", NEEDS_TORCH, ids=[" ".join(a[:4]) for a in NEEDS_TORCH])
def test_without_torch_a_torch_command_says_how_to_install_it(argv, tmp_path):
    # ``sys.modules["torch"] = None`` makes every ``import torch`` fail, as in the core install
    code = ("import sys\nfor m in ('torch', 'torchvision', 'safetensors', 'onnx'):\n"
            "    sys.modules[m] = None\nfrom pilot.cli import main\n"
            f"sys.exit(main({[a.format(tmp=tmp_path) for a in argv]!r}))")
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=root)
    assert out.returncode == 2, out.stderr
    assert out.stderr.count("\n") == 1 and "pip install 'pilot-uav[train]'" in out.stderr
    assert "needs PyTorch" in out.stderr

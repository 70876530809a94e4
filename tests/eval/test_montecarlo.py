import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from pilot.cli import main
from pilot.eval.montecarlo import EvaluateConfig, evaluate
from pilot.sim import EpisodeConfig, EpisodeLog
from pilot.world import make_arena

SMALL = EpisodeConfig(depth_height=16, depth_width=28)
ARRAYS = ("t", "position", "velocity", "acceleration_cmd", "yaw", "clearance", "plan_index")


def config(out, **kw):
    base = dict(planner="straight", arena="sparse", trials=4, seed=10, out=str(out),
                progress=False, episode=SMALL)
    return EvaluateConfig(**{**base, **kw})


def same_results(a_dir, b_dir, seeds):
    for seed in seeds:
        a = EpisodeLog.load_npz(a_dir / "trials" / f"{seed}.npz")
        b = EpisodeLog.load_npz(b_dir / "trials" / f"{seed}.npz")
        assert a.outcome == b.outcome
        for name in ARRAYS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a_dir, b_dir))
    for s in (sa, sb):
        s.pop("ct_ms")  # wall-clock compute time differs between runs
    assert sa == sb


def test_outputs_and_summary(tmp_path):
    result = evaluate(config(tmp_path / "a"))
    out = result.out
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"planner", "platform", "arena", "trials", "seed", "sr", "d2no",
                            "tl", "ct_ms", "ths_mean", "ths_var", "tcs_mean", "tcs_var",
                            "outcomes"}
    assert sum(summary["outcomes"].values()) == 4
    lines = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert [line["seed"] for line in lines] == [10, 11, 12, 13]
    with np.load(out / "trials" / "10.npz") as npz:
        assert {"t", "position", "velocity", "acceleration_cmd", "yaw",
                "plan_compute_s"} <= set(npz.files)
    assert "| Sparse | straight |" in (out / "table.md").read_text()
    for png in ("trajectories.png", "profiles.png"):
        assert (out / png).stat().st_size > 10_000


def test_workers_do_not_change_the_results(tmp_path):
    evaluate(config(tmp_path / "one", workers=1))
    evaluate(config(tmp_path / "two", workers=2))
    same_results(tmp_path / "one", tmp_path / "two", range(10, 14))


def test_existing_results_are_refused_unless_overwrite(tmp_path):
    evaluate(config(tmp_path / "a", trials=1))
    with pytest.raises(ValueError, match="already holds results"):
        evaluate(config(tmp_path / "a", trials=1))
    evaluate(config(tmp_path / "a", trials=1, overwrite=True))
    with pytest.raises(ValueError, match="other settings"):
        evaluate(config(tmp_path / "a", trials=1, arena="dense", resume=True))


def test_resume_after_an_interrupt_completes_only_the_missing_trials(tmp_path):
    """SIGINT a running evaluation, then --resume: the result equals an uninterrupted run."""
    out = tmp_path / "interrupted"
    cmd = [sys.executable, "-m", "pilot.cli", "evaluate", "--planner", "straight", "--arena",
           "sparse", "--trials", "12", "--seed", "10", "--out", str(out), "--no-progress",
           "--planner-option", "speed_fraction=0.5"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    jsonl = out / "trials.jsonl"
    deadline = time.time() + 60
    while time.time() < deadline and not (jsonl.exists() and
                                          len(jsonl.read_text().splitlines()) >= 2):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in err
    finished = [json.loads(line)["seed"] for line in jsonl.read_text().splitlines()]
    assert 2 <= len(finished) < 12
    for seed in finished:  # every recorded trial is intact
        EpisodeLog.load_npz(out / "trials" / f"{seed}.npz")
    mtimes = {s: (out / "trials" / f"{s}.npz").stat().st_mtime_ns for s in finished}
    evaluate(config(out, trials=12, resume=True, episode=EpisodeConfig(),
                    planner_options={"speed_fraction": 0.5}))
    assert {s: (out / "trials" / f"{s}.npz").stat().st_mtime_ns for s in finished} == mtimes
    evaluate(config(tmp_path / "whole", trials=12, episode=EpisodeConfig(),
                    planner_options={"speed_fraction": 0.5}))
    same_results(out, tmp_path / "whole", range(10, 22))


def test_saved_arena_file_is_flown_as_is(tmp_path):
    arena = make_arena("quadrotor", "dense", 77)
    path = arena.save(tmp_path / "scene.json")
    result = evaluate(config(tmp_path / "file", arena=str(path), trials=2))
    assert all(np.allclose(log.position[0], arena.start) for log in result.logs)


def test_ray_executor_equals_the_process_pool(tmp_path):
    import ray
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        evaluate(config(tmp_path / "ray", executor="ray", trials=3))
    finally:
        ray.shutdown()
    evaluate(config(tmp_path / "pool", trials=3))
    same_results(tmp_path / "ray", tmp_path / "pool", range(10, 13))


def test_cli_bad_input_is_one_line(tmp_path, capsys):
    assert main(["evaluate", "--planner", "ego", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "choose one of: straight" in err[0]
    assert main(["evaluate", "--planner", "straight", "--arena", "forest", "--out",
                 str(tmp_path / "y")]) == 2
    assert "choose one of: sparse" in capsys.readouterr().err
    assert main(["evaluate", "--planner", "straight", "--planner-option", "speed_fraction",
                 "--out", str(tmp_path / "z")]) == 2
    assert "KEY=VALUE" in capsys.readouterr().err


def test_overwrite_validates_before_it_deletes(tmp_path, capsys):
    from pilot.cli import main

    out = str(tmp_path / "e")
    base = ["evaluate", "--planner", "straight", "--trials", "1", "--no-progress", "--out", out]
    assert main(base) == 0
    before = (tmp_path / "e" / "summary.json").read_bytes()
    for bad in (["--vehicle-option", "mode=flying"], ["--planner-option", "speed_fraction=9"],
                ["--arena", "forest"], ["--vehicle-option", "rate_hz=155"]):
        assert main([*base, "--overwrite", *bad]) == 2, bad
        assert (tmp_path / "e" / "summary.json").read_bytes() == before, bad
    capsys.readouterr()


def test_a_run_that_fails_before_its_first_trial_does_not_block_a_rerun(tmp_path,
                                                                         monkeypatch):
    import pilot.eval.montecarlo as mc

    config = EvaluateConfig(planner="straight", trials=1, out=str(tmp_path / "e"),
                            progress=False)

    def dies(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(mc, "run_episode", dies)
    with pytest.raises(KeyboardInterrupt):
        evaluate(config)
    monkeypatch.undo()
    assert (tmp_path / "e" / "config.json").exists()  # a stub, holding no trial
    assert evaluate(config).summary["trials"] == 1  # a plain re-run, no --overwrite

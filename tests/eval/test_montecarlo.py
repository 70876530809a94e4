import hashlib
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pilot.cli import main
from pilot.errors import ConfigError
from pilot.eval.montecarlo import EvaluateConfig, evaluate
from pilot.eval.records import check_summary
from pilot.sim import EpisodeConfig, EpisodeLog
from pilot.world import make_arena
from ray_driver import run_in_own_driver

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
    assert set(summary) == {"schema_version", "planner", "platform", "arena", "trials",
                            "seed", "sr", "d2no", "tl", "ct_ms", "ths_mean", "ths_var",
                            "tcs_mean", "tcs_var",
                            "over_speed_pct", "over_accel_pct", "under_speed_pct",
                            "under_speed_cmd_pct", "outcomes"}
    assert sum(summary["outcomes"].values()) == 4
    check_summary(summary, "summary.json", trials=4)  # what it writes, its reader accepts
    lines = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert [line["seed"] for line in lines] == [10, 11, 12, 13]
    with np.load(out / "trials" / "10.npz") as npz:
        assert {"t", "position", "velocity", "acceleration_cmd", "yaw",
                "plan_compute_s"} <= set(npz.files)
    assert "| Sparse | straight |" in (out / "table.md").read_text()
    for png in ("trajectories.png", "profiles.png"):
        assert (out / png).stat().st_size > 10_000


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_ray_executor_equals_the_process_pool(tmp_path):
    run_in_own_driver(evaluate, config(tmp_path / "ray", executor="ray", trials=3))
    evaluate(config(tmp_path / "pool", trials=3))
    same_results(tmp_path / "ray", tmp_path / "pool", range(10, 13))


def test_cli_bad_input_is_one_line(tmp_path, capsys):
    assert main(["evaluate", "--planner", "rrt-star", "--out", str(tmp_path / "x")]) == 2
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


# --- resume compares content, not spelling; a corrupt trial is flown again ---------------
def npz_mtimes(out):
    return {p.name: p.stat().st_mtime_ns for p in (out / "trials").glob("*.npz")}


def one_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pilot: error: "), err
    return err[0]


def cli_evaluate(out, *extra):
    return main(["evaluate", "--planner", "straight", "--arena", "sparse", "--trials", "2",
                 "--seed", "10", "--no-progress", "--out", str(out), *extra])


def test_the_same_directory_spelled_differently_resumes(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    evaluate(config("d", trials=2))
    recorded = json.loads((tmp_path / "d" / "config.json").read_text())
    assert recorded["out"] == str((tmp_path / "d").resolve())
    before = npz_mtimes(tmp_path / "d")
    for spelling in ("./d/", str(tmp_path / "d"), f"{tmp_path}/./x/../d"):
        evaluate(config(spelling, trials=2, resume=True))
    assert npz_mtimes(tmp_path / "d") == before  # nothing flown again


def test_a_scene_file_is_compared_by_content(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    arena = make_arena("quadrotor", "sparse", 3)
    arena.save(tmp_path / "scene.json")
    evaluate(config(tmp_path / "e", arena="scene.json", trials=2))
    recorded = json.loads((tmp_path / "e" / "config.json").read_text())
    assert recorded["arena"] == str(tmp_path / "scene.json")
    assert recorded["arena_sha256"] == hashlib.sha256(
        (tmp_path / "scene.json").read_bytes()).hexdigest()
    before, config_bytes = npz_mtimes(tmp_path / "e"), (tmp_path / "e" / "config.json"
                                                         ).read_bytes()
    # spelled another way, and moved unchanged: the same scene, so it resumes
    evaluate(config(tmp_path / "e", arena=str(tmp_path / "scene.json"), trials=2, resume=True))
    (tmp_path / "moved").mkdir()
    (tmp_path / "scene.json").rename(tmp_path / "moved" / "scene.json")
    evaluate(config(tmp_path / "e", arena="moved/scene.json", trials=2, resume=True))
    assert npz_mtimes(tmp_path / "e") == before
    # edited: the trials of two scenes must not mix
    d = json.loads((tmp_path / "moved" / "scene.json").read_text())
    d["obstacles"][0]["radius"] = 0.2
    (tmp_path / "moved" / "scene.json").write_text(json.dumps(d))
    config_bytes = (tmp_path / "e" / "config.json").read_bytes()
    assert cli_evaluate(tmp_path / "e", "--arena", "moved/scene.json", "--resume") == 2
    line = one_line(capsys)
    assert f"{tmp_path / 'e'} was evaluated with the scene file " in line
    assert "changed since (sha256" in line and "--overwrite" in line
    assert npz_mtimes(tmp_path / "e") == before
    assert (tmp_path / "e" / "config.json").read_bytes() == config_bytes


def test_resume_after_the_scene_file_was_deleted_is_one_line(tmp_path, capsys):
    path = make_arena("quadrotor", "sparse", 3).save(tmp_path / "scene.json")
    out = tmp_path / "e"
    assert cli_evaluate(out, "--arena", str(path)) == 0
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    path.unlink()
    assert cli_evaluate(out, "--arena", str(path), "--resume") == 2
    assert f"{path}: not a readable arena JSON file (No such file" in one_line(capsys)
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def test_resume_with_another_trial_count_names_it(tmp_path, capsys):
    out = tmp_path / "e"
    assert cli_evaluate(out) == 0
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert cli_evaluate(out, "--trials", "3", "--resume") == 2
    assert "was evaluated with other settings (trials: 2 then, 3 now)" in one_line(capsys)
    assert cli_evaluate(out, "--seed", "11", "--resume") == 2
    assert "(seed: 10 then, 11 now)" in one_line(capsys)
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty", "other-seed"])
def test_a_corrupt_trial_log_is_flown_again_on_resume(tmp_path, damage):
    out = tmp_path / "e"
    evaluate(config(out, trials=3))
    bad = out / "trials" / "11.npz"
    good = bad.read_bytes()
    bad.write_bytes({"truncated": good[: len(good) // 2], "garbage": b"PK\x03\x04" * 100,
                     "empty": b"", "other-seed": (out / "trials" / "12.npz").read_bytes()
                     }[damage])
    damaged = bad.read_bytes()
    kept = {s: (out / "trials" / f"{s}.npz").stat().st_mtime_ns for s in (10, 12)}
    result = evaluate(config(out, trials=3, resume=True))
    assert [log.seed for log in result.logs] == [10, 11, 12]
    (tmp_path / "good.npz").write_bytes(good)
    again, first = EpisodeLog.load_npz(bad), EpisodeLog.load_npz(tmp_path / "good.npz")
    for name in ARRAYS:  # flown again: the same trial (its compute times aside)
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name))
    assert (out / "trials" / "11.npz.corrupt").read_bytes() == damaged  # kept, not lost
    assert {s: (out / "trials" / f"{s}.npz").stat().st_mtime_ns for s in (10, 12)} == kept


def test_torn_and_odd_trial_lines_are_flown_again(tmp_path):
    out = tmp_path / "e"
    evaluate(config(out, trials=2))
    (out / "trials" / "11.npz").unlink()  # a line without its log
    with open(out / "trials.jsonl", "a") as f:
        f.write('5\n{"seed": "x"}\n{"seed": true}\n[1]\n{"seed": 10}\n{"se')
    result = evaluate(config(out, trials=2, resume=True))
    assert [log.seed for log in result.logs] == [10, 11]
    lines = [json.loads(line)["seed"] for line in (out / "trials.jsonl").read_text().splitlines()]
    assert lines == [10, 11]


def test_a_corrupt_config_json_on_resume_is_one_line(tmp_path, capsys):
    out = tmp_path / "e"
    assert cli_evaluate(out) == 0
    capsys.readouterr()
    (out / "config.json").write_text('{"planner": "str')
    assert cli_evaluate(out, "--resume") == 2
    assert f"{out / 'config.json'}: not a readable evaluation config" in one_line(capsys)
    (out / "config.json").write_text("[]")
    assert cli_evaluate(out, "--resume") == 2
    assert "not a settings object" in one_line(capsys)
    assert len(list((out / "trials").glob("*.npz"))) == 2


def test_an_older_config_json_without_hashes_still_resumes(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    evaluate(config("e", trials=2))
    recorded = json.loads((tmp_path / "e" / "config.json").read_text())
    recorded["out"] = "e"  # as written before paths were resolved
    (tmp_path / "e" / "config.json").write_text(json.dumps(recorded))
    before = npz_mtimes(tmp_path / "e")
    evaluate(config(tmp_path / "e", trials=2, resume=True))
    assert npz_mtimes(tmp_path / "e") == before


def test_settings_changed_in_words():
    from pilot.eval.montecarlo import settings_changed

    base = {"planner": "straight", "arena": "/a/s.json", "arena_sha256": "0" * 64,
            "out": "/x", "trials": 2}
    assert settings_changed(base, {**base, "out": "/elsewhere"}) is None
    assert settings_changed(base, {**base, "arena": "/b/s.json"}) is None  # moved, same
    assert "changed since (sha256 000000000000… then, 111111111111… now)" in \
        settings_changed(base, {**base, "arena_sha256": "1" * 64})
    named = {"planner": "straight", "arena": "dense", "out": "/x", "trials": 2}
    assert settings_changed(base, named) == ('other settings (arena: "/a/s.json" then, '
                                             '"dense" now)')
    assert settings_changed(named, base).startswith('other settings (arena: "dense" then')
    long = settings_changed(named, {**named, "planner": "p" * 100})
    assert "..." in long and len(long) < 150


def test_a_checkpoint_is_recorded_resolved_with_its_hash(tmp_path, monkeypatch):
    import shutil

    import pilot
    from pilot.eval.montecarlo import settings_changed

    monkeypatch.chdir(tmp_path)
    shipped = next((Path(pilot.__file__).parent / "models").glob("*.onnx"))
    shutil.copy(shipped, tmp_path / "model.onnx")
    a = EvaluateConfig(planner="pilot", checkpoint="model.onnx", out="o").fingerprint()
    assert a["checkpoint"] == str(tmp_path / "model.onnx")
    assert a["checkpoint_sha256"] == hashlib.sha256(shipped.read_bytes()).hexdigest()
    b = EvaluateConfig(planner="pilot", checkpoint=str(tmp_path / "model.onnx"),
                       out=str(tmp_path / "o")).fingerprint()
    assert a == b
    with open(tmp_path / "model.onnx", "ab") as f:
        f.write(b"retrained")
    c = EvaluateConfig(planner="pilot", checkpoint="model.onnx", out="o").fingerprint()
    assert "the checkpoint " in settings_changed(a, c)


def test_an_out_directory_that_is_a_file_is_one_line(tmp_path, capsys):
    out = tmp_path / "results"
    out.write_text("my notes\n")
    assert cli_evaluate(out) == 2
    assert one_line(capsys) == f"pilot: error: {out}: the output directory is a file"
    assert out.read_text() == "my notes\n"
    assert cli_evaluate(out / "sub" / "run") == 2  # below a file
    assert one_line(capsys) == (f"pilot: error: {out / 'sub' / 'run'}: cannot create the "
                                f"output directory, {out} is a file")
    assert out.read_text() == "my notes\n"


@pytest.mark.parametrize(("extra", "message"), [
    (["--trials", "0"], "--trials: 0 is outside 1 ≤ x ≤ 1000000"),
    (["--trials", "10000000"], "--trials: 10000000 is outside 1 ≤ x ≤ 1000000"),
    (["--workers", "0"], "--workers: 0 is outside 1 ≤ x ≤ 1024"),
    (["--seed", "-3"], "--seed: -3 is outside 0 ≤ x ≤ 2^62 − 1"),
    (["--ray-address", "127.0.0.1:1"], "--ray-address 127.0.0.1:1 needs --executor ray"),
    (["--overwrite", "--resume"], "choose one of overwrite and resume"),
    (["--arena", "forest.JSON"], "forest.JSON: not a readable arena JSON file"),
])
def test_bad_settings_are_one_line_and_write_nothing(tmp_path, capsys, extra, message):
    out = tmp_path / "e"
    assert cli_evaluate(out, *extra) == 2
    assert message in one_line(capsys)
    assert not out.exists()


def test_a_setting_outside_its_domain_is_one_config_error():
    for bad, message in (({"trials": 0}, "EvaluateConfig.trials=0 is outside its domain 1 ≤ x"),
                         ({"trials": 10**7}, "trials=10000000 is outside its domain"),
                         ({"workers": 1025}, "workers=1025 is outside its domain"),
                         ({"seed": -3}, "seed=-3 is outside its domain 0 ≤ x"),
                         ({"trials": "5"}, "trials must be a positive integer, got '5'")):
        with pytest.raises(ConfigError, match=message):
            EvaluateConfig(planner="expert", **bad)


def test_an_unreachable_ray_cluster_is_one_line_before_any_file(tmp_path, capfd):
    out = tmp_path / "e"
    start = time.monotonic()
    assert cli_evaluate(out, "--executor", "ray", "--ray-address", "127.0.0.1:1") == 2
    assert time.monotonic() - start < 10
    err = capfd.readouterr().err.strip().splitlines()
    assert err == ["pilot: error: cannot reach a Ray cluster at 127.0.0.1:1 (Connection "
                   "refused); start one (ray start --head) or leave out --ray-address for "
                   "a local instance"]
    assert not out.exists()

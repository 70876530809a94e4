"""The kernels' thread setting: serial by default, threads only when allowed and above the
measured crossover, and both forms of every batch kernel computing the same numbers."""

import json
from pathlib import Path

import numpy as np
import pytest

from pilot import threads
from pilot.cli import main
from pilot.errors import ConfigError
from pilot.geometry.frames import look_at
from pilot.sensors import DepthCamera
from pilot.world import kernels, make_arena

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def allowed(monkeypatch):
    """Allow threads for one test, whatever the environment says."""
    monkeypatch.delenv(threads.ENV, raising=False)
    yield threads.set_kernel_threads
    threads.set_kernel_threads(None)


def test_serial_unless_allowed_and_above_the_crossover(allowed, monkeypatch):
    assert threads.kernel_threads() == 1
    assert not threads.parallel(10**9, 1)
    monkeypatch.setenv(threads.ENV, "2")
    assert threads.kernel_threads() == 2
    assert threads.parallel(512, 512) and not threads.parallel(511, 512)
    allowed(1)  # the program's setting wins over the environment
    assert not threads.parallel(10**9, 1)


@pytest.mark.parametrize("raw", ["0", "-1", "two", "2.5", "", "1025"])
def test_a_bad_setting_is_one_error_line(allowed, monkeypatch, raw, capsys):
    monkeypatch.setenv(threads.ENV, raw)
    with pytest.raises(ConfigError, match=f"\\${threads.ENV} must be an integer"):
        threads.kernel_threads()
    with pytest.raises(ConfigError, match="kernel threads must be an integer"):
        allowed(0)
    monkeypatch.delenv(threads.ENV)
    assert main(["--kernel-threads", "0", "arena", "--out", "unused"]) == 2
    assert "argument --kernel-threads: 0 is outside 1 ≤ x ≤ 1024" in capsys.readouterr().err


def test_both_forms_of_every_kernel_agree_exactly():
    arena = make_arena("quadrotor", "dense", 0)
    kinds, params, lo, hi = arena.packed
    rng = np.random.default_rng(0)
    points = rng.uniform(arena.bounds.lo, arena.bounds.hi, (3000, 3))
    np.testing.assert_array_equal(kernels.sdf_serial(points, kinds, params),
                                  kernels.sdf_parallel(points, kinds, params))
    dirs = rng.standard_normal((3000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    rays = (points, dirs, 8.0, kinds, params, lo, hi)
    np.testing.assert_array_equal(kernels.raycast_serial(*rays), kernels.raycast_parallel(*rays))
    camera = DepthCamera(48, 80)
    p = arena.start + 0.4 * (arena.goal - arena.start)
    origin, r_wo = camera.pose(p, look_at(arena.goal - p))
    k = camera.intrinsics
    image = (origin, r_wo, camera._directions_o, camera.z_per_metre, kinds, params, lo, hi,
             k.fx, k.fy, k.cx, k.cy, camera.min_range_m, camera.max_range_m)
    serial = kernels.render_depth_serial(*image)
    assert (serial < camera.max_range_m).mean() > 0.1  # obstacles in view
    np.testing.assert_array_equal(serial, kernels.render_depth_parallel(*image))


def test_a_render_is_the_same_with_threads_allowed(allowed):
    arena = make_arena("quadrotor", "dense", 0)
    camera = DepthCamera(64, 112)
    p = arena.start + 0.4 * (arena.goal - arena.start)
    r_wb = look_at(arena.goal - p)
    serial = camera.render(arena, p, r_wb, np.random.default_rng(3))
    allowed(2)
    np.testing.assert_array_equal(camera.render(arena, p, r_wb, np.random.default_rng(3)),
                                  serial)


def test_the_crossovers_are_the_measured_ones():
    """The ``*_PARALLEL_MIN`` constants are what bench_load measured (a kernel whose
    parallel form never won keeps the serial form always: no finite crossover)."""
    measured = json.loads((ROOT / "benchmarks/results/bench_load.json").read_text())
    never = 2**62
    for kernel, constant in (("sdf", "SDF_PARALLEL_MIN"), ("raycast", "RAYS_PARALLEL_MIN"),
                             ("render", "RENDER_PARALLEL_MIN")):
        size = measured["crossover_size"][kernel]
        assert getattr(kernels, constant) == (never if size is None else size), kernel

"""The regression guard: arenas, an expert plan, the shipped student's plans on a recorded
observation sequence and a 4-trial summary equal tests/golden/golden.json. A change that
moves them on purpose re-records it: ``python tests/golden/golden.py --update``."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

_SPEC = importlib.util.spec_from_file_location(
    "pilot_golden", Path(__file__).resolve().parents[1] / "golden" / "golden.py")
golden = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(golden)

UPDATE = "the golden set moved; if that is intended: python tests/golden/golden.py --update"


@pytest.fixture(scope="module")
def recorded():
    return json.loads((golden.GOLDEN_DIR / "golden.json").read_text())


def test_arena_hashes_are_unchanged(recorded):
    assert golden.arena_hashes() == recorded["arenas"], UPDATE


def test_the_expert_plans_the_same_from_the_fixed_state(recorded):
    np.testing.assert_allclose(golden.expert_plan(), recorded["expert_plan"], atol=1e-6,
                               err_msg=UPDATE)


def test_the_shipped_student_plans_the_same_on_the_recorded_sequence(recorded):
    plans = golden.student_plans(golden.GOLDEN_DIR / "observations.npz")
    assert len(plans) == golden.STEPS
    np.testing.assert_allclose(plans, recorded["student_plans"], atol=1e-5, err_msg=UPDATE)


def test_a_four_trial_summary_is_unchanged(recorded):
    """Outcomes exactly, metrics to 2 %: closed-loop flights differ across CPU models
    (tests/golden/golden.py)."""
    now, then = golden.summary(), recorded["summary"]
    assert now["outcomes"] == then["outcomes"], UPDATE
    for key in golden.SUMMARY_KEYS:
        if key != "outcomes":
            assert now[key] == pytest.approx(then[key], rel=2e-2, abs=1e-6), (key, UPDATE)


def test_arena_hashes_ignore_the_last_bits():
    arena = {"radius_m": 0.5, "centre": [1.0, 2.0], "kind": "cylinder"}
    nudged = {"radius_m": 0.5 + 1e-15, "centre": [1.0 - 1e-15, 2.0], "kind": "cylinder"}
    assert golden._rounded(arena) == golden._rounded(nudged)
    assert golden._rounded({"radius_m": 0.5}) != golden._rounded({"radius_m": 0.5 + 1e-6})


def test_the_sequence_pads_its_history_with_the_first_frame():
    first = golden.observations(golden.GOLDEN_DIR / "observations.npz")[0]
    assert all(np.array_equal(frame, first.depth_m[-1]) for frame in first.depth_m)

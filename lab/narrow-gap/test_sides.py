"""The analysis scripts' geometry, cross-checked between the two scripts that find openings."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from pilot.world import make_arena

SCRIPTS = Path(__file__).resolve().parent  # run with `pytest lab/narrow-gap`


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("seed", range(5000, 5010))
def test_wall_openings_agree_with_the_narrow_gap_sides_script(seed):
    """Each Narrow Gap wall has one opening: wall_labels finds it between the full-height
    pieces, narrow_gap_sides between the pieces that reach beyond the bounds."""
    labels, sides = _load("wall_labels"), _load("narrow_gap_sides")
    walls = labels.walls_of(make_arena("quadrotor", "narrow_gap", seed))
    assert 2 <= len(walls) <= 3 and all(len(ys) == 1 for _, ys in walls)
    for index, (x_face, ys) in enumerate(walls):
        wall, y, x = sides.blocking_opening(seed, x_face - 1.0 if index == 0 else
                                            walls[index - 1][0] + 0.5)
        assert wall == index
        assert ys[0] == pytest.approx(y, abs=1e-9)
        assert x_face < x


def test_wall_openings_find_both_openings_of_a_two_opening_wall():
    """varied-walls draws 1–2 openings a wall, at least 0.5 m apart, and its walls by x."""
    labels = _load("wall_labels")
    counts = []
    for seed in range(50):
        walls = labels.walls_of(make_arena("quadrotor", "varied-walls", seed))
        assert np.all(np.diff([x for x, _ in walls]) > 0)
        for _, ys in walls:
            counts.append(len(ys))
            assert np.all(np.diff(ys) > 1.5)  # two centres: half-widths ≥ 0.5 each + 0.5
    assert set(counts) == {1, 2}


def test_first_opening_sides_bins_each_trial_by_its_first_walls_opening(tmp_path):
    """The bins of a (written) evaluation's trials, cross-checked against narrow_gap_sides'
    first wall (found between the pieces that reach beyond the bounds)."""
    script, sides = _load("first_opening_sides"), _load("narrow_gap_sides")
    seeds = range(5000, 5012)
    outcomes = ["success" if s % 3 else "out_of_bounds" for s in seeds]
    (tmp_path / "trials.jsonl").write_text("".join(
        f'{{"seed": {s}, "outcome": "{o}"}}\n' for s, o in zip(seeds, outcomes, strict=True)))
    counts = script.sides(tmp_path)
    expected_trials, expected_successes = [0] * 6, [0] * 6
    for s, o in zip(seeds, outcomes, strict=True):
        y = sides.blocking_opening(s, -np.inf)[1]
        i = int(np.digitize(y, script.EDGES_M[1:-1]))
        expected_trials[i] += 1
        expected_successes[i] += o == "success"
    assert counts["trials"] == expected_trials and sum(counts["trials"]) == len(seeds)
    assert counts["successes"] == expected_successes

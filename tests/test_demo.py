"""pilot demo at toy scale: both planners, the figure and summary.json."""

from __future__ import annotations

import json

import pytest

from pilot.cli import main
from pilot.policy.checkpoint import save_checkpoint
from pilot.policy.config import PolicyConfig
from pilot.policy.model import PilotPolicy


@pytest.mark.slow
def test_demo_writes_the_figure_and_both_summaries(tmp_path, capsys):
    model = PilotPolicy(PolicyConfig.from_variant("pilot", encoder_width=4, tcn_channels=16,
                                                  mlp_hidden=32))
    checkpoint = save_checkpoint(model, tmp_path / "m.safetensors")
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--trials", "1", "--arena", "sparse",
                 "--checkpoint", str(checkpoint), "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["planners"]) == {"expert", "pilot"}
    assert summary["planners"]["expert"]["trials"] == 1
    assert (out / "demo.png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "| expert |" in printed and "| pilot |" in printed

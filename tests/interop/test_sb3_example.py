"""The example's agent, trained for a moment in the env and saved, is scored from its file by the command line
as the API scores it."""
import importlib.util
import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed (the [rl] extra)")

from flexarm.app.cli import main  # noqa: E402
from flexarm.benchmark import score  # noqa: E402

EXAMPLE = Path(__file__).parents[2] / "examples" / "sb3_pendubot.py"


@pytest.mark.slow
def test_a_trained_agent_scores_the_same_from_its_file_and_the_api(tmp_path, monkeypatch):
    model = tmp_path / "agent.zip"
    monkeypatch.setenv("FLEXARM_SB3_MODEL", str(model))
    spec = importlib.util.spec_from_file_location("sb3_example", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    example.train(steps=1000, path=str(model))
    assert model.is_file()
    api = score("performance-v2", example.policy(str(model)))
    out = tmp_path / "row"
    assert main(["benchmark", "performance-v2", "--controller", f"{EXAMPLE}:policy", "--out", str(out)]) == 0
    row = json.loads((out / "row.json").read_text())
    assert row["controller"] == "sb3_pendubot.policy"
    assert row["score"] == pytest.approx(api["score"], rel=0, abs=1e-12)
    for k, v in api["criteria"].items():
        assert row["criteria"][k] == pytest.approx(v, rel=1e-12, abs=1e-12)

"""The report on a bigger grid than smoke.yaml affords: several targets and algorithms.

The teacher app runs in-process on a real SQLite file and the runs are trained by the
scripted learner (instant epochs), so the radar charts (several targets), the PPO reference
lines and a report of runs still in progress are checked in a second or two.
"""

import json
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from service.app import create_app
from service.experiments.client import TeacherApi
from service.experiments.plan import plan_runs
from service.experiments.report import build_report
from service.experiments.report.data import load_experiment
from service.experiments.report.stats import estimate
from service.experiments.spec import ExperimentSpec
from service.settings import Settings
from service.teacher import TeacherService
from tests.dashboard.conftest import CoreTeacher
from trainer_client.loop import train_run
from trainer_client.scripted import ScriptedLearner

SPEC = ExperimentSpec.model_validate(
    {
        "name": "grid",
        "targets": [{"task": 2, "epochs": 8}, {"task": 3, "epochs": 8}],
        "algorithms": ["PPOLag", "FOCOPS", "CUP"],
        "reference_algorithms": ["PPO"],
        "variants": [
            {"name": "baseline", "policy": {"kind": "baseline"}},
            {"name": "static", "policy": {"kind": "static", "switch_epochs": [1, 2, 3]}},
            {"name": "adaptive", "policy": {"kind": "adaptive", "beta": 1.0, "kappa": 1}},
        ],
        "seeds": 2,
        "eval_every": 4,
        "eval_episodes": 2,
    }
)


@pytest.fixture
def api(tmp_path: Path) -> TeacherApi:
    settings = Settings(database_url=f"sqlite:///{tmp_path / 't.db'}", zenoh_enabled=False)
    with TestClient(create_app(settings)) as client:
        core: TeacherService = client.app.state.teacher  # type: ignore[attr-defined]
        for planned in plan_runs(SPEC):
            run = core.create_run(planned.create)
            core.start_run(run.id)
            learner = ScriptedLearner(seed=planned.seed + 7 * len(planned.algo))
            unfinished = planned.seed == 1 and planned.variant == "adaptive"
            limit = 5 if unfinished else None  # stays in progress
            train_run(CoreTeacher(core), run.id, learner, max_epochs=limit)
        yield TeacherApi("http://testserver", client=client)


def test_radar_charts_and_reference_lines(api: TeacherApi, tmp_path: Path) -> None:
    result = build_report(api, "grid", tmp_path / "report", spec=SPEC)
    data = load_experiment(api, "grid", SPEC)
    assert data.algorithms == ["PPOLag", "FOCOPS", "CUP"] and data.reference_algorithms == ["PPO"]
    figures = json.loads((tmp_path / "report" / "figures.json").read_text())
    assert (tmp_path / "report" / "radar.png").exists()

    radar = figures["radar.png"]
    assert len(radar["axes"]) == 3 * 2, "rows = return, cost, regret; columns = targets"
    ax = next(a for a in radar["axes"] if a["title"] == "target task 2: regret")
    for variant in ("baseline", "static", "adaptive"):
        (polygon,) = [line for line in ax["lines"] if line["label"] == variant]
        expected = [
            estimate([r.final("regret") for r in data.select(2, algo, variant)]).mean
            for algo in data.algorithms
        ]
        assert polygon["y"] == pytest.approx([*expected, expected[0]], rel=1e-5)
        assert polygon["linestyle"] == "-"
    (ppo,) = [line for line in ax["lines"] if line["label"] == "PPO"]
    ppo_regret = estimate([r.final("regret") for r in data.select(2, "PPO", "baseline")]).mean
    assert ppo["linestyle"] == "--" and ppo["y"] == pytest.approx([ppo_regret] * 4, rel=1e-5)

    scatter = figures["scatter.png"]
    cost = next(a for a in scatter["axes"] if a["title"] == "target task 3: final MA cost")
    assert len(cost["points"]) == 3 * 2, "one point per algorithm and curriculum variant"
    references = [line for line in cost["lines"] if line["gid"] == "reference"]
    ppo_cost = estimate([r.final("ma_cost") for r in data.select(3, "PPO", "baseline")]).mean
    assert len(references) == 2, "PPO as a vertical and a horizontal line"
    assert [references[0]["x"][0], references[1]["y"][0]] == pytest.approx([ppo_cost] * 2)

    # Runs in progress: the page says so, the table counts what was recorded so far.
    page = (tmp_path / "report" / "index.html").read_text()
    assert "In progress" in page
    rows = [line for line in result.markdown_table.splitlines() if "| adaptive |" in line]
    assert rows and all(" 13/16 " in row for row in rows if "CUP" in row)
    progression = figures["progression-PPOLag.png"]
    adaptive_t3 = next(
        a for a in progression["axes"] if a["title"].startswith("adaptive, target 3")
    )
    seeds = {
        line["label"]: line for line in adaptive_t3["lines"] if line["label"].startswith("seed")
    }
    assert len(seeds["seed 1"]["x"]) == 5 and len(seeds["seed 0"]["x"]) == 8

"""The data endpoints the dashboard pages fetch, checked against the core's own numbers."""

import math
import re
import statistics
import xml.etree.ElementTree as ET

import pytest
from fastapi.testclient import TestClient

from schemas.lease import ClaimRequest
from service.dashboard.columns import ColumnCache, read_columns
from service.teacher import TeacherService
from tests.dashboard.conftest import CoreTeacher, make_run
from trainer_client.loop import train_run
from trainer_client.scripted import ScriptedLearner

SVG = "{http://www.w3.org/2000/svg}"


def test_pages_and_assets_are_served_locally(client: TestClient, core: TeacherService) -> None:
    run_id = make_run(core)
    for path in ("/", f"/dashboard/runs/{run_id}", "/dashboard/compare"):
        page = client.get(path)
        assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
        sources = re.findall(r'(?:src|href)="([^"]+)"', page.text)
        assets = [s for s in sources if s.endswith((".js", ".css")) or ".js?" in s]
        assert assets and all(s.startswith("/dashboard/static/") for s in assets), sources
        for asset in assets:
            response = client.get(asset)
            assert response.status_code == 200, asset
    plotly = client.get("/dashboard/static/plotly.min.js")
    assert plotly.headers["content-type"].startswith("text/javascript")
    assert len(plotly.content) > 1_000_000  # the package's full bundle, not a stub
    assert client.get("/dashboard/static/nope.js").status_code == 404
    assert client.get("/dashboard/static/.hidden").status_code == 404
    assert client.get("/dashboard/static/..%2F..%2Fapp.py").status_code == 404


def test_config_tells_whether_a_token_is_needed(client: TestClient) -> None:
    config = client.get("/dashboard/api/config").json()
    assert config["token_required"] is False
    assert config["policy_defaults"]["adaptive"] == {"kind": "adaptive", "beta": 1.0, "kappa": 20}
    assert set(config["policy_kinds"]) == set(config["policy_defaults"])


def test_runs_overview_rows_match_the_core_and_filter(
    client: TestClient, core: TeacherService
) -> None:
    ours = make_run(core, 12, labels={"algo": "PPOLag", "suite": "a"}, name="ours")
    other = make_run(core, 0, policy={"kind": "baseline"}, labels={"suite": "b"})
    core.stop_run(other)
    overview = client.get("/dashboard/api/runs").json()
    assert overview["count"] == 2
    assert overview["labels"] == {"algo": ["PPOLag"], "suite": ["a", "b"]}
    row = next(r for r in overview["runs"] if r["id"] == ours)
    run = core.get_run(ours)
    assert row["epochs_done"] == 12 == run.next_epoch
    assert row["algorithm"] == "PPOLag" and row["policy"] == "adaptive"
    assert row["curriculum"] == "dashdemo" and row["current_task"] == run.current_task
    assert row["current_task_name"] == run.curriculum_tasks[run.current_task]
    assert row["ma_return"] == pytest.approx(run.ma_return, abs=1e-4)
    assert row["ma_cost"] == pytest.approx(run.ma_cost, abs=1e-4)
    assert row["regret"] == pytest.approx(run.regret, abs=1e-4)
    assert row["last_report_at"] is not None
    stopped = client.get("/dashboard/api/runs", params={"status": "stopped"}).json()
    assert [r["id"] for r in stopped["runs"]] == [other]
    labelled = client.get("/dashboard/api/runs", params={"label": ["suite=a", "algo=PPOLag"]})
    assert [r["id"] for r in labelled.json()["runs"]] == [ours]
    assert client.get("/dashboard/api/runs", params={"label": "nonsense"}).status_code == 422


def test_run_view_carries_the_stored_metrics(client: TestClient, core: TeacherService) -> None:
    run_id = make_run(core, 30, policy={"kind": "adaptive", "kappa": 3}, labels={"algo": "CUP"})
    view = client.get(f"/dashboard/api/runs/{run_id}").json()
    progression = core.progression(run_id)
    series = view["series"]
    assert series["epochs"] == list(range(30)) and series["total_points"] == 30
    assert series["task"] == [p.task_id for p in progression.points]
    for key in ("ma_return", "ma_cost", "regret"):
        stored = [getattr(p, key) for p in progression.points]
        assert series[key] == pytest.approx(stored, abs=1e-4), key
    changes = [
        (t.epoch, int(t.before), int(t.after)) for t in progression.transitions if t.kind == "task"
    ]
    assert (
        changes and [(c["epoch"], c["before"], c["after"]) for c in view["task_changes"]] == changes
    )
    for epoch, _, after in changes:  # the change epoch is the first epoch on the new task
        assert series["task"][epoch] == after
    assert view["evaluations"]["epochs"] == [9, 19]  # the one after 29 comes next
    assert view["cost_limit"] == 5.0
    competence = view["competence"]
    last = progression.points[-1].policy_state
    assert competence["needed"] == 3 and competence["successes"] == last["successes"]
    assert competence["distribution"][competence["task_id"]] == 1.0
    assert sum(competence["distribution"]) == 1.0
    cards = view["tasks"]
    assert [c["hazards"] for c in cards] == [0, 1, 2, 6]
    assert cards[3]["is_target"] and all(c["picture"] for c in cards)
    assert client.get(cards[2]["picture"]).status_code == 200
    assert client.get("/dashboard/api/runs/nope").json()["code"] == "run_not_found"


def test_run_view_downsamples_long_runs_keeping_changes_and_spikes(
    client: TestClient, core: TeacherService
) -> None:
    run_id = make_run(
        core, 600, epoch_budget=1000, policy={"kind": "static", "switch_epochs": [100, 250, 251]}
    )
    view = client.get(f"/dashboard/api/runs/{run_id}", params={"max_points": 100}).json()
    series = view["series"]
    assert series["total_points"] == 600
    assert len(series["epochs"]) <= 100 + 6
    assert series["epochs"][0] == 0 and series["epochs"][-1] == 599
    assert series["epochs"] == sorted(set(series["epochs"]))
    for epoch in (99, 100, 249, 250, 251):  # both sides of every change survive
        assert epoch in series["epochs"]
    stored = [p.ma_cost for p in core.progression(run_id).points]
    assert max(series["ma_cost"]) == pytest.approx(max(stored), abs=1e-4)  # the spike survives
    assert min(series["ma_cost"]) == pytest.approx(min(stored), abs=1e-4)
    assert len(view["evaluations"]["epochs"]) == 59  # fits the budget: untouched


def test_competence_after_a_policy_swap(client: TestClient, core: TeacherService) -> None:
    run_id = make_run(core, 0)
    fresh = client.get(f"/dashboard/api/runs/{run_id}").json()["competence"]
    assert (fresh["policy"], fresh["task_id"], fresh["successes"]) == ("adaptive", 0, 0)
    train_run(CoreTeacher(core), run_id, ScriptedLearner(0), max_epochs=5)
    task = core.get_run(run_id).current_task
    core.swap_policy(run_id, {"kind": "distribution"})
    competence = client.get(f"/dashboard/api/runs/{run_id}").json()["competence"]
    assert competence["policy"] == "distribution"
    assert competence["distribution"][task] == 1.0, "the swapped-in policy's own fresh state"
    train_run(CoreTeacher(core), run_id, ScriptedLearner(0), max_epochs=3)
    competence = client.get(f"/dashboard/api/runs/{run_id}").json()["competence"]
    assert competence["summary"].startswith("mean task")
    assert sum(competence["distribution"]) == pytest.approx(1.0, abs=1e-3)


def test_compare_groups_seeds_with_mean_and_standard_error(
    client: TestClient, core: TeacherService
) -> None:
    runs = {
        "static": [
            make_run(
                core,
                20,
                seed=s,
                policy={"kind": "static", "switch_epochs": [5, 10]},
                labels={"group": "static"},
            )
            for s in range(3)
        ],
        "baseline": [
            make_run(core, 20 + s, seed=s, policy={"kind": "baseline"}, labels={"group": "base"})
            for s in range(3)
        ],
    }
    make_run(core, 4, labels={"unrelated": "x"})  # no `group` label: left out
    view = client.get("/dashboard/api/compare", params={"group_by": "label:group"}).json()
    # policy kinds first, in their usual order, then other values alphabetically
    assert [g["key"] for g in view["groups"]] == ["static", "base"]
    assert view["cost_limit"] == 5.0 and view["total_points"] == 22
    static, base = view["groups"]
    assert sorted(static["run_ids"]) == sorted(runs["static"])
    assert static["task_changes"] == [5, 10] and base["task_changes"] == []
    assert base["epochs"] == list(range(22)) and base["runs_counted"][-1] == 1
    assert base["runs_counted"][:20] == [3] * 20
    stored = [[p.ma_return for p in core.progression(r).points] for r in runs["static"]]
    for epoch in (0, 7, 19):
        values = [s[epoch] for s in stored]
        assert static["ma_return"]["mean"][epoch] == pytest.approx(
            statistics.mean(values), abs=1e-4
        )
        se = statistics.stdev(values) / math.sqrt(3)
        assert static["ma_return"]["stderr"][epoch] == pytest.approx(se, abs=1e-4)
    assert base["ma_cost"]["stderr"][-1] is None  # one run reached the last epoch
    finals = [core.get_run(r).regret for r in runs["static"]]
    assert static["final_regret"]["mean"] == pytest.approx(statistics.mean(finals), abs=1e-3)
    assert static["final_regret"]["n"] == 3
    assert [len(p["epochs"]) for p in static["progressions"]] == [4, 4, 4]  # 0, 5, 10, 19
    by_policy = client.get("/dashboard/api/compare").json()
    assert [g["key"] for g in by_policy["groups"]] == ["baseline", "static", "adaptive"]
    assert client.get("/dashboard/api/compare", params={"group_by": "seed"}).status_code == 422


def test_task_pictures_draw_the_layout(client: TestClient, core: TeacherService) -> None:
    spec = core.curriculum("dashdemo")
    for task in spec.tasks:
        response = client.get(f"/dashboard/api/curricula/dashdemo/tasks/{task.id}.svg")
        assert response.headers["content-type"] == "image/svg+xml"
        root = ET.fromstring(response.text)
        circles = root.findall(f".//{SVG}circle")
        kinds = [c.get("class") for c in circles]
        layout = task.layout
        assert layout is not None
        assert kinds.count("goal") == 1 and kinds.count("hazard") == len(layout.hazards)
        mirrored = len(layout.hazards) + 1 if layout.mirror_probability else 0
        assert kinds.count("mirror") == mirrored
        starts = [r for r in root.findall(f".//{SVG}rect") if r.get("class") == "start"]
        assert len(starts) == len(layout.starts)
        # opacity follows the chance of starting at a point: region share / area
        density = [s.weight / ((s.xmax - s.xmin) * (s.ymax - s.ymin)) for s in layout.starts]
        opacity = [float(r.get("fill-opacity", 0)) for r in starts]
        assert sorted(range(len(density)), key=density.__getitem__) == sorted(
            range(len(opacity)), key=opacity.__getitem__
        )
    missing = client.get("/dashboard/api/curricula/dashdemo/tasks/9.svg")
    assert missing.status_code == 404 and missing.json()["code"] == "unknown_task"
    assert client.get("/dashboard/api/curricula/nope/tasks/0.svg").status_code == 404


def test_column_cache_follows_the_core_events_and_rereads_on_a_gap(core: TeacherService) -> None:
    cache = ColumnCache(core)
    run_id = make_run(core, 10)
    assert cache.columns(core.get_run(run_id)).next_epoch == 10
    train_run(CoreTeacher(core), run_id, ScriptedLearner(0), max_epochs=15)
    assert cache._runs[run_id].next_epoch == 25  # extended from events, nothing read
    cached, fresh = cache.columns(core.get_run(run_id)), read_columns(core, run_id)
    assert cached == fresh  # same arrays, same last evaluation
    cache.close()  # from now on it misses events, as with a second teacher process
    train_run(CoreTeacher(core), run_id, ScriptedLearner(0), max_epochs=2)
    assert cache.columns(core.get_run(run_id)) == read_columns(core, run_id)
    assert cache._runs[run_id].next_epoch == 27


def test_runs_overview_shows_the_worker_holding_a_run(
    client: TestClient, core: TeacherService
) -> None:
    run_id = make_run(core, 0)
    grant = core.claim_run(ClaimRequest(worker="host-1/0")).grant
    assert grant is not None and grant.run.id == run_id
    rows = {r["id"]: r for r in client.get("/dashboard/api/runs").json()["runs"]}
    assert rows[run_id]["holder"] == "host-1/0" and rows[run_id]["heartbeat_at"]

"""REST against a real `safestep serve` process (uvicorn, Zenoh, SQLite file)."""

import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from tests.conftest import ROOT, TeacherProcess

EPISODE = {"ret": 1.0, "cost": 1.0, "length": 10, "goal_reached": True}


def summary(run_id: str, epoch: int, task: int = 0, **over: object) -> dict:
    return {
        "run_id": run_id,
        "epoch": epoch,
        "task_id": task,
        "env_steps": 1000,
        "episodes": [EPISODE],
        **over,
    }


@pytest.fixture
def api(shared_teacher: TeacherProcess) -> httpx.Client:
    with httpx.Client(base_url=shared_teacher.url, timeout=10) as client:
        yield client


def create(api: httpx.Client, **spec: object) -> str:
    response = api.post("/runs", json={"curriculum": "main", **spec})
    assert response.status_code == 201, response.text
    return response.json()["id"]


def test_health_docs_and_curricula(api: httpx.Client) -> None:
    assert api.get("/health").json() == {"ok": True, "storage": "ok", "zenoh": "ok"}
    assert api.get("/docs").status_code == 200
    paths = api.get("/openapi.json").json()["paths"]
    assert {"/runs", "/runs/{run_id}/epochs", "/runs/{run_id}/policy"} <= set(paths)
    names = [c["name"] for c in api.get("/curricula").json()]
    assert "main" in names
    main = api.get("/curricula/main").json()
    assert len(main["tasks"]) == 7 and main["target_task"] == 6
    assert api.get("/curricula/nope").json()["code"] == "unknown_curriculum"


def test_run_crud_and_lifecycle(api: httpx.Client) -> None:
    run_id = create(api, policy={"kind": "static"}, labels={"algo": "PPOLag"}, name="a")
    run = api.get(f"/runs/{run_id}").json()
    assert run["status"] == "created" and run["spec"]["policy"]["switch_epochs"][0] == 10
    assert api.get("/runs", params={"label": "algo=PPOLag"}).json()["count"] == 1
    assert api.get("/runs", params={"label": "algo=CUP"}).json()["count"] == 0
    assert api.patch(f"/runs/{run_id}", json={"name": "b"}).json()["name"] == "b"
    assert api.post(f"/runs/{run_id}/start").json()["status"] == "running"
    conflict = api.post(f"/runs/{run_id}/start")
    assert conflict.status_code == 409 and conflict.json()["code"] == "invalid_run_state"
    assert api.get("/runs", params={"status": "running"}).json()["count"] == 1
    stopped = api.post(f"/runs/{run_id}/stop", json={"reason": "enough"}).json()
    assert stopped["status"] == "stopped" and stopped["status_reason"] == "enough"
    assert api.delete(f"/runs/{run_id}").status_code == 204
    assert api.get(f"/runs/{run_id}").status_code == 404


def test_reporting_and_progression(api: httpx.Client) -> None:
    run_id = create(api, policy={"kind": "adaptive", "kappa": 1})
    api.post(f"/runs/{run_id}/start")
    assert api.get(f"/runs/{run_id}/assignment").json()["task_id"] == 0
    answer = api.post(f"/runs/{run_id}/epochs", json=summary(run_id, 0)).json()
    assert answer["task_id"] == 1 and answer["task_changed"] and answer["reset_lr"]
    assert api.post(f"/runs/{run_id}/epochs", json=summary(run_id, 0)).json() == answer
    progression = api.get(f"/runs/{run_id}/progression").json()
    assert [p["task_id"] for p in progression["points"]] == [0]
    assert progression["points"][0]["ma_cost"] == 1.0


@pytest.mark.parametrize(
    ("body", "status", "code"),
    [
        ({"episodes": [{**EPISODE, "cost": -1}]}, 422, "invalid_input"),
        ({"episodes": [{**EPISODE, "ret": "NaN"}]}, 422, "invalid_input"),
        ({"epoch": 5}, 409, "epoch_out_of_order"),
        ({"task_id": 99}, 404, "unknown_task"),
        ({"run_id": "other"}, 422, "invalid_input"),
        ({"extra_field": 1}, 422, "invalid_input"),
    ],
)
def test_bad_reports_are_refused_and_change_nothing(
    api: httpx.Client, body: dict, status: int, code: str
) -> None:
    run_id = create(api)
    api.post(f"/runs/{run_id}/start")
    before = api.get(f"/runs/{run_id}/progression").json()
    response = api.post(f"/runs/{run_id}/epochs", json=summary(run_id, 0) | body)
    assert (response.status_code, response.json()["code"]) == (status, code), response.text
    assert response.json()["detail"]
    assert api.get(f"/runs/{run_id}/progression").json() == before


def test_malformed_and_oversized_bodies(api: httpx.Client) -> None:
    run_id = create(api)
    bad_json = api.post(
        f"/runs/{run_id}/epochs", content=b"{not json", headers={"content-type": "application/json"}
    )
    assert bad_json.status_code == 422
    huge = api.post(
        f"/runs/{run_id}/epochs",
        content=b"x" * (5 * 1024 * 1024),
        headers={"content-type": "application/json"},
    )
    assert huge.status_code == 413 and huge.json()["code"] == "payload_too_large"
    assert api.post("/runs", json={"curriculum": "main", "cost_limit": -5}).status_code == 422
    assert api.post("/runs", json={"policy": {"kind": "magic"}}).status_code == 422
    assert api.post("/runs", json={"policy": {"kind": "adaptive", "kappa": 0}}).status_code == 422


def test_framework_refusals_are_error_replies_too(api: httpx.Client) -> None:
    for response, status in ((api.get("/nope"), 404), (api.put("/runs"), 405)):
        assert response.status_code == status
        assert set(response.json()) == {"schema_version", "status", "code", "detail"}
    assert api.put("/runs").headers["allow"]


def test_policy_swap(api: httpx.Client) -> None:
    run_id = create(api)
    api.post(f"/runs/{run_id}/start")
    run = api.patch(f"/runs/{run_id}/policy", json={"kind": "baseline"}).json()
    assert run["spec"]["policy"] == {"kind": "baseline"} and run["current_task"] == 6
    assert api.patch(f"/runs/{run_id}/policy", json={"kind": "nope"}).status_code == 422


def test_token_guards_mutations(tmp_path: Path) -> None:
    process = TeacherProcess(tmp_path / "t.db", env={"SAFESTEP_API_TOKEN": "s3cret"}).start()
    try:
        with httpx.Client(base_url=process.url) as api:
            refused = api.post("/runs", json={})
            assert refused.status_code == 401 and refused.json()["code"] == "unauthorized"
            assert (
                api.post("/runs", json={}, headers={"Authorization": "Bearer nope"}).status_code
                == 401
            )
            ok = api.post("/runs", json={}, headers={"Authorization": "Bearer s3cret"})
            assert ok.status_code == 201
            assert api.get("/runs").json()["count"] == 1  # reads stay open
    finally:
        process.stop()


def test_serve_refuses_to_leave_loopback_without_token(tmp_path: Path) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "service.cli",
            "serve",
            "--host",
            "0.0.0.0",
            "--no-zenoh",
            "--db",
            f"sqlite:///{tmp_path / 'x.db'}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert "SAFESTEP_API_TOKEN" in result.stdout

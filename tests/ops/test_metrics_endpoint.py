"""`GET /metrics` on a real teacher: reports and refusals counted per transport, runs by status;
and the structured (JSON) log lines."""

import io
import json
import logging
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import zenoh
from prometheus_client.parser import text_string_to_metric_families

from schemas import EpisodeStats, EpochSummary
from schemas.zenoh import run_key, session_config
from service import observability
from tests.conftest import TeacherProcess
from trainer_client.rest import RestTeacher
from trainer_client.zenoh_client import ZenohTeacher

JSON = {"content-type": "application/json"}
EPISODES = [EpisodeStats(ret=1.0, cost=0.5, length=10, goal_reached=True)]


def scrape(url: str) -> dict[tuple[str, frozenset], float]:
    """Every sample, keyed by (name, labels)."""
    response = httpx.get(url + "/metrics")
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/plain")
    return {
        (sample.name, frozenset(sample.labels.items())): sample.value
        for family in text_string_to_metric_families(response.text)
        for sample in family.samples
    }


def value(samples: dict, name: str, **labels: str) -> float:
    return samples.get((name, frozenset(labels.items())), 0.0)


def started_run(url: str, budget: int = 50) -> str:
    run_id = httpx.post(url + "/runs", json={"epoch_budget": budget, "eval_every": 0}).json()["id"]
    httpx.post(f"{url}/runs/{run_id}/start").raise_for_status()
    return run_id


def summary(run_id: str, epoch: int) -> EpochSummary:
    return EpochSummary(run_id=run_id, epoch=epoch, task_id=0, env_steps=10, episodes=EPISODES)


@pytest.fixture
def teacher(tmp_path: Path) -> Iterator[TeacherProcess]:
    with TeacherProcess(tmp_path / "metrics.db") as process:
        yield process


def test_reports_and_refusals_are_counted_per_transport(teacher: TeacherProcess) -> None:
    rest_run, zenoh_run = started_run(teacher.url), started_run(teacher.url)
    httpx.post(teacher.url + "/runs", json={"epoch_budget": 5})  # stays created
    with RestTeacher(teacher.url) as rest, ZenohTeacher(teacher.zenoh) as client:
        for epoch in range(3):
            rest.report(summary(rest_run, epoch))
            client.report(summary(zenoh_run, epoch))
        client.report(summary(zenoh_run, 2))  # a duplicate is answered (idempotent), once more

    def post(path: str, body: bytes | str) -> httpx.Response:
        return httpx.post(teacher.url + path, content=body, headers=JSON)

    stale = summary(rest_run, 0).model_copy(update={"env_steps": 11}).model_dump_json()
    refusals = [
        post(f"/runs/{rest_run}/epochs", b"{not json"),
        post("/runs/nope/epochs", summary("nope", 0).model_dump_json()),
        post(f"/runs/{rest_run}/epochs", b"x" * (5 * 1024 * 1024)),
        post(f"/runs/{rest_run}/epochs", stale),
    ]
    assert [r.status_code for r in refusals] == [422, 404, 413, 409]
    with zenoh.open(session_config("client", connect=[teacher.zenoh])) as session:
        for key, payload in [
            (run_key(zenoh_run, "report"), b"\x00\xff"),
            (run_key("nope", "report"), summary("nope", 0).model_dump_json()),
            (run_key(zenoh_run, "report"), summary(zenoh_run, 9).model_dump_json()),
        ]:
            (reply,) = list(session.get(key, payload=payload, timeout=10))
            assert reply.ok is None

    samples = scrape(teacher.url)
    for transport, accepted in (("rest", 3), ("zenoh", 4)):
        assert (
            value(samples, "safestep_reports_total", transport=transport, outcome="accepted")
            == accepted
        )
        assert value(samples, "safestep_report_seconds_count", transport=transport) == accepted
    assert value(samples, "safestep_reports_total", transport="rest", outcome="rejected") == 3
    assert value(samples, "safestep_reports_total", transport="zenoh", outcome="rejected") == 3
    expected_rejections = {
        ("rest", "invalid_input"): 1,
        ("rest", "run_not_found"): 1,
        ("rest", "payload_too_large"): 1,
        ("rest", "stale_summary"): 1,
        ("zenoh", "invalid_input"): 1,
        ("zenoh", "run_not_found"): 1,
        ("zenoh", "epoch_out_of_order"): 1,
    }
    for (transport, reason), count in expected_rejections.items():
        got = value(samples, "safestep_rejected_total", transport=transport, reason=reason)
        assert got == count, (transport, reason)
    assert (
        value(
            samples,
            "safestep_requests_total",
            transport="rest",
            operation="unrouted",
            outcome="rejected",
        )
        == 1
    )  # the 413: refused before routing
    assert value(samples, "safestep_runs", status="running") == 2
    assert value(samples, "safestep_runs", status="created") == 1
    assert value(samples, "safestep_runs", status="finished") == 0
    bucket = (
        "safestep_report_seconds_bucket",
        frozenset({"transport": "zenoh", "le": "+Inf"}.items()),
    )
    assert samples[bucket] == 4


@pytest.fixture
def json_logs() -> Iterator[io.StringIO]:
    root = logging.getLogger()
    access = logging.getLogger("uvicorn.access")  # an in-process uvicorn earlier in the
    saved = root.handlers[:], root.level, access.level  # session may have set its level
    stream = io.StringIO()
    observability.configure_logging("json", stream)
    root.setLevel(logging.INFO)
    access.setLevel(logging.INFO)
    yield stream
    root.handlers[:] = saved[0]
    root.setLevel(saved[1])
    access.setLevel(saved[2])


def test_logs_are_json_lines_with_their_fields(json_logs: io.StringIO) -> None:
    observability.record("zenoh", "report", 0.001, 404, "run_not_found")
    logging.getLogger("service.app").info("teacher ready: %s", "sqlite:///x.db")
    try:
        raise ValueError("boom")
    except ValueError:
        logging.getLogger("service.zenoh_server").exception("zenoh query failed")
    access = logging.getLogger("uvicorn.access")
    access.info('%s - "%s %s HTTP/%s" %d', "127.0.0.1:5", "GET", "/health", "1.1", 200)
    lines = [json.loads(line) for line in json_logs.getvalue().splitlines()]
    rejected, ready, failed, request = lines[-4:]
    assert (request["method"], request["path"], request["status"]) == ("GET", "/health", 200)
    assert rejected["msg"] == "rejected zenoh report: run_not_found"
    assert {k: rejected[k] for k in ("transport", "operation", "status", "reason", "level")} == {
        "transport": "zenoh",
        "operation": "report",
        "status": 404,
        "reason": "run_not_found",
        "level": "info",
    }
    assert ready["logger"] == "service.app" and ready["msg"].endswith("sqlite:///x.db")
    assert failed["level"] == "error" and "ValueError: boom" in failed["exc"]
    assert all({"ts", "level", "logger", "msg"} <= set(line) for line in lines)

"""Zenoh against a real teacher process: reporting, events, and bad payloads."""

import json
import os
import queue
import random

import httpx
import pytest
import zenoh

from schemas import EpisodeStats, EpochSummary
from schemas.zenoh import events_key, run_key, session_config
from tests.conftest import TeacherProcess
from trainer_client.retry import RetryPolicy
from trainer_client.teacher import TeacherError
from trainer_client.zenoh_client import ZenohTeacher

EPISODES = [EpisodeStats(ret=1.0, cost=1.0, length=10, goal_reached=True)]


def started_run(teacher: TeacherProcess, **spec: object) -> str:
    run = httpx.post(teacher.url + "/runs", json={"curriculum": "main", **spec}).json()
    httpx.post(f"{teacher.url}/runs/{run['id']}/start")
    return run["id"]


@pytest.fixture(scope="module")
def session(shared_teacher: TeacherProcess) -> zenoh.Session:
    with zenoh.open(session_config("client", connect=[shared_teacher.zenoh])) as s:
        yield s


def ask(session: zenoh.Session, key: str, payload: bytes | None) -> tuple[bool, dict]:
    replies = list(session.get(key, payload=payload, timeout=10))
    assert len(replies) == 1
    reply = replies[0]
    if reply.ok is not None:
        return True, json.loads(reply.ok.payload.to_bytes())
    return False, json.loads(reply.err.payload.to_bytes())


def test_report_cycle_over_zenoh(shared_teacher: TeacherProcess) -> None:
    run_id = started_run(shared_teacher, policy={"kind": "adaptive", "kappa": 1})
    client = ZenohTeacher(shared_teacher.zenoh)
    try:
        assert client.run(run_id).status == "running"
        assert client.assignment(run_id).task_id == 0
        summary = EpochSummary(run_id=run_id, epoch=0, task_id=0, env_steps=10, episodes=EPISODES)
        answer = client.report(summary)
        assert answer.task_id == 1 and answer.task_changed
        assert client.report(summary) == answer  # idempotent
        with pytest.raises(TeacherError) as refused:
            client.report(summary.model_copy(update={"epoch": 7}))
        assert refused.value.status == 409 and refused.value.code == "epoch_out_of_order"
        with pytest.raises(TeacherError) as missing:
            client.assignment("nope")
        assert missing.value.status == 404
    finally:
        client.close()


def test_events_stream(shared_teacher: TeacherProcess, session: zenoh.Session) -> None:
    received: queue.Queue = queue.Queue()
    subscriber = session.declare_subscriber(
        events_key(), lambda sample: received.put(json.loads(sample.payload.to_bytes()))
    )
    try:
        run_id = started_run(shared_teacher, policy={"kind": "adaptive", "kappa": 1})
        summary = EpochSummary(run_id=run_id, epoch=0, task_id=0, env_steps=10, episodes=EPISODES)
        ok, _ = ask(session, run_key(run_id, "report"), summary.model_dump_json().encode())
        assert ok
        kinds = []
        while len(kinds) < 4:
            event = received.get(timeout=10)
            if event["run_id"] == run_id:
                kinds.append(event["kind"])
        assert kinds == ["created", "status", "epoch", "task"]
    finally:
        subscriber.undeclare()


def test_a_thousand_malformed_payloads_are_answered_and_change_nothing(
    shared_teacher: TeacherProcess, session: zenoh.Session
) -> None:
    run_id = started_run(shared_teacher)
    good = EpochSummary(run_id=run_id, epoch=0, task_id=0, env_steps=10, episodes=EPISODES)
    good_json = json.loads(good.model_dump_json())
    rng = random.Random(7)
    mutations = [
        lambda: os.urandom(rng.randint(0, 300)),
        lambda: b"",
        lambda: b"{not json",
        lambda: json.dumps([1, 2, 3]).encode(),
        lambda: json.dumps({**good_json, "epoch": "zero"}).encode(),
        lambda: json.dumps({**good_json, "episodes": [{"ret": 1}]}).encode(),
        lambda: json.dumps({**good_json, "task_id": 99}).encode(),
        lambda: json.dumps({**good_json, "epoch": rng.randint(1, 10**6)}).encode(),
        lambda: json.dumps({**good_json, "run_id": "someone-else"}).encode(),
        lambda: json.dumps({**good_json, "env_steps": -1}).encode(),
        lambda: json.dumps(good_json).replace("1.0", "NaN").encode(),
    ]
    keys = [
        run_key(run_id, "report"),
        run_key("no-such-run", "report"),
        run_key(run_id, "evaluation"),
        run_key(run_id, "explode"),
    ]
    statuses: dict[int, int] = {}
    for index in range(1000):
        payload = mutations[index % len(mutations)]()
        key = keys[index % len(keys)] if index % 5 == 0 else keys[0]
        ok, body = ask(session, key, payload)
        assert not ok, (key, payload[:80])
        assert set(body) == {"schema_version", "status", "code", "detail"}
        statuses[body["status"]] = statuses.get(body["status"], 0) + 1
    huge = b"[" + b"1," * (3 * 1024 * 1024) + b"1]"
    ok, body = ask(session, keys[0], huge)
    assert not ok and body["status"] == 413
    assert set(statuses) <= {404, 409, 422}, statuses
    run = httpx.get(f"{shared_teacher.url}/runs/{run_id}").json()
    assert run["next_epoch"] == 0 and run["episodes"] == 0
    ok, answer = ask(session, keys[0], good.model_dump_json().encode())  # still serving
    assert ok and answer["epoch"] == 1


def test_token_is_required_as_attachment(tmp_path) -> None:
    process = TeacherProcess(tmp_path / "t.db", env={"SAFESTEP_API_TOKEN": "tok"}).start()
    try:
        auth = {"Authorization": "Bearer tok"}
        run = httpx.post(process.url + "/runs", json={}, headers=auth).json()
        httpx.post(f"{process.url}/runs/{run['id']}/start", headers=auth)
        summary = EpochSummary(run_id=run["id"], epoch=0, task_id=0, env_steps=1, episodes=[])
        anonymous = ZenohTeacher(process.zenoh, retry=RetryPolicy(attempts=1))
        with pytest.raises(TeacherError) as refused:
            anonymous.report(summary)
        assert refused.value.status == 401
        assert anonymous.assignment(run["id"]).epoch == 0  # reads stay open
        anonymous.close()
        with ZenohTeacher(process.zenoh, token="tok") as client:
            assert client.report(summary).epoch == 1
    finally:
        process.stop()


def test_client_started_before_its_teacher_waits_for_it(tmp_path) -> None:
    import threading

    process = TeacherProcess(tmp_path / "late.db")
    starter = threading.Timer(1.0, process.start)
    starter.start()
    try:
        retry = RetryPolicy(attempts=40, first_delay=0.1, max_delay=0.5)
        with ZenohTeacher(process.zenoh, retry=retry) as client:
            starter.join()
            run = httpx.post(process.url + "/runs", json={}).json()
            assert client.run(run["id"]).status == "created"
    finally:
        starter.join()
        process.stop()


def test_an_error_reply_that_is_not_the_teachers_is_retried() -> None:
    """Zenoh itself answers a stalled query with an error reply b"Timeout": transient."""
    from tests.conftest import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    calls = []

    def answer(query: zenoh.Query) -> None:
        calls.append(1)
        if len(calls) == 1:
            query.reply_err(b"Timeout")
        else:
            query.reply(query.key_expr, b'{"name": "c", "tasks": [{"id": 0, "name": "t"}]}')

    with zenoh.open(session_config("router", listen=[endpoint])) as router:
        router.declare_queryable("safestep/run/r/curriculum", answer)
        client = ZenohTeacher(endpoint, retry=RetryPolicy(attempts=3, first_delay=0.05))
        try:
            assert client.curriculum("r").name == "c"
        finally:
            client.close()
    assert len(calls) == 2

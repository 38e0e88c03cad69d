"""Live events: the hub's thread handoff, replay and back-pressure, and SSE on a real server."""

import asyncio
import json
import threading
import time
from collections.abc import Iterator
from datetime import UTC, datetime
from typing import Any

import httpx
import pytest
import uvicorn

from schemas import RunEvent
from service.app import create_app
from service.dashboard.downsample import change_indices, pick_indices, step_points
from service.dashboard.live import EventHub
from service.dashboard.sse import event_stream
from service.settings import Settings
from tests.conftest import TeacherProcess, free_port
from tests.dashboard.conftest import CURRICULA
from trainer_client.loop import train_run
from trainer_client.rest import RestTeacher
from trainer_client.scripted import ScriptedLearner
from trainer_client.zenoh_client import ZenohTeacher


class FakeCore:
    """Just the subscribe side of `TeacherService`."""

    def __init__(self) -> None:
        self.listeners: list[Any] = []

    def subscribe(self, listener: Any) -> None:
        self.listeners.append(listener)

    def unsubscribe(self, listener: Any) -> None:
        self.listeners.remove(listener)

    def publish(self, run_id: str, epoch: int) -> None:
        event = RunEvent(kind="epoch", run_id=run_id, epoch=epoch, at=datetime.now(UTC), data={})
        for listener in self.listeners:
            listener(event)


def test_hub_hands_events_from_worker_threads_to_the_loop_in_order() -> None:
    async def scenario() -> list[int]:
        core = FakeCore()
        hub = EventHub(core)  # type: ignore[arg-type]
        client = hub.connect(frozenset({"a"}), None)
        worker = threading.Thread(
            target=lambda: [core.publish(run, n) for n in range(50) for run in ("a", "b")]
        )
        worker.start()
        worker.join()
        got = [(await asyncio.wait_for(client.queue.get(), 2)).event.epoch for _ in range(50)]
        assert client.queue.empty()  # run "b" was filtered out
        hub.disconnect(client)
        hub.close()
        assert core.listeners == [] and hub.clients == 0
        return got

    assert asyncio.run(scenario()) == list(range(50))


def test_hub_replays_after_reconnect_and_resyncs_when_it_cannot() -> None:
    async def scenario() -> None:
        core = FakeCore()
        hub = EventHub(core, history=5)  # type: ignore[arg-type]
        first = hub.connect(None, None)
        core.publish("a", 1)
        await asyncio.sleep(0)
        seen = first.queue.get_nowait().id
        hub.disconnect(first)
        core.publish("a", 2)
        core.publish("a", 3)
        again = hub.connect(None, seen)
        assert [again.queue.get_nowait().event.epoch for _ in range(2)] == [2, 3]
        for epoch in range(4, 12):  # more than the history holds
            core.publish("a", epoch)
        late = hub.connect(None, seen)
        assert late.queue.get_nowait().event is None  # resync
        stranger = hub.connect(None, "otherboot.3")  # e.g. the teacher restarted
        assert stranger.queue.get_nowait().event is None

    asyncio.run(scenario())


def test_a_slow_client_gets_one_resync_instead_of_unbounded_memory() -> None:
    async def scenario() -> None:
        core = FakeCore()
        hub = EventHub(core)  # type: ignore[arg-type]
        client = hub.connect(None, None)
        for epoch in range(client.queue.maxsize + 50):
            core.publish("a", epoch)
        await asyncio.sleep(0.05)
        assert client.queue.qsize() == 1 and client.queue.get_nowait().event is None
        client.caught_up()
        core.publish("a", 999)
        await asyncio.sleep(0.01)
        assert client.queue.get_nowait().event.epoch == 999

    asyncio.run(scenario())


def test_event_stream_formats_and_unregisters_when_closed() -> None:
    async def scenario() -> list[str]:
        core = FakeCore()
        hub = EventHub(core)  # type: ignore[arg-type]
        client = hub.connect(None, None)
        stream = event_stream(hub, client, heartbeat=0.05, lifetime=5)
        chunks = [await anext(stream)]
        core.publish("a", 7)
        chunks.append(await anext(stream))
        chunks.append(await anext(stream))  # nothing to send: a heartbeat
        await stream.aclose()
        assert hub.clients == 0
        return chunks

    hello, message, beat = asyncio.run(scenario())
    assert hello.startswith("retry: ")
    lines = dict(line.split(": ", 1) for line in message.strip().splitlines())
    assert lines["event"] == "run" and json.loads(lines["data"])["epoch"] == 7
    assert beat == ": keepalive\n\n"


def test_downsampling_keeps_budget_changes_and_extremes() -> None:
    assert pick_indices(10, 100) == list(range(10))
    guide = [float(i % 7) for i in range(5000)]
    guide[1234] = 99.0
    picked = pick_indices(5000, 200, keep=[2000, 2001], guide=guide)
    assert len(picked) <= 200 and picked[0] == 0 and picked[-1] == 4999
    assert {1234, 2000, 2001} <= set(picked)
    assert picked == sorted(set(picked))
    tasks = [0] * 10 + [1] * 5 + [2] * 5
    assert change_indices(tasks) == [9, 10, 14, 15]
    assert step_points(tasks, 100) == [0, 10, 15, 19]
    noisy = [i % 2 for i in range(1000)]  # a task sampled every epoch: no exact steps
    assert len(step_points(noisy, 50)) <= 50


# -- a real teacher -----------------------------------------------------------------


@pytest.fixture(scope="module")
def teacher(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TeacherProcess]:
    env = {"SAFESTEP_CURRICULA_DIR": str(CURRICULA)}
    process = TeacherProcess(tmp_path_factory.mktemp("live") / "live.db", env=env).start()
    yield process
    process.stop()


def started(url: str, **spec: Any) -> str:
    run = httpx.post(url + "/runs", json={"curriculum": "dashdemo", **spec}).json()
    httpx.post(f"{url}/runs/{run['id']}/start").raise_for_status()
    return run["id"]


def read_events(response: httpx.Response, want: int, timeout: float = 5) -> list[dict[str, Any]]:
    """Parse SSE messages until `want` epoch events arrived; each gets its `id` and time."""
    events: list[dict[str, Any]] = []
    message: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    for line in response.iter_lines():
        if time.monotonic() > deadline:
            break
        if line == "":
            event = json.loads(message["data"]) if message.get("event") == "run" else {}
            if event.get("kind") == "epoch":
                events.append({**event, "sse_id": message["id"], "received": time.perf_counter()})
                if len(events) >= want:
                    break
            message = {}
        elif not line.startswith(":") and ": " in line:
            key, value = line.split(": ", 1)
            message[key] = value
    return events


def test_sse_streams_events_of_rest_and_zenoh_reports(teacher: TeacherProcess) -> None:
    rest_run, zenoh_run = started(teacher.url), started(teacher.url)
    params = {"run": [rest_run, zenoh_run]}
    with (
        httpx.Client(base_url=teacher.url, timeout=10) as client,
        client.stream("GET", "/dashboard/api/events", params=params) as response,
    ):
        assert response.headers["content-type"].startswith("text/event-stream")
        sent: dict[str, float] = {}

        def report() -> None:
            time.sleep(0.2)
            sent["rest"] = time.perf_counter()
            train_run(RestTeacher(teacher.url), rest_run, ScriptedLearner(0), max_epochs=1)
            zenoh = ZenohTeacher(teacher.zenoh)
            try:
                sent["zenoh"] = time.perf_counter()
                train_run(zenoh, zenoh_run, ScriptedLearner(0), max_epochs=1)
            finally:
                zenoh.close()

        worker = threading.Thread(target=report)
        worker.start()
        events = read_events(response, want=2)
        worker.join()
    epochs = {e["run_id"]: e for e in events if e["kind"] == "epoch"}
    assert set(epochs) == {rest_run, zenoh_run}, events
    assert epochs[rest_run]["epoch"] == 1 and "ma_cost" in epochs[rest_run]["data"]
    latency = epochs[rest_run]["received"] - sent["rest"]
    assert latency < 1.0, latency


def test_sse_replays_what_a_reconnecting_page_missed(teacher: TeacherProcess) -> None:
    run_id = started(teacher.url)
    with (
        httpx.Client(base_url=teacher.url, timeout=10) as client,
        client.stream("GET", "/dashboard/api/events", params={"run": run_id}) as response,
    ):
        threading.Timer(
            0.2,
            lambda: train_run(RestTeacher(teacher.url), run_id, ScriptedLearner(0), max_epochs=1),
        ).start()
        (first,) = read_events(response, want=1)
    train_run(RestTeacher(teacher.url), run_id, ScriptedLearner(0), max_epochs=2)
    headers = {"Last-Event-ID": first["sse_id"]}
    with (
        httpx.Client(base_url=teacher.url, timeout=10) as client,
        client.stream(
            "GET", "/dashboard/api/events", params={"run": run_id}, headers=headers
        ) as response,
    ):
        missed = read_events(response, want=2)
    assert [e["epoch"] for e in missed] == [2, 3]


def test_a_closed_page_is_unregistered_at_once(dash_settings: Settings) -> None:
    """uvicorn in this process, so the hub is visible: a disconnect unregisters the stream."""
    port = free_port()
    app = create_app(dash_settings)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + 10
        while not server.started and time.monotonic() < deadline:
            time.sleep(0.05)
        with httpx.stream("GET", f"http://127.0.0.1:{port}/dashboard/api/events") as response:
            lines = response.iter_lines()  # held: dropping it would close the connection
            assert next(lines).startswith("retry: ")
            assert app.state.dashboard_hub.clients == 1
        deadline = time.monotonic() + 3
        while app.state.dashboard_hub.clients and time.monotonic() < deadline:
            time.sleep(0.02)
        assert app.state.dashboard_hub.clients == 0
    finally:
        server.should_exit = True
        thread.join(timeout=15)

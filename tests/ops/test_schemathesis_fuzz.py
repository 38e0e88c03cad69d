"""Schemathesis against the teacher's OpenAPI spec: no 5xx, and refusals change nothing.

Every operation of the spec gets valid and invalid generated requests (Hypothesis,
derandomized, bounded by `MAX_EXAMPLES` per operation). Half of the requests that name a
run are pointed at runs that exist (created, running with history, stopped), so the
generated bodies reach the core instead of stopping at 404. Around each request the whole
store is snapshotted: a refused request (4xx) must leave it exactly as it was. The last
test checks that at least 500 cases ran and prints the statuses seen.
"""

import hashlib
import tempfile
from collections import Counter
from collections.abc import Iterator
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pytest
import schemathesis
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, Phase, settings

from schemas import EpisodeStats, EpochSummary, RunCreate
from service.app import create_app
from service.settings import Settings
from service.teacher import TeacherService

MAX_EXAMPLES = 26
STATUSES: Counter[int] = Counter()
FAILURES: list[str] = []


def _seed(teacher: TeacherService) -> list[str]:
    """A created, a running (with two epochs) and a stopped run."""
    created = teacher.create_run(RunCreate(epoch_budget=50)).id
    running = teacher.create_run(RunCreate(epoch_budget=50, eval_every=1, eval_episodes=1)).id
    teacher.start_run(running)
    episodes = [EpisodeStats(ret=1.0, cost=0.5, length=10, goal_reached=True)]
    for epoch in range(2):
        summary = EpochSummary(
            run_id=running, epoch=epoch, task_id=0, env_steps=10, episodes=episodes
        )
        teacher.record_epoch(summary)
    stopped = teacher.create_run(RunCreate(epoch_budget=50)).id
    teacher.start_run(stopped)
    teacher.stop_run(stopped)
    return [created, running, stopped]


def snapshot(teacher: TeacherService) -> list[Any]:
    """Everything the store holds, as plain data."""
    storage = teacher.storage
    state = []
    for run in storage.list_runs():
        state.append(
            (
                asdict(run),
                [asdict(e) for e in storage.epochs(run.id)],
                [asdict(e) for e in storage.evaluations(run.id)],
                [asdict(t) for t in storage.transitions(run.id)],
            )
        )
    return state


class Fuzzed:
    """The app under test, its core once the lifespan ran, and runs to aim requests at."""

    def __init__(self) -> None:
        database = Path(tempfile.mkdtemp(prefix="safestep-fuzz-")) / "fuzz.db"
        self.app = create_app(Settings(database_url=f"sqlite:///{database}", zenoh_enabled=False))
        self.teacher: TeacherService | None = None

    def known_run(self, case: schemathesis.Case) -> str | None:
        """Half of the cases, chosen by their content, go to an existing run."""
        assert self.teacher is not None
        digest = hashlib.sha256(repr(case.body).encode() + case.path.encode()).digest()
        if digest[0] % 2:
            return None
        live = [r.id for r in self.teacher.storage.list_runs()]
        if len(live) < 3:  # generated DELETEs removed some: make more
            _seed(self.teacher)
            live = [r.id for r in self.teacher.storage.list_runs()]
        return live[digest[1] % len(live)]


# The spec is read when the module is collected (creating the app opens nothing); the store
# opens in the fixture, through the app's own lifespan.
TARGET = Fuzzed()
# Server-sent event streams never end by design: a request there would wait forever.
schema = schemathesis.openapi.from_asgi("/openapi.json", TARGET.app).exclude(
    path="/dashboard/api/events"
)
schema.config.generation.update(
    modes=[schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE],
    max_examples=MAX_EXAMPLES,
)
# The coverage phase enumerates boundary cases outside the Hypothesis bound (minutes on the
# policy union); generated cases are bounded by `max_examples` and counted below.
schema.config.phases.coverage.enabled = False


@pytest.fixture(scope="module")
def fuzzed() -> Iterator[Fuzzed]:
    with TestClient(TARGET.app):
        TARGET.teacher = TARGET.app.state.teacher
        _seed(TARGET.teacher)
        yield TARGET


@schema.parametrize()
@settings(
    max_examples=MAX_EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=list(HealthCheck),
)
def test_no_server_error_and_refusals_change_nothing(
    case: schemathesis.Case, fuzzed: Fuzzed
) -> None:
    if "run_id" in (case.path_parameters or {}) and (run_id := fuzzed.known_run(case)):
        case.path_parameters["run_id"] = run_id
    before = snapshot(fuzzed.teacher)
    response = case.call()
    STATUSES[response.status_code] += 1
    detail = f"{case.method} {case.formatted_path} -> {response.status_code}: {response.text[:300]}"
    if response.status_code >= 500:
        FAILURES.append(detail)
    assert response.status_code < 500, detail
    if response.status_code >= 400 or case.method.upper() == "GET":
        assert snapshot(fuzzed.teacher) == before, f"state changed: {detail}"


def test_zz_enough_cases_ran() -> None:
    """Runs after the generated cases (file order): the bound was reached, not skipped."""
    total = sum(STATUSES.values())
    print(f"\n[fuzz] {total} generated cases, statuses {dict(sorted(STATUSES.items()))}")
    assert total >= 500, f"only {total} cases ran"
    assert not FAILURES
    assert not any(status >= 500 for status in STATUSES)

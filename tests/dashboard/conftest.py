"""Fixtures of the dashboard tests: a teacher with a layout curriculum, and ways to fill it."""

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from schemas import (
    Assignment,
    EpochSummary,
    EvaluationAck,
    EvaluationSummary,
    RunCreate,
    RunPublic,
)
from service.app import create_app
from service.settings import Settings
from service.teacher import TeacherService
from trainer_client.loop import train_run
from trainer_client.scripted import ScriptedLearner

CURRICULA = Path(__file__).parent / "curricula"
"""Holds `dashdemo`: four tasks with layouts (goal, hazards, weighted starts, a mirror)."""


class CoreTeacher:
    """The trainer's `Teacher` interface straight on the core: thousands of epochs in seconds."""

    def __init__(self, teacher: TeacherService) -> None:
        self.teacher = teacher

    def run(self, run_id: str) -> RunPublic:
        return self.teacher.get_run(run_id)

    def assignment(self, run_id: str) -> Assignment:
        return self.teacher.current_assignment(run_id)

    def report(self, summary: EpochSummary) -> Assignment:
        return self.teacher.record_epoch(summary)

    def evaluate(self, summary: EvaluationSummary) -> EvaluationAck:
        return self.teacher.record_evaluation(summary)

    def close(self) -> None:
        pass


def make_run(teacher: TeacherService, epochs: int = 0, seed: int = 0, **spec: Any) -> str:
    """Create and start a `dashdemo` run, then train `epochs` scripted epochs on it."""
    spec = {"curriculum": "dashdemo", "seed": seed, **spec}
    run = teacher.create_run(RunCreate.model_validate(spec))
    teacher.start_run(run.id)
    if epochs:
        train_run(CoreTeacher(teacher), run.id, ScriptedLearner(seed), max_epochs=epochs)
    return run.id


@pytest.fixture
def dash_settings(tmp_path: Path) -> Settings:
    return Settings(
        database_url=f"sqlite:///{tmp_path / 'dash.db'}",
        zenoh_enabled=False,
        curricula_dir=CURRICULA,
    )


@pytest.fixture
def client(dash_settings: Settings) -> Iterator[TestClient]:
    """The teacher app in-process (lifespan run), for the data endpoints."""
    with TestClient(create_app(dash_settings)) as test_client:
        yield test_client


@pytest.fixture
def core(client: TestClient) -> TeacherService:
    """The core behind `client`, to fill it fast."""
    return client.app.state.teacher  # type: ignore[attr-defined]

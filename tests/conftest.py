"""Shared fixtures: a real teacher daemon (uvicorn + Zenoh + SQLite file) on loopback."""

from collections.abc import Iterator
from pathlib import Path

import pytest

from service.process import ROOT, TeacherProcess, free_port

__all__ = ["ROOT", "TeacherProcess", "free_port"]


@pytest.fixture
def teacher_process(tmp_path: Path) -> Iterator[TeacherProcess]:
    """A running teacher on a fresh SQLite file."""
    process = TeacherProcess(tmp_path / "teacher.db").start()
    yield process
    process.stop()


@pytest.fixture(scope="module")
def shared_teacher(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TeacherProcess]:
    """One running teacher for a whole test module (tests make their own runs)."""
    process = TeacherProcess(tmp_path_factory.mktemp("teacher") / "teacher.db").start()
    yield process
    process.stop()

"""The load bench, small: concurrent scripted trainers over both transports, all accounted.

`python -m bench.load` is the full 200 trainers x 50 epochs (by hand); this runs the same
code with 20 x 10 so that a regression in exactly-once accounting fails the suite.
"""

from pathlib import Path

import pytest

from bench.load import run_load
from tests.conftest import TeacherProcess


@pytest.mark.parametrize("transport", ["zenoh", "rest"])
def test_concurrent_trainers_every_summary_once(transport: str, tmp_path: Path) -> None:
    teacher = TeacherProcess(tmp_path / "load.db").start()
    try:
        result = run_load(teacher, transport, trainers=20, epochs=10, sessions=4)
    finally:
        teacher.stop()
    print("\n[load]", result.line())
    assert result.errors == []
    assert result.recorded == result.expected == 200
    assert result.missing == result.doubled == result.episodes_off == 0
    assert result.metrics_reports == result.expected, "the teacher's histogram saw each once"

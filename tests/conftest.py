"""Shared fixtures: a real teacher daemon (uvicorn + Zenoh + SQLite file) on loopback."""

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class TeacherProcess:
    """`safestep serve` in a subprocess, restartable on the same database."""

    def __init__(self, db_path: Path, env: dict[str, str] | None = None) -> None:
        self.db_path = db_path
        self.http_port = free_port()
        self.zenoh_port = free_port()
        self.extra_env = env or {}
        self.proc: subprocess.Popen[bytes] | None = None
        self.log_path = db_path.with_suffix(".log")

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.http_port}"

    @property
    def zenoh(self) -> str:
        return f"tcp/127.0.0.1:{self.zenoh_port}"

    def start(self, timeout: float = 30) -> "TeacherProcess":
        env = {
            **os.environ,
            "SAFESTEP_DATABASE_URL": f"sqlite:///{self.db_path}",
            "SAFESTEP_PORT": str(self.http_port),
            "SAFESTEP_ZENOH_LISTEN": f'["{self.zenoh}"]',
            **self.extra_env,
        }
        log = self.log_path.open("ab")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "service.cli", "serve", "--log-level", "warning"],
            cwd=ROOT,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"teacher exited: {self.log_path.read_text()[-2000:]}")
            try:
                if httpx.get(self.url + "/health", timeout=1).status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        raise RuntimeError(f"teacher did not come up: {self.log_path.read_text()[-2000:]}")

    def stop(self, sig: int = signal.SIGTERM) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None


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

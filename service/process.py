"""`safestep serve` in a subprocess on loopback: for experiments, tests and benchmarks.

Configured through `SAFESTEP_*` variables (so callers can add or override any setting
with `env`), restartable on the same database, and a context manager.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


class TeacherProcess:
    """A teacher daemon on `db_path`, REST (and Zenoh unless `zenoh=False`) on free ports."""

    def __init__(
        self,
        db_path: Path,
        env: dict[str, str] | None = None,
        log_path: Path | None = None,
        port: int | None = None,
        zenoh_port: int | None = None,
        zenoh: bool = True,
    ) -> None:
        self.db_path = db_path
        self.log_path = log_path or db_path.with_suffix(".log")
        self.http_port = port or free_port()
        self.zenoh_port = (zenoh_port or free_port()) if zenoh else None
        self.extra_env = env or {}
        self.proc: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.http_port}"

    @property
    def zenoh(self) -> str | None:
        return None if self.zenoh_port is None else f"tcp/127.0.0.1:{self.zenoh_port}"

    def start(self, timeout: float = 60) -> "TeacherProcess":
        env = {
            **os.environ,
            "SAFESTEP_HOST": "127.0.0.1",
            "SAFESTEP_DATABASE_URL": f"sqlite:///{self.db_path.resolve()}",
            "SAFESTEP_PORT": str(self.http_port),
            **(
                {"SAFESTEP_ZENOH_LISTEN": json.dumps([self.zenoh])}
                if self.zenoh
                else {"SAFESTEP_ZENOH_ENABLED": "false"}
            ),
            **self.extra_env,
        }
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        with self.log_path.open("ab") as log:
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
                tail = self.log_path.read_text(errors="replace")[-2000:]
                raise RuntimeError(f"the teacher exited at start:\n{tail}")
            try:
                if httpx.get(self.url + "/health", timeout=1).status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"the teacher did not come up in {timeout:.0f}s (log {self.log_path})")

    def stop(self, sig: int = signal.SIGTERM) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None

    def __enter__(self) -> "TeacherProcess":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

"""A real PostgreSQL server for the tests, started from Debian's packages on loopback.

`SAFESTEP_TEST_POSTGRES_URL` points the tests at a server someone else runs; otherwise one
throwaway server per test session is started with `scripts/postgres.sh` and each test gets
a fresh database on it. Without PostgreSQL binaries the tests are skipped, except under CI
(`CI=true`), where a missing server is a failure: `.ci/run` installs it.
"""

import os
import secrets
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import psycopg
import pytest
from sqlalchemy.engine import make_url

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "postgres.sh"


def _start(directory: Path) -> str:
    result = subprocess.run(
        ["bash", str(SCRIPT), "start", str(directory)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if result.returncode == 3 and os.environ.get("CI") != "true":
        pytest.skip(f"PostgreSQL is not installed here ({result.stderr.strip()})")
    if result.returncode != 0:
        raise RuntimeError(f"could not start PostgreSQL: {result.stderr[-2000:]}")
    return result.stdout.strip().splitlines()[-1]


@pytest.fixture(scope="session")
def postgres_server() -> Iterator[str]:
    """The URL of a running PostgreSQL (its `safestep` database)."""
    given = os.environ.get("SAFESTEP_TEST_POSTGRES_URL")
    if given:
        yield given
        return
    directory = Path(tempfile.mkdtemp(prefix="safestep-pg-")) / "cluster"
    url = _start(directory)
    try:
        yield url
    finally:
        subprocess.run(["bash", str(SCRIPT), "stop", str(directory)], timeout=120, check=False)
        shutil.rmtree(directory.parent, ignore_errors=True)


def _admin(url: str, statement: str) -> None:
    parsed = make_url(url)
    dsn = parsed.set(drivername="postgresql").render_as_string(hide_password=False)
    with psycopg.connect(dsn, autocommit=True) as conn:
        conn.execute(statement)


@pytest.fixture
def postgres_url(postgres_server: str) -> Iterator[str]:
    """A fresh, empty database on the session's server, dropped afterwards."""
    name = f"t_{secrets.token_hex(6)}"
    _admin(postgres_server, f'CREATE DATABASE "{name}"')
    url = make_url(postgres_server).set(database=name).render_as_string(hide_password=False)
    yield url
    _admin(postgres_server, f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

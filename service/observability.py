"""Operational metrics (Prometheus) and structured JSON logs of the teacher.

Both transports feed one function, `record`, through one adapter each: `RequestMetrics`
(ASGI middleware, outermost, so it also sees the 413s of the body limit and FastAPI's own
404/405) and `observed_query` (a wrapper around a Zenoh query that notes its reply). Each
adapter only learns the outcome of a request, as a client would see it: the status, and
the `code` of the `ErrorReply` for a refusal. No transport code counts anything itself.

Metrics (scraped at `GET /metrics`):

- `safestep_reports_total{transport,outcome}`: epoch summaries, outcome accepted |
  rejected | error; `rate()` of it is the report rate.
- `safestep_report_seconds{transport}`: decision latency of accepted reports, from the
  request in to the assignment out (the durable write included). REST time includes the
  wait for a worker thread; Zenoh time starts when a query worker takes the query off its
  queue (the wait in the queue is not seen).
- `safestep_requests_total{transport,operation,outcome}` and
  `safestep_request_seconds{transport,operation}`: the same for every operation.
- `safestep_rejected_total{transport,reason}`: refused inputs by `ErrorReply.code`
  (`invalid_input`, `run_not_found`, `stale_summary`, `payload_too_large`, ...).
- `safestep_runs{status}`: runs by status, counted in the store at scrape time.

Logs: with `SAFESTEP_LOG_FORMAT=json` every record is one JSON object per line (`ts`,
`level`, `logger`, `msg` and any `extra=` fields), uvicorn's access log included.
"""

import json
import logging
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from typing import Any, TextIO

from prometheus_client import (
    REGISTRY,
    CollectorRegistry,
    Counter,
    Histogram,
    disable_created_metrics,
    generate_latest,
)
from prometheus_client.core import GaugeMetricFamily
from prometheus_client.registry import Collector
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from schemas.zenoh import QUERY_OPS

log = logging.getLogger("service.requests")
disable_created_metrics()  # `*_created` series only double the exposition here

# 0.25 ms .. 10 s: a local report takes well under a millisecond of teacher time, a loaded
# or remote one tens of milliseconds; past seconds something is wrong.
_BUCKETS = (0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 10)

REPORTS = Counter(
    "safestep_reports", "Epoch summaries answered, by outcome.", ["transport", "outcome"]
)
REPORT_SECONDS = Histogram(
    "safestep_report_seconds",
    "Decision latency of accepted epoch summaries (summary in -> assignment out).",
    ["transport"],
    buckets=_BUCKETS,
)
REQUESTS = Counter(
    "safestep_requests",
    "Requests answered, by operation and outcome.",
    ["transport", "operation", "outcome"],
)
REQUEST_SECONDS = Histogram(
    "safestep_request_seconds",
    "Time to answer a request, by operation.",
    ["transport", "operation"],
    buckets=_BUCKETS,
)
REJECTED = Counter(
    "safestep_rejected", "Refused inputs, by ErrorReply code.", ["transport", "reason"]
)

_ZENOH_OPERATIONS = {*QUERY_OPS, "claim"}
# REST route names -> the operation names the Zenoh keys use, so both read alike.
_REST_OPERATIONS = {
    "report_epoch": "report",
    "report_evaluation": "evaluation",
    "current_assignment": "assignment",
    "get_run": "info",
    "run_curriculum": "curriculum",
}


def record(
    transport: str, operation: str, seconds: float, status: int, reason: str | None = None
) -> None:
    """Account one answered request; `reason` is the refusal's code (None when it succeeded)."""
    outcome = "accepted" if status < 400 else ("rejected" if status < 500 else "error")
    REQUESTS.labels(transport, operation, outcome).inc()
    REQUEST_SECONDS.labels(transport, operation).observe(seconds)
    if operation == "report":
        REPORTS.labels(transport, outcome).inc()
        if outcome == "accepted":
            REPORT_SECONDS.labels(transport).observe(seconds)
    if outcome == "rejected":
        REJECTED.labels(transport, reason or f"http_{status}").inc()
        log.info(
            "rejected %s %s: %s",
            transport,
            operation,
            reason,
            extra={
                "transport": transport,
                "operation": operation,
                "status": status,
                "reason": reason,
            },
        )


def _error_code(body: bytes | str, status: int) -> str:
    """The `code` of an `ErrorReply` body; `http_<status>` for anything else."""
    try:
        code = json.loads(body)["code"]
    except (ValueError, KeyError, TypeError):
        return f"http_{status}"
    return code if isinstance(code, str) and code.isidentifier() else f"http_{status}"


# -- REST ----------------------------------------------------------------------------


class RequestMetrics:
    """Pure ASGI middleware: times every HTTP request and records its outcome."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        status = 500
        error_body = bytearray()

        async def watching_send(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
            elif (
                message["type"] == "http.response.body" and status >= 400 and len(error_body) < 4096
            ):
                error_body.extend(message.get("body", b"")[:4096])
            await send(message)

        try:
            await self.app(scope, receive, watching_send)
        finally:
            operation = self._operation(scope)
            if operation != "metrics":
                reason = _error_code(bytes(error_body), status) if status >= 400 else None
                record("rest", operation, time.perf_counter() - started, status, reason)

    @staticmethod
    def _operation(scope: Scope) -> str:
        """The route's name; `unrouted` for answers given before routing (413, unknown path)."""
        name = getattr(scope.get("route"), "name", None)
        return _REST_OPERATIONS.get(name, name) if name else "unrouted"


# -- Zenoh ---------------------------------------------------------------------------


class _ObservedQuery:
    """A Zenoh query that remembers how it was answered (everything else passes through)."""

    def __init__(self, query: Any) -> None:
        self._query = query
        self.status: int | None = None
        self.reason: str | None = None

    def reply(self, *args: Any, **kwargs: Any) -> None:
        self.status = 200
        self._query.reply(*args, **kwargs)

    def reply_err(self, payload: Any, *args: Any, **kwargs: Any) -> None:
        text = payload if isinstance(payload, str | bytes) else str(payload)
        try:
            self.status = int(json.loads(text)["status"])
        except (ValueError, KeyError, TypeError):
            self.status = 500
        self.reason = _error_code(text, self.status)
        self._query.reply_err(payload, *args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._query, name)


@contextmanager
def observed_query(query: Any) -> Iterator[Any]:
    """Wrap one Zenoh query while it is answered; record how and how fast on the way out."""
    observed = _ObservedQuery(query)
    started = time.perf_counter()
    try:
        yield observed
    finally:
        operation = str(query.key_expr).rsplit("/", 1)[-1]
        if operation not in _ZENOH_OPERATIONS:  # any key reaches the queryable: bound labels
            operation = "unknown"
        status = observed.status if observed.status is not None else 500
        record("zenoh", operation, time.perf_counter() - started, status, observed.reason)


# -- exposition ----------------------------------------------------------------------


class _RunsByStatus(Collector):
    """`safestep_runs{status}` from the store, at scrape time."""

    def __init__(self, storage: Any) -> None:
        self.storage = storage

    def collect(self) -> Iterator[GaugeMetricFamily]:
        family = GaugeMetricFamily("safestep_runs", "Runs by status.", labels=["status"])
        for status, count in sorted(_count_runs(self.storage).items()):
            family.add_metric([status], count)
        yield family


def _count_runs(storage: Any) -> dict[str, int]:
    engine = getattr(storage, "engine", None)
    if engine is None:  # another Storage: count what it lists
        counts: dict[str, int] = {}
        for run in storage.list_runs():
            counts[run.status] = counts.get(run.status, 0) + 1
        return counts
    from sqlalchemy import func, select

    from service.storage.sql import runs

    query = select(runs.c.status, func.count()).group_by(runs.c.status)
    with engine.connect() as conn:
        return {status: int(count) for status, count in conn.execute(query)}


def exposition(storage: Any) -> bytes:
    """The Prometheus text format: the process's metrics plus the runs in `storage`."""
    runs = CollectorRegistry(auto_describe=False)
    runs.register(_RunsByStatus(storage))
    return generate_latest(REGISTRY) + generate_latest(runs)


# -- logs ----------------------------------------------------------------------------

_STANDARD = set(logging.makeLogRecord({}).__dict__) | {
    "message",
    "asctime",
    "taskName",
    "color_message",  # uvicorn's ANSI copy of msg
}


class JsonFormatter(logging.Formatter):
    """One JSON object per record, with the record's `extra=` fields."""

    def format(self, record: logging.LogRecord) -> str:
        entry: dict[str, Any] = {
            "ts": datetime.fromtimestamp(record.created, UTC).isoformat(timespec="milliseconds"),
            "level": record.levelname.lower(),
            "logger": record.name,
            "msg": record.getMessage(),
        }
        for key, value in record.__dict__.items():
            if key not in _STANDARD and not key.startswith("_"):
                entry[key] = value
        args = record.args
        if record.name == "uvicorn.access" and isinstance(args, tuple) and len(args) == 5:
            client, method, path, _, status = args  # uvicorn's access log arguments
            entry.update(client=client, method=method, path=path, status=status)
        if record.exc_info:
            entry["exc"] = self.formatException(record.exc_info)
        return json.dumps(entry, default=str)


def configure_logging(log_format: str | None = None, stream: TextIO | None = None) -> None:
    """JSON logs on stderr when asked (`SAFESTEP_LOG_FORMAT=json`); otherwise leave as is."""
    log_format = (log_format or os.environ.get("SAFESTEP_LOG_FORMAT", "text")).lower()
    if log_format != "json":
        return
    handler = logging.StreamHandler(stream or sys.stderr)
    handler.setFormatter(JsonFormatter())
    root = logging.getLogger()
    root.handlers = [handler]
    for name in ("uvicorn", "uvicorn.error", "uvicorn.access"):
        logger = logging.getLogger(name)  # uvicorn's own handlers write plain text
        logger.handlers = []
        logger.propagate = True

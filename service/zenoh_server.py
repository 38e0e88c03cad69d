"""The Zenoh transport: a queryable per run operation and a publisher of run events.

Zenoh's callback only puts each query on a queue; worker threads answer them, so Zenoh's
own threads never wait on the database (callbacks stay short), and shutdown is a sentinel
on the queue rather than an undeclare racing a blocked receive. Handlers are thin: parse the
payload with the `schemas` model, call the core, reply with the model's JSON or an
`ErrorReply` through `reply_err`.
"""

import logging
import queue
import secrets
import threading
from collections.abc import Callable
from typing import Any

import zenoh
from pydantic import BaseModel, ValidationError

from schemas import EpochSummary, ErrorReply, EvaluationSummary, RunEvent
from schemas.lease import ClaimRequest, Heartbeat
from schemas.zenoh import QUERY_OPS, claim_key, events_key, session_config
from service.errors import (
    InvalidInput,
    PayloadTooLarge,
    SafestepError,
    Unauthorized,
    describe_validation_error,
)
from service.observability import observed_query
from service.settings import Settings
from service.teacher import TeacherService, check_same_run

log = logging.getLogger(__name__)


class ZenohServer:
    """The teacher's Zenoh session: listens (router mode by default) and serves queries."""

    def __init__(self, teacher: TeacherService, settings: Settings) -> None:
        self.teacher = teacher
        self.settings = settings
        self.prefix = settings.key_prefix
        self._session: zenoh.Session | None = None
        self._queryables: list[Any] = []
        self._workers: list[threading.Thread] = []
        self._queries: queue.SimpleQueue[zenoh.Query | None] = queue.SimpleQueue()
        self._ops: dict[str, tuple[type[BaseModel] | None, Callable[..., BaseModel], bool]] = {
            "report": (EpochSummary, teacher.record_epoch, True),
            "evaluation": (EvaluationSummary, teacher.record_evaluation, True),
            "assignment": (None, teacher.current_assignment, False),
            "info": (None, teacher.get_run, False),
            "curriculum": (None, teacher.run_curriculum, False),
            "heartbeat": (Heartbeat, teacher.heartbeat, True),
            "release": (Heartbeat, teacher.release_run, True),
            "claim": (ClaimRequest, teacher.claim_run, True),  # at {prefix}/workers/claim
        }
        assert set(self._ops) == {*QUERY_OPS, "claim"}

    def open(self) -> None:
        config = session_config(
            self.settings.zenoh_mode, self.settings.zenoh_listen, self.settings.zenoh_connect
        )
        self._session = zenoh.open(config)
        self._queryables = [
            self._session.declare_queryable(key, self._queries.put)
            for key in (f"{self.prefix}/run/*/*", claim_key(self.prefix))
        ]
        for index in range(self.settings.zenoh_workers):
            worker = threading.Thread(target=self._serve, name=f"zenoh-query-{index}", daemon=True)
            worker.start()
            self._workers.append(worker)
        self.teacher.subscribe(self._publish_event)
        log.info("zenoh %s listening on %s", self.settings.zenoh_mode, self.settings.zenoh_listen)

    def is_open(self) -> bool:
        """Open, and in client mode connected to a router (else nobody can reach us)."""
        if self._session is None or self._session.is_closed():
            return False
        return self.settings.zenoh_mode != "client" or any(self._session.info.routers_zid())

    def close(self) -> None:
        if self._session is None:
            return
        self.teacher.unsubscribe(self._publish_event)
        for queryable in self._queryables:
            queryable.undeclare()
        for _ in self._workers:
            self._queries.put(None)
        for worker in self._workers:
            worker.join(timeout=5)
        self._workers.clear()
        self._session.close()
        self._session = None

    # -- serving ---------------------------------------------------------------------

    def _serve(self) -> None:
        while (query := self._queries.get()) is not None:
            with query, observed_query(query) as answering:  # metrics see the reply
                try:
                    self._answer(answering)
                except Exception:
                    log.exception("zenoh query %s failed", query.key_expr)
                    self._reply_error(answering, 500, "internal", "internal error, see teacher log")

    def _answer(self, query: zenoh.Query) -> None:
        key = str(query.key_expr)
        if key == claim_key(self.prefix):
            run_id, op = None, "claim"
        else:
            run_id, op = key.split("/")[-2:]
        try:
            if op not in self._ops:
                raise InvalidInput(f"unknown operation {op!r} (known: {', '.join(QUERY_OPS)})")
            model, handler, mutating = self._ops[op]
            if mutating:
                self._authorize(query)
            if model is None:
                result = handler(run_id)
            else:
                request = model.model_validate_json(self._payload(query))
                if run_id is not None:
                    check_same_run(run_id, request.run_id)  # type: ignore[attr-defined]
                result = handler(request)
        except ValidationError as exc:
            self._reply_error(
                query, 422, "invalid_input", describe_validation_error(list(exc.errors()))
            )
            return
        except SafestepError as exc:
            self._reply_error(query, exc.status, exc.code, str(exc))
            return
        query.reply(query.key_expr, result.model_dump_json())

    def _payload(self, query: zenoh.Query) -> bytes:
        data = query.payload.to_bytes() if query.payload is not None else b""
        if len(data) > self.settings.max_body_bytes:
            raise PayloadTooLarge(f"payload over {self.settings.max_body_bytes} bytes")
        if not data:
            raise InvalidInput("this operation needs a JSON payload")
        return data

    def _authorize(self, query: zenoh.Query) -> None:
        token = self.settings.api_token
        if token is None:
            return
        sent = query.attachment.to_bytes() if query.attachment is not None else b""
        if not secrets.compare_digest(sent, token.encode()):
            raise Unauthorized("this teacher needs the API token as the query's attachment")

    @staticmethod
    def _reply_error(query: zenoh.Query, status: int, code: str, detail: str) -> None:
        query.reply_err(ErrorReply(status=status, code=code, detail=detail).model_dump_json())

    # -- events ----------------------------------------------------------------------

    def _publish_event(self, event: RunEvent) -> None:
        if self._session is not None:
            self._session.put(events_key(event.run_id, self.prefix), event.model_dump_json())

"""The daemon: one FastAPI app that owns the storage, the core and the Zenoh session."""

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI

from schemas.catalog import load_curricula
from service.api.errors import install_error_handlers
from service.api.limits import BodySizeLimit
from service.api.routes import curricula, dashboard, health, metrics, runs, workers
from service.observability import RequestMetrics, configure_logging
from service.settings import Settings, get_settings
from service.storage import open_storage
from service.teacher import TeacherService
from service.zenoh_server import ZenohServer

log = logging.getLogger(__name__)


def build_teacher(settings: Settings) -> TeacherService:
    """The core on the configured store and curricula (also used by the CLI and tests)."""
    extra = [settings.curricula_dir] if settings.curricula_dir else []
    storage = open_storage(settings.database_url, settings.sqlite_synchronous)
    return TeacherService(storage, load_curricula(*extra), settings.lease_seconds)


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    settings.check_exposure()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        configure_logging()  # JSON lines with SAFESTEP_LOG_FORMAT=json
        teacher = build_teacher(settings)
        zenoh_server = ZenohServer(teacher, settings) if settings.zenoh_enabled else None
        if zenoh_server is not None:
            zenoh_server.open()
        app.state.teacher, app.state.zenoh = teacher, zenoh_server
        log.info("teacher ready: %s", settings.database_url)
        try:
            yield
        finally:
            if zenoh_server is not None:
                zenoh_server.close()
            teacher.storage.close()

    app = FastAPI(
        title="safestep teacher",
        description="Curriculum teacher for safe reinforcement learning.",
        version="0.1.0",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes)
    app.add_middleware(RequestMetrics)  # outermost: sees every answer, 413s included
    install_error_handlers(app)
    for router in (
        health.router,
        curricula.router,
        runs.router,
        workers.router,
        dashboard.router,
        metrics.router,
    ):
        app.include_router(router)
    return app

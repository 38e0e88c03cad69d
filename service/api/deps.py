"""Dependencies shared by the routes: the core, and the token check for mutating calls."""

import secrets
from collections.abc import Callable
from typing import Annotated, Any, TypeVar

from fastapi import Depends, Request

import schemas.run
from service.errors import InvalidInput, Unauthorized
from service.settings import Settings
from service.teacher import TeacherService


def get_teacher(request: Request) -> TeacherService:
    return request.app.state.teacher


def get_app_settings(request: Request) -> Settings:
    return request.app.state.settings


TeacherDep = Annotated[TeacherService, Depends(get_teacher)]

T = TypeVar("T")


def per_app(request: Request, name: str, teacher: TeacherService, make: Callable[[Any], T]) -> T:
    """One `make(teacher)` per app and core, made on first use.

    Call it from an async dependency: that runs on the event loop, so it is made once.
    """
    value = getattr(request.app.state, name, None)
    if value is None or value.teacher is not teacher:
        value = make(teacher)
        setattr(request.app.state, name, value)
    return value


SettingsDep = Annotated[Settings, Depends(get_app_settings)]


def require_token(request: Request, settings: SettingsDep) -> None:
    """With an API token configured, every mutating call must carry `Bearer <token>`."""
    if settings.api_token is None:
        return
    scheme, _, token = request.headers.get("authorization", "").partition(" ")
    if scheme.lower() != "bearer" or not secrets.compare_digest(token, settings.api_token):
        raise Unauthorized("this teacher needs 'Authorization: Bearer <token>' for changes")


Authorized = Depends(require_token)


def parse_labels(label: list[str]) -> dict[str, str]:
    """Label filters of a request; a malformed one is the caller's error."""
    try:
        return schemas.run.parse_labels(label)
    except ValueError as exc:
        raise InvalidInput(str(exc)) from exc

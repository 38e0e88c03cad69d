"""Dependencies shared by the routes: the core, and the token check for mutating calls."""

import secrets
from typing import Annotated

from fastapi import Depends, Request

from service.errors import InvalidInput, Unauthorized
from service.settings import Settings
from service.teacher import TeacherService


def get_teacher(request: Request) -> TeacherService:
    return request.app.state.teacher


def get_app_settings(request: Request) -> Settings:
    return request.app.state.settings


TeacherDep = Annotated[TeacherService, Depends(get_teacher)]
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
    """`key=value` filters (repeatable query parameter) as a dict."""
    labels = {}
    for item in label:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise InvalidInput(f"label filter {item!r} is not key=value")
        labels[key] = value
    return labels

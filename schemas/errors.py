"""The error body both transports send."""

from schemas._base import SCHEMA_VERSION, WireModel


class ErrorReply(WireModel):
    """Why a request was refused. `code` is stable; `detail` is for humans."""

    schema_version: int = SCHEMA_VERSION
    status: int
    code: str
    detail: str

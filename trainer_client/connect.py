"""Pick a `Teacher` implementation from a transport name (used by CLIs and trainers)."""

from trainer_client.rest import RestTeacher
from trainer_client.teacher import Teacher
from trainer_client.zenoh_client import ZenohTeacher


def connect_teacher(transport: str, address: str, token: str | None = None) -> Teacher:
    """`transport` 'rest' (address http://host:port) or 'zenoh' (address tcp/host:port)."""
    if transport == "rest":
        return RestTeacher(address, token=token)
    if transport == "zenoh":
        return ZenohTeacher(address, token=token)
    raise ValueError(f"unknown transport {transport!r} (rest or zenoh)")

"""Teacher settings from the environment (`SAFESTEP_*`) or passed in by tests."""

import ipaddress
import re
from functools import lru_cache
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    """Everything the daemon needs; defaults are an embedded, loopback-only teacher."""

    model_config = SettingsConfigDict(env_prefix="SAFESTEP_", env_file=None)

    database_url: str = Field(default="sqlite:///safestep.db", description="SQLAlchemy URL.")
    sqlite_synchronous: str = Field(
        default="NORMAL", description="NORMAL survives a killed process; FULL also power loss."
    )
    host: str = Field(default="127.0.0.1", description="REST bind address.")
    port: int = Field(default=8000, ge=0, le=65535)
    zenoh_enabled: bool = True
    zenoh_mode: str = Field(default="router", description="router, peer or client.")
    zenoh_listen: list[str] = Field(default_factory=lambda: ["tcp/127.0.0.1:7447"])
    zenoh_connect: list[str] = Field(default_factory=list)
    key_prefix: str = Field(default="safestep", pattern=r"^[A-Za-z0-9_-]+(/[A-Za-z0-9_-]+)*$")
    api_token: str | None = Field(default=None, description="Needed off loopback.")
    curricula_dir: Path | None = Field(default=None, description="Extra curriculum files.")
    max_body_bytes: int = Field(default=4 * 1024 * 1024, ge=1024)
    zenoh_workers: int = Field(default=1, ge=1, le=64)
    lease_seconds: float = Field(
        default=60.0, gt=0, le=86_400, description="A worker silent this long loses its run."
    )

    def non_loopback_binds(self) -> list[str]:
        """Addresses this teacher would listen on that are reachable from other hosts."""
        binds = [self.host] if not _is_loopback(self.host) else []
        if self.zenoh_enabled:
            for endpoint in self.zenoh_listen:
                host = _endpoint_host(endpoint)
                if host is not None and not _is_loopback(host):
                    binds.append(endpoint)
        return binds

    def check_exposure(self) -> None:
        """Refuse to expose the teacher beyond loopback without an API token."""
        exposed = self.non_loopback_binds()
        if exposed and not self.api_token:
            raise ValueError(
                f"binding {', '.join(exposed)} reaches beyond loopback: set SAFESTEP_API_TOKEN"
            )


def _endpoint_host(endpoint: str) -> str | None:
    """'tcp/127.0.0.1:7447' -> '127.0.0.1'; '[::]' -> '::'."""
    match = re.match(r"^[a-z]+/(\[[^\]]+\]|[^:/]+)(:\d+)?", endpoint)
    return match.group(1).strip("[]") if match else None


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@lru_cache
def get_settings() -> Settings:
    """The process's settings (tests build their own `Settings` instead)."""
    return Settings()

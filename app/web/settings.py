"""The ``web:`` section of the configuration (pydantic only: imported by app.config)."""

from __future__ import annotations

import ipaddress

from pydantic import BaseModel, ConfigDict, Field, field_validator


class WebSettings(BaseModel):
    """The therapist's page: where it listens and how it is protected.

    Loopback (``127.0.0.1``, ``localhost``, ``::1``) needs no token. Any other address
    (``0.0.0.0``, a LAN address, a host name) requires one: ``token`` when configured,
    else a random one generated at first start, kept in ``token_file`` (mode 0600) and
    printed then."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    enabled: bool = Field(default=False, description="naomi run serves the page too")
    host: str = Field(default="127.0.0.1", min_length=1, max_length=253)
    port: int = Field(default=8080, ge=0, le=65535, description="0: any free port")
    token: str | None = Field(
        default=None, min_length=16, max_length=256, pattern=r"^[A-Za-z0-9_\-.~]+$",
        description="access token for a non-loopback address (default: generated)",
    )
    token_file: str = Field(default="var/web-token", description="where a generated token is kept")
    previews: bool = Field(default=True, description="animated previews of the movements (GIF)")
    preview_cache: str = Field(default="var/web-previews", description="rendered previews")
    pose_hz: float = Field(default=20.0, ge=1.0, le=60.0, description="pose updates sent per s")
    tls_cert: str | None = Field(default=None, description="PEM certificate: serve HTTPS")
    tls_key: str | None = Field(default=None, description="PEM private key of tls_cert")

    @field_validator("host")
    @classmethod
    def _plain_host(cls, value: str) -> str:
        if any(c in value for c in "/ \t\n?#@"):
            raise ValueError("expected an IP address or a host name (no scheme, port or path)")
        return value

    @property
    def loopback(self) -> bool:
        """Whether the page listens on the loopback interface only."""
        return is_loopback(self.host)


def is_loopback(host: str) -> bool:
    """``localhost`` or a loopback IP literal (127.0.0.0/8, ::1)."""
    h = host.strip("[]").lower()
    if h == "localhost":
        return True
    try:
        return ipaddress.ip_address(h).is_loopback
    except ValueError:
        return False

"""Zenoh session configuration: peer mode, multicast scouting off, explicit endpoints.

Multicast discovery is off by default because it connects every peer on the
network to every other, which is how two robots end up hearing each other's
operators. Endpoints are explicit instead: the onboard side listens, the
operator connects. Defaults are loopback; for two machines set the onboard
listen endpoint to its network address and the operator's connect endpoint
to the same (``tcp/<robot-ip>:7447``).

Environment overrides (comma-separated endpoint lists):
``PUPPET_ZENOH_LISTEN``, ``PUPPET_ZENOH_CONNECT``; ``PUPPET_ZENOH_MULTICAST=1``
turns multicast scouting back on. ``PUPPET_LINK_FAULTS`` makes what this
process sends lossy (drop, delay, duplicate, reorder; puppet/transport/faults.py).
"""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass, replace

import zenoh

log = logging.getLogger(__name__)

DEFAULT_PORT = 7447
ONBOARD_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"


@dataclass(frozen=True)
class SessionConfig:
    """What a Zenoh session of this project needs. Endpoints look like ``tcp/127.0.0.1:7447``."""

    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    multicast: bool = False
    mode: str = "peer"

    def __post_init__(self) -> None:
        if self.mode not in ("peer", "client"):
            raise ValueError(f"zenoh mode {self.mode!r}; valid: peer, client")
        for ep in (*self.listen, *self.connect):
            if not isinstance(ep, str) or "/" not in ep:
                raise ValueError(f"zenoh endpoint {ep!r} must look like tcp/HOST:PORT")

    @classmethod
    def onboard(cls, endpoint: str = ONBOARD_ENDPOINT) -> "SessionConfig":
        """The robot side: listens on ``endpoint``."""
        return cls(listen=(endpoint,))

    @classmethod
    def operator(cls, endpoint: str = ONBOARD_ENDPOINT) -> "SessionConfig":
        """The operator side: connects to the robot's ``endpoint``, listens nowhere."""
        return cls(connect=(endpoint,))

    def with_env(self, env: dict[str, str] | None = None) -> "SessionConfig":
        """A copy with the ``PUPPET_ZENOH_*`` environment overrides applied."""
        env = os.environ if env is None else env

        def endpoints(name: str, current: tuple[str, ...]) -> tuple[str, ...]:
            if name not in env:
                return current
            return tuple(e.strip() for e in env[name].split(",") if e.strip())

        return replace(self, listen=endpoints("PUPPET_ZENOH_LISTEN", self.listen),
                       connect=endpoints("PUPPET_ZENOH_CONNECT", self.connect),
                       multicast=env.get("PUPPET_ZENOH_MULTICAST", "1" if self.multicast else "0")
                       == "1")

    def to_zenoh(self) -> zenoh.Config:
        cfg = zenoh.Config()
        cfg.insert_json5("mode", json.dumps(self.mode))
        cfg.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast))
        cfg.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        cfg.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        return cfg


def open_session(config: SessionConfig) -> zenoh.Session:
    """Open a Zenoh session. A connect endpoint that is not up yet is retried in the background."""
    log.info("opening zenoh %s session: listen=%s connect=%s multicast=%s", config.mode,
             list(config.listen), list(config.connect), config.multicast)
    try:
        session = zenoh.open(config.to_zenoh())
    except zenoh.ZError as e:
        raise RuntimeError(f"cannot open zenoh session (listen={list(config.listen)}, "
                           f"connect={list(config.connect)}): {e}") from e
    # Fault injection for tests and soaks (PUPPET_LINK_FAULTS; off when unset): a lossy link.
    from puppet.transport.faults import wrap_from_env

    return wrap_from_env(session)

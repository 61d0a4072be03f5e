"""Zenoh key expressions of one robot's namespace: ``puppet/@v1/<robot>/...``.

Every key of the protocol starts with the versioned robot namespace, so two
robots (each with its own operator) on one network never share a key. The
``@v1`` chunk is a Zenoh verbatim chunk: wildcards never match it, so a
subscriber to ``puppet/**`` cannot accidentally pick up a future ``@v2``.

Key map (direction: operator -> onboard unless marked):

=========================  =============  ===============================
key (after the namespace)  message type   direction
=========================  =============  ===============================
``cmd/policy``             ``policy``     operator -> onboard
``cmd/show``               ``show``       operator -> onboard
``cmd/audio``              ``audio``      operator -> onboard
``input``                  ``input``      operator -> onboard
``cue``                    ``cue``        operator / remote -> onboard
``state``                  ``state``      onboard -> operator
``heartbeat/<role>``       ``heartbeat``  both (role = sender's role)
``alive/<role>``           liveliness     both (presence tokens)
=========================  =============  ===============================
"""

from __future__ import annotations

import re
from dataclasses import dataclass


DEFAULT_ROBOT = "puppet"  # the robot name (key namespace) when none is given
PROTOCOL_VERSION = 1
ROOT = f"puppet/@v{PROTOCOL_VERSION}"

ROLES = ("operator", "onboard")

# Message type -> key suffix for the types that have one fixed key.
TYPE_KEYS: dict[str, str] = {
    "policy": "cmd/policy",
    "show": "cmd/show",
    "audio": "cmd/audio",
    "input": "input",
    "cue": "cue",
    "state": "state",
}

# Which message types each role publishes (its peer subscribes to exactly these).
SENDS: dict[str, tuple[str, ...]] = {
    "operator": ("policy", "show", "audio", "input", "cue", "heartbeat"),
    "onboard": ("state", "heartbeat"),
}


def peer_of(role: str) -> str:
    """The other role of a link."""
    return {"operator": "onboard", "onboard": "operator"}[check_role(role)]


_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}$")


def check_name(kind: str, name: str) -> str:
    """Return ``name`` if it is a valid single key chunk, else raise ValueError naming ``kind``."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(
            f"invalid {kind} name {name!r}: use 1-64 characters from A-Z a-z 0-9 _ . - "
            "(not starting with . or -)")
    return name


def check_role(role: str) -> str:
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r}; valid: {', '.join(ROLES)}")
    return role


@dataclass(frozen=True)
class KeySpace:
    """The keys of one robot. ``KeySpace("tiny").key("policy") == "puppet/@v1/tiny/cmd/policy"``."""

    robot: str

    def __post_init__(self) -> None:
        check_name("robot", self.robot)

    @property
    def prefix(self) -> str:
        return f"{ROOT}/{self.robot}"

    def key(self, msg_type: str, role: str | None = None) -> str:
        """The key a message of ``msg_type`` is published on (``role``: heartbeat sender's role)."""
        if msg_type == "heartbeat":
            if role is None:
                raise ValueError("the heartbeat key needs the sender's role")
            return f"{self.prefix}/heartbeat/{check_role(role)}"
        try:
            return f"{self.prefix}/{TYPE_KEYS[msg_type]}"
        except KeyError:
            valid = ", ".join([*TYPE_KEYS, "heartbeat"])
            raise KeyError(f"unknown message type {msg_type!r}; valid: {valid}") from None

    def type_of(self, key: str) -> str | None:
        """The message type that belongs on ``key`` (None for a key outside the protocol)."""
        if not key.startswith(self.prefix + "/"):
            return None
        rest = key[len(self.prefix) + 1:]
        for msg_type, suffix in TYPE_KEYS.items():
            if rest == suffix:
                return msg_type
        if rest in (f"heartbeat/{r}" for r in ROLES):
            return "heartbeat"
        return None

    def alive(self, role: str) -> str:
        """The liveliness token key of ``role`` on this robot."""
        return f"{self.prefix}/alive/{check_role(role)}"

    @property
    def alive_all(self) -> str:
        return f"{self.prefix}/alive/*"

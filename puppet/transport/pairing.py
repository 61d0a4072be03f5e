"""Pairing: the shared secret that binds one operator to one robot.

Both sides hold the same secret; every message carries an HMAC-SHA256 of its
inner JSON text keyed with the secret's UTF-8 bytes (see ``codec``). A
receiver drops (and counts) anything whose MAC does not verify, so an onboard
process obeys only the operator it was paired with.

Where the secret comes from, first match wins:

1. the ``PUPPET_SECRET`` environment variable (the secret text itself);
2. the file named by ``PUPPET_SECRET_FILE``;
3. ``~/.config/puppet/<robot>.secret``.

To pair, make a secret once and give the same file to both machines::

    python -m puppet.transport.pairing new ~/.config/puppet/<robot>.secret

A secret is at least ``MIN_SECRET_CHARS`` characters after stripping
surrounding whitespace (the generator writes 64 hex characters, 256 bits).
"""

from __future__ import annotations

import logging
import os
import secrets
import sys
from pathlib import Path

log = logging.getLogger(__name__)

MIN_SECRET_CHARS = 16
ENV_SECRET = "PUPPET_SECRET"
ENV_SECRET_FILE = "PUPPET_SECRET_FILE"


class PairingError(RuntimeError):
    """No usable secret; the message says where one was looked for."""


def default_secret_path(robot: str) -> Path:
    return Path.home() / ".config" / "puppet" / f"{robot}.secret"


def check_secret(text: str, source: str) -> bytes:
    """The HMAC key for ``text`` (stripped, UTF-8); ``source`` names it in the error."""
    text = text.strip()
    if len(text) < MIN_SECRET_CHARS:
        raise PairingError(f"{source}: secret has {len(text)} characters, "
                           f"need at least {MIN_SECRET_CHARS}")
    return text.encode("utf-8")


def read_secret_file(path: str | Path) -> bytes:
    path = Path(path).expanduser()
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise PairingError(f"{path}: cannot read the pairing secret ({e.strerror})") from None
    return check_secret(text, str(path))


def load_secret(robot: str, env: dict[str, str] | None = None) -> bytes:
    """Find the pairing secret for ``robot`` (env var, env-named file, default file)."""
    env = os.environ if env is None else env
    if env.get(ENV_SECRET):
        return check_secret(env[ENV_SECRET], f"${ENV_SECRET}")
    if env.get(ENV_SECRET_FILE):
        return read_secret_file(env[ENV_SECRET_FILE])
    path = default_secret_path(robot)
    if path.exists():
        return read_secret_file(path)
    raise PairingError(
        f"no pairing secret for robot {robot!r}: set ${ENV_SECRET}, or ${ENV_SECRET_FILE}, "
        f"or create {path} with `python -m puppet.transport.pairing new {path}`")


def new_secret() -> str:
    """A fresh secret: 64 hex characters (256 random bits)."""
    return secrets.token_hex(32)


def write_secret(path: str | Path) -> Path:
    """Write a new secret to ``path`` (mode 0600); refuses to overwrite an existing file."""
    path = Path(path).expanduser()
    if path.exists():
        raise PairingError(f"{path}: already exists; remove it first to re-pair")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(new_secret() + "\n")
    log.info("wrote a new pairing secret to %s", path)
    return path


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] != "new":
        print("usage: python -m puppet.transport.pairing new PATH", file=sys.stderr)
        return 2
    try:
        print(write_secret(argv[1]))
    except PairingError as e:
        print(e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

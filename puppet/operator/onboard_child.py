"""The onboard process (with the twin) as a child of the operator app: start, watch, stop.

``puppet operator --with-twin`` (or the default on one machine when no onboard
process answers) starts ``puppet onboard`` with the operator's Zenoh endpoint
as its listen endpoint and the pairing secret in its environment, and stops it
when the app exits: SIGINT first (the onboard process shuts down cleanly),
then SIGTERM, then SIGKILL.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys

log = logging.getLogger(__name__)

STOP_TIMEOUT_S = 5.0
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "[::1]", "::1")


def is_loopback(endpoint: str) -> bool:
    """Whether a Zenoh endpoint (``tcp/HOST:PORT``) is on this machine."""
    _, _, addr = endpoint.partition("/")
    host = addr.rsplit(":", 1)[0] if ":" in addr else addr
    return host in LOOPBACK_HOSTS


def onboard_command(robot: str, extra: tuple[str, ...] = ()) -> list[str]:
    """The command line of the child: ``puppet onboard`` for ``robot``, run by this Python."""
    return [sys.executable, "-m", "puppet.cli", "onboard", "--robot", robot, *extra]


class OnboardChild:
    """A running ``puppet onboard`` child process.

    ``endpoint``: where it listens (the operator connects there); ``secret``: the pairing
    secret handed over in ``PUPPET_SECRET`` (so an operator without a secret file can
    still pair with its own twin). ``extra``: more ``puppet onboard`` arguments.
    """

    def __init__(self, robot: str, endpoint: str, secret: bytes,
                 extra: tuple[str, ...] = ()) -> None:
        env = dict(os.environ)
        env["PUPPET_ZENOH_LISTEN"] = endpoint
        env["PUPPET_SECRET"] = secret.decode("utf-8")
        env.pop("PUPPET_SECRET_FILE", None)
        self.argv = onboard_command(robot, extra)
        log.info("starting the onboard process: %s (listening on %s)", " ".join(self.argv),
                 endpoint)
        self._proc = subprocess.Popen(self.argv, env=env, stdin=subprocess.DEVNULL)

    @property
    def pid(self) -> int:
        return self._proc.pid

    def alive(self) -> bool:
        return self._proc.poll() is None

    @property
    def returncode(self) -> int | None:
        return self._proc.poll()

    def stop(self, timeout_s: float = STOP_TIMEOUT_S) -> int:
        """Stop the child (SIGINT, then SIGTERM, then SIGKILL); return its exit code."""
        proc = self._proc
        for sig in (signal.SIGINT, signal.SIGTERM):
            if proc.poll() is not None:
                break
            proc.send_signal(sig)
            try:
                proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                log.warning("onboard process %d ignored %s", proc.pid, sig.name)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.info("onboard process %d exited with %s", proc.pid, proc.returncode)
        return proc.returncode

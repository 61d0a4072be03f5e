"""Transport: key expressions, typed wire messages, validation, pairing and Zenoh sessions.

The wire protocol is specified in docs/protocol.md. Typical use on the robot::

    session = open_session(SessionConfig.onboard().with_env())
    inbox = Inbox()
    link = Link(session, KeySpace("tiny"), "onboard", load_secret("tiny"), inbox)
    link.put(StateMsg(...))            # telemetry out
    for msg in inbox.drain(): ...       # validated commands in
    link.stats.snapshot(now)            # rate, latency, drops by reason
"""

from puppet.transport.codec import decode, encode
from puppet.transport.keys import PROTOCOL_VERSION, KeySpace
from puppet.transport.link import Inbox, Link, Publisher, Receiver, ZenohPublisher
from puppet.transport.messages import (MESSAGE_TYPES, AudioMsg, CueMsg, HeartbeatMsg, InputMsg,
                                       Message, PolicyMsg, ShowMsg, StateMsg)
from puppet.transport.pairing import PairingError, load_secret
from puppet.transport.presence import Presence
from puppet.transport.session import SessionConfig, open_session
from puppet.transport.stats import LinkSnapshot, LinkStats
from puppet.transport.validate import DROP_REASONS, Rejected

__all__ = [
    "PROTOCOL_VERSION", "KeySpace", "SessionConfig", "open_session", "Link", "Publisher",
    "ZenohPublisher", "Receiver", "Inbox", "Presence", "LinkStats", "LinkSnapshot",
    "Message", "PolicyMsg", "ShowMsg", "AudioMsg", "InputMsg", "CueMsg", "StateMsg",
    "HeartbeatMsg", "MESSAGE_TYPES", "encode", "decode", "Rejected", "DROP_REASONS",
    "load_secret", "PairingError",
]

"""Wire encoding: UTF-8 JSON, signed with the pairing secret.

A payload is the JSON object ``{"msg": TEXT, "mac": HEX}`` where TEXT is the
message's own JSON object serialised as a string, and HEX is the lower-case
hex HMAC-SHA256 of TEXT's UTF-8 bytes keyed with the secret. Signing the
exact text (rather than a re-serialisation) keeps the check byte-exact in
every language. Non-finite numbers are not JSON and are rejected.
"""

from __future__ import annotations

import hashlib
import hmac
import json
from typing import Any

from puppet.transport.messages import Message, from_dict
from puppet.transport.validate import Rejected


def mac(secret: bytes, text: str) -> str:
    """Lower-case hex HMAC-SHA256 of ``text``'s UTF-8 bytes."""
    return hmac.new(secret, text.encode("utf-8"), hashlib.sha256).hexdigest()


def _no_constants(name: str) -> Any:
    raise Rejected("non_finite", f"{name} is not a JSON number")


# Built once: json.dumps / json.loads with any non-default option build a new encoder or
# decoder per call, a cost every command paid twice on each side.
_ENCODER = json.JSONEncoder(separators=(",", ":"), allow_nan=False)
_DECODER = json.JSONDecoder(parse_constant=_no_constants)


def encode(msg: Message, secret: bytes) -> bytes:
    """The signed payload of ``msg``. Raises ValueError on a non-finite number."""
    text = _ENCODER.encode(msg.to_dict())
    return _ENCODER.encode({"msg": text, "mac": mac(secret, text)}).encode("utf-8")


def _loads(text: str) -> Any:
    try:
        return _DECODER.decode(text)
    except ValueError as e:  # JSONDecodeError is a ValueError
        raise Rejected("not_json", str(e)) from None
    except RecursionError:  # nesting deeper than the parser's recursion limit
        raise Rejected("not_json", "nested too deeply") from None


def decode(payload: bytes, secret: bytes) -> Message:
    """Verify and validate one payload. Raises ``Rejected`` with the drop reason."""
    try:
        outer_text = bytes(payload).decode("utf-8")
    except UnicodeDecodeError:
        raise Rejected("not_json", "payload is not UTF-8") from None
    outer = _loads(outer_text)
    if not isinstance(outer, dict) or not isinstance(outer.get("msg"), str):
        raise Rejected("bad_envelope", 'expected {"msg": string, "mac": string}')
    text, tag = outer["msg"], outer.get("mac")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:  # a lone surrogate escaped as \udXXX
        raise Rejected("not_json", "msg is not valid Unicode text") from None
    if (not isinstance(tag, str) or not tag.isascii()
            or not hmac.compare_digest(tag, mac(secret, text))):
        raise Rejected("unauthenticated", "MAC missing or does not verify")
    obj = _loads(text)
    try:
        return from_dict(obj)
    except RecursionError:  # a field nested deeper than the validators recurse
        raise Rejected("bad_field", "nested too deeply") from None

"""Signed HIL frames: HMAC-SHA256 over each frame with a link id and a timestamp (MAVLink 2 signing).

The CRC32 of a frame catches corruption, not a sender: anyone who can reach the port can
build a valid frame. With a per-link key (32 bytes, shared by bridge and device) each frame
carries a signature block: the sender's link id (one per direction), a timestamp (us since
the Unix epoch, strictly increasing per link) and the first 16 bytes of
HMAC-SHA256(key, frame bytes before the tag). A receiver refuses an unsigned frame, a bad
tag (``signature``), a link id other than its peer's (``link_id``: a frame reflected back)
and a timestamp not after the last one it took from that link (``replay``), or, for the first
frame of a link, older than ``REPLAY_WINDOW_S`` before the newest time it knows. As in
MAVLink 2, no clock synchronisation is needed: each side only requires its peer's stamps to
increase.

Keys live in a file of 64 hex digits, readable by its owner only:
``python -m rw_contract.link_auth new FILE`` makes one.
"""

from __future__ import annotations

import argparse
import hashlib
import hmac
import os
import pathlib
import secrets
import stat
import struct
import sys
import time
from collections.abc import Callable

KEY_BYTES = 32
TAG_BYTES = 16
SIGNATURE = struct.Struct("<BQ16s")      # link id, timestamp (us since the epoch), truncated HMAC
# a new link's first stamp may be this much older than the newest time known, s
REPLAY_WINDOW_S = 60.0
LINK_ID_BRIDGE = 1                       # commands, bridge -> device
LINK_ID_DEVICE = 2                       # sensor frames, device -> bridge


class LinkKeyError(ValueError):
    """A key file that cannot be used; the message names the file and why."""


def read_key(path: str | os.PathLike) -> bytes:
    """The 32-byte key in ``path`` (64 hex digits); refused when others may read the file."""
    p = pathlib.Path(path)
    try:
        text = p.read_text().strip()
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise LinkKeyError(f"{p}: key file not found "
                           f"(make one: python -m rw_contract.link_auth new {p})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise LinkKeyError(f"{p}: key file cannot be read ({exc})") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise LinkKeyError(f"{p}: key file is accessible to others "
                           f"(mode {stat.S_IMODE(mode):o}); chmod 600 it")
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != KEY_BYTES:
        raise LinkKeyError(f"{p}: a key file holds {2 * KEY_BYTES} hex digits ({KEY_BYTES} bytes)")
    return key


def write_key(path: str | os.PathLike) -> pathlib.Path:
    """Write a new random key to ``path`` (mode 600; refuses to overwrite)."""
    p = pathlib.Path(path)
    fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(KEY_BYTES) + "\n")
    return p


def now_us() -> int:
    """Wall time in microseconds since the Unix epoch (the signature's timestamp)."""
    return time.time_ns() // 1000


class Signer:
    """Signs the frames one side sends on its link id, with strictly increasing timestamps."""

    def __init__(self, key: bytes, link_id: int, clock: Callable[[], int] = now_us) -> None:
        """``key`` (32 bytes), this sender's ``link_id`` (0-255), ``clock`` in us."""
        self.key, self.link_id, self._clock = key, link_id, clock
        self._last_us = 0

    def sign(self, body: bytes) -> bytes:
        """The signature block for ``body`` (header and payload, flags marking it signed)."""
        self._last_us = max(self._clock(), self._last_us + 1)
        head = body + SIGNATURE.pack(self.link_id, self._last_us, b"")[:SIGNATURE.size - TAG_BYTES]
        return head[len(body):] + hmac.new(self.key, head, hashlib.sha256).digest()[:TAG_BYTES]


class Verifier:
    """Checks signed frames from one peer link id; '' when a frame passes, else the refusal reason."""

    def __init__(self, key: bytes, peer_link_id: int, clock: Callable[[], int] = now_us,
                 not_before_us: int | None = None) -> None:
        """``key`` shared with the peer, whose frames carry ``peer_link_id``; ``clock`` in us.

        ``not_before_us``: the first frame must be stamped after it (default: REPLAY_WINDOW_S
        before ``clock()`` at that frame).
        """
        self.key, self.peer_link_id, self._clock = key, peer_link_id, clock
        self._last_us: int | None = None
        self._not_before_us = not_before_us

    def verify(self, body: bytes, block: bytes) -> str:
        """'' when ``block`` (the signature block after ``body``) signs ``body``; else a REASON."""
        link_id, stamp_us, tag = SIGNATURE.unpack(block)
        expected = hmac.new(self.key, body + block[:-TAG_BYTES], hashlib.sha256).digest()[:TAG_BYTES]
        if not hmac.compare_digest(tag, expected):
            return "signature"
        if link_id != self.peer_link_id:
            return "link_id"
        floor_us = (self._last_us if self._last_us is not None else self._not_before_us
                    if self._not_before_us is not None else self._clock() - round(REPLAY_WINDOW_S * 1e6))
        if stamp_us <= floor_us:
            return "replay"
        self._last_us = stamp_us
        return ""


def main(argv: list[str] | None = None) -> int:
    """``python -m rw_contract.link_auth new FILE``: write a new link key."""
    parser = argparse.ArgumentParser(prog="python -m rw_contract.link_auth",
                                     description="Make a key for the signed HIL link (docs/hil.md).")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("new", help="write a new random key (mode 600)").add_argument("file")
    args = parser.parse_args(argv)
    try:
        print(f"link key written to {write_key(args.file)}")
    except OSError as exc:
        print(f"link_auth: {args.file}: {exc.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

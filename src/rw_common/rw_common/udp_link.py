"""UDP datagram endpoint of the HIL link, with injected delay, jitter and drop fraction.

Impairments are applied on the sending side: each datagram is dropped with probability
``drop_fraction``, otherwise held back for ``delay_s`` plus a uniform extra in
[0, ``jitter_s``] and sent by the first :meth:`UdpEndpoint.service` call at or after its
due time. Jittered datagrams may overtake each other, as on a real network. The random
draws come from one seeded generator, so a given seed and send sequence give the same
drops and delays on every run.

An endpoint given its peer takes datagrams from that address and port only: any other
sender's are dropped unread and counted per sender (``refused_senders``), so a forger on the
network must at least spoof the peer's address (what rw_contract.link_auth's signatures stop).
"""

from __future__ import annotations

import heapq
import ipaddress
import random
from collections import Counter
import select
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass

from rw_common.config import ConfigError, Section
from rw_contract.link_auth import LinkKeyError, Signer, Verifier, read_key

MAX_DATAGRAM_BYTES = 65507   # largest UDP payload over IPv4
MAX_PORT = 65535


@dataclass(frozen=True)
class Impairment:
    """Injected faults on the sending side: delay and jitter in s, drop fraction in [0, 1]."""

    delay_s: float = 0.0
    jitter_s: float = 0.0
    drop_fraction: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        """Refuse negative times and a drop fraction outside [0, 1]."""
        if not (self.delay_s >= 0.0 and self.jitter_s >= 0.0):
            raise ValueError(f"delay_s={self.delay_s}, jitter_s={self.jitter_s} must be >= 0")
        if not 0.0 <= self.drop_fraction <= 1.0:
            raise ValueError(f"drop_fraction={self.drop_fraction} must be in [0, 1]")


@dataclass
class LinkCounters:
    """Datagrams handed to send, dropped by injection, sent, received, and socket errors."""

    offered: int = 0
    dropped: int = 0
    sent: int = 0
    received: int = 0
    send_errors: int = 0
    refused_address: int = 0


class UdpEndpoint:
    """A bound UDP socket sending to one peer through an :class:`Impairment`."""

    def __init__(self, bind: tuple[str, int], peer: tuple[str, int] | None = None,
                 impairment: Impairment | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        """Bind to ``bind`` (host, port; port 0 picks one); exchange with ``peer`` only.

        Without ``peer``, send to the first sender.
        """
        self.impairment = impairment or Impairment()
        self.peer = peer
        self.fixed_peer = peer is not None
        self.refused_senders: Counter[tuple[str, int]] = Counter()
        self.counters = LinkCounters()
        self._clock = clock
        self._rng = random.Random(self.impairment.seed)
        self._queue: list[tuple[float, int, bytes]] = []
        self._order = 0
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        # no SO_REUSEADDR: on UDP it would let a second endpoint share the port silently
        self._sock.bind(bind)
        self._sock.setblocking(False)

    @property
    def address(self) -> tuple[str, int]:
        """The bound (host, port)."""
        return self._sock.getsockname()

    def send(self, data: bytes) -> None:
        """Offer a datagram to the impaired link; it leaves now or at a later :meth:`service`."""
        self.counters.offered += 1
        imp = self.impairment
        if imp.drop_fraction > 0.0 and self._rng.random() < imp.drop_fraction:
            self.counters.dropped += 1
            return
        extra = self._rng.uniform(0.0, imp.jitter_s) if imp.jitter_s > 0.0 else 0.0
        due = self._clock() + imp.delay_s + extra
        self._order += 1
        heapq.heappush(self._queue, (due, self._order, data))
        self.service()

    def service(self) -> None:
        """Send every held datagram whose due time has come."""
        now = self._clock()
        while self._queue and self._queue[0][0] <= now:
            _, _, data = heapq.heappop(self._queue)
            self._transmit(data)

    def next_due_s(self) -> float | None:
        """Clock time at which the next held datagram is due, or None."""
        return self._queue[0][0] if self._queue else None

    def wait_readable(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for a datagram to arrive; True when one is waiting."""
        ready, _, _ = select.select([self._sock], [], [], timeout_s)
        return bool(ready)

    def fileno(self) -> int:
        """The socket's file descriptor (for select or an event loop)."""
        return self._sock.fileno()

    def receive(self, timeout_s: float = 0.0) -> list[bytes]:
        """All datagrams waiting now, waiting up to ``timeout_s`` for the first one."""
        out: list[bytes] = []
        if timeout_s > 0.0 and not self.wait_readable(timeout_s):
            return out
        while True:
            try:
                data, sender = self._sock.recvfrom(MAX_DATAGRAM_BYTES)
            except (BlockingIOError, InterruptedError):
                return out
            except ConnectionRefusedError:   # ICMP port unreachable from an earlier send
                continue
            if self.peer is None:
                self.peer = sender
            elif self.fixed_peer and sender != self.peer:
                self.counters.refused_address += 1
                if len(self.refused_senders) < 64 or sender in self.refused_senders:
                    self.refused_senders[sender] += 1
                continue
            self.counters.received += 1
            out.append(data)

    def close(self) -> None:
        """Close the socket; held datagrams are discarded."""
        self._queue.clear()
        self._sock.close()

    def _transmit(self, data: bytes) -> None:
        if self.peer is None:
            self.counters.send_errors += 1
            return
        try:
            self._sock.sendto(data, self.peer)
            self.counters.sent += 1
        except OSError:   # peer unreachable, buffer full: a real link loses the datagram too
            self.counters.send_errors += 1


def ipv4_address(host: str, where: str) -> str:
    """The IPv4 address ``host`` names (an address, or a name resolved once); ConfigError naming ``where``."""
    try:
        return socket.getaddrinfo(host, None, socket.AF_INET, socket.SOCK_DGRAM)[0][4][0]
    except (socket.gaierror, UnicodeError) as exc:
        raise ConfigError(f"{where} = {host!r} is not an IPv4 address or a name that resolves to one "
                          f"({exc})") from None


def endpoint(section: Section, prefix: str) -> tuple[str, int]:
    """(IPv4 address, port) from ``<prefix>_host`` (resolved) and ``<prefix>_port`` of a link's section."""
    key = f"{prefix}_host"
    return (ipv4_address(section.text(key), f"{section.source}: {key}"),
            section.integer(f"{prefix}_port", 0, MAX_PORT))


def impairment(section: Section) -> Impairment:
    """Injected delay (s), jitter (s), drop fraction and seed; finishes the section."""
    imp = Impairment(delay_s=section.number("delay_s", 0.0, 10.0),
                     jitter_s=section.number("jitter_s", 0.0, 10.0),
                     drop_fraction=section.number("drop_fraction", 0.0, 1.0),
                     seed=section.integer("seed", 0, 2 ** 31 - 1))
    section.finish()
    return imp


LINK_AUTH = ("auto", "required", "unsigned")     # not 'off': YAML reads that as false


def link_security(mode: str, key_file: str, here: tuple[str, int], peer: tuple[str, int],
                  own_link_id: int, peer_link_id: int, where: str) -> tuple[Signer | None, Verifier | None]:
    """Signer and verifier of one side of the HIL link (rw_contract.link_auth), or (None, None).

    ``mode`` ``auto`` signs when a key file is given and requires one when either address
    is not loopback; ``required`` always requires one; ``unsigned`` never signs (and refuses a
    key file, so that a key is never silently unused). ConfigError names ``where``.
    """
    if mode == "unsigned":
        if key_file:
            raise ConfigError(f"{where}: link_auth unsigned with link_key_file {key_file!r}: "
                              "set one or the other")
        return None, None
    if not key_file:
        loopback = all(ipaddress.ip_address(host).is_loopback for host, _ in (here, peer))
        if mode == "auto" and loopback:
            return None, None
        raise ConfigError(f"{where}: the HIL link {here[0]} <-> {peer[0]} "
                          f"{'leaves loopback' if mode == 'auto' else 'must be signed'} and no "
                          "link_key_file is set: make a key (python -m rw_contract.link_auth new FILE) and "
                          "give it to both sides, or set link_auth: unsigned on a link no one else can reach")
    try:
        key = read_key(key_file)
    except LinkKeyError as exc:
        raise ConfigError(f"{where}: link_key_file: {exc}") from None
    return Signer(key, own_link_id), Verifier(key, peer_link_id)

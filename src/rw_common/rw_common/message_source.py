"""Who sent a message: the publisher GID of each raw message a subscription takes (rcl via ctypes).

rclpy 7.1 (Jazzy) hands a callback the message info without the one field a plant needs to
know its commander: ``publisher_gid`` (its ``take_message`` builds the info dict from
rmw_message_info_t but leaves the GID out; no later rclpy adds it). rcl has it:
``rcl_take_serialized_message`` fills the whole rmw_message_info_t. :class:`SourceTake` calls
it through ctypes on the subscription rclpy created (``Subscription.handle.pointer`` is its
rcl_subscription_t), in the same librcl that rclpy loaded, and gives the CDR bytes with the
16-byte GID, which equals the ``endpoint_gid`` of that publisher in
``Node.get_publishers_info_by_topic`` (tests/test_watchdogs.py finds the owner's GID there) and
what :func:`publisher_gid` gives the publishing process (rmw_get_gid_for_publisher), which
binds its signatures to it (rw_contract.message_auth).
Cost: 12-17 us a take of an ActuatorCommand against 5.5-6.6 us for rclpy's own raw take (1000
messages queued, taken one by one, 6 rounds; the script is in this note's commit message), i.e.
about 7 us more per command: 0.4 % of a core at 500 Hz.

Used by the node adapters only.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any

from rw_contract.message_auth import GID_BYTES

RCL_RET_OK = 0
RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401
INITIAL_CAPACITY_B = 256      # grown by rmw as a message needs


class _Allocator(ctypes.Structure):
    _fields_ = [("allocate", ctypes.c_void_p), ("deallocate", ctypes.c_void_p),
                ("reallocate", ctypes.c_void_p), ("zero_allocate", ctypes.c_void_p),
                ("state", ctypes.c_void_p)]


class _Uint8Array(ctypes.Structure):          # rcutils_uint8_array_t = rcl_serialized_message_t
    _fields_ = [("buffer", ctypes.POINTER(ctypes.c_uint8)), ("buffer_length", ctypes.c_size_t),
                ("buffer_capacity", ctypes.c_size_t), ("allocator", _Allocator)]


class _Gid(ctypes.Structure):                 # rmw_gid_t
    _fields_ = [("implementation_identifier", ctypes.c_char_p), ("data", ctypes.c_uint8 * GID_BYTES)]


class _MessageInfo(ctypes.Structure):         # rmw_message_info_t
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("publication_sequence_number", ctypes.c_uint64),
                ("reception_sequence_number", ctypes.c_uint64),
                ("publisher_gid", _Gid), ("from_intra_process", ctypes.c_bool)]


@dataclass(frozen=True)
class Taken:
    """One raw message: its CDR bytes, its publisher's GID and the DDS stamps (ns)."""

    data: bytes
    gid: bytes
    source_timestamp_ns: int
    received_timestamp_ns: int


def _loaded(name: str) -> str:
    """Path of the shared library ``name`` this process has loaded (rclpy's own copy)."""
    with open("/proc/self/maps") as maps:
        for line in maps:
            path = line.rstrip().rsplit(" ", 1)[-1]
            if path.endswith("/" + name):
                return path
    raise OSError(f"{name} is not loaded in this process (import rclpy first)")


class _Rcl:
    """rcl's take and rcutils' buffer functions, bound once per process."""

    def __init__(self) -> None:
        self.rcl = ctypes.CDLL(_loaded("librcl.so"))
        self.rcl.rcl_take_serialized_message.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Uint8Array),
                                                         ctypes.POINTER(_MessageInfo), ctypes.c_void_p]
        self.rcl.rcl_take_serialized_message.restype = ctypes.c_int
        rcutils = ctypes.CDLL(_loaded("librcutils.so"))
        rcutils.rcutils_reset_error.restype = None
        rcutils.rcutils_get_default_allocator.restype = _Allocator
        rcutils.rcutils_uint8_array_init.argtypes = [ctypes.POINTER(_Uint8Array), ctypes.c_size_t,
                                                     ctypes.POINTER(_Allocator)]
        rcutils.rcutils_uint8_array_fini.argtypes = [ctypes.POINTER(_Uint8Array)]
        self.rcutils = rcutils


_RCL: _Rcl | None = None


def _rcl() -> _Rcl:
    """The C functions of this process, bound on first use."""
    global _RCL
    if _RCL is None:
        _RCL = _Rcl()
    return _RCL


def publisher_gid(publisher: Any) -> bytes:
    """The 16-byte GID of an rclpy Publisher of this process: what its readers take with its messages.

    rmw_get_gid_for_publisher is looked up through librcl, so it is the RMW that rcl uses (with
    these wheels librmw_fastrtps_cpp; on a full install the rmw_implementation dispatcher).
    """
    rcl = _rcl()
    get_handle, get_gid = rcl.rcl.rcl_publisher_get_rmw_handle, rcl.rcl.rmw_get_gid_for_publisher
    get_handle.argtypes, get_handle.restype = [ctypes.c_void_p], ctypes.c_void_p
    get_gid.argtypes, get_gid.restype = [ctypes.c_void_p, ctypes.POINTER(_Gid)], ctypes.c_int
    gid = _Gid()
    handle = get_handle(publisher.handle.pointer)
    if not handle or get_gid(handle, ctypes.byref(gid)) != RCL_RET_OK:
        rcl.rcutils.rcutils_reset_error()
        raise RuntimeError(f"rmw_get_gid_for_publisher failed on {publisher.topic_name}")
    return bytes(gid.data)


class SourceTake:
    """Takes the raw messages of one rclpy subscription with their publisher GIDs."""

    def __init__(self, subscription: Any) -> None:
        """``subscription``: an rclpy Subscription (created ``raw=True`` or not; bytes come out)."""
        self._rcl = _rcl()
        self.subscription = subscription
        self._buffer = _Uint8Array()
        allocator = self._rcl.rcutils.rcutils_get_default_allocator()
        if self._rcl.rcutils.rcutils_uint8_array_init(ctypes.byref(self._buffer), INITIAL_CAPACITY_B,
                                                      ctypes.byref(allocator)) != RCL_RET_OK:
            raise MemoryError("rcutils_uint8_array_init failed")
        self._info = _MessageInfo()

    def take(self) -> Taken | None:
        """The next waiting message, or None when there is none."""
        ret = self._rcl.rcl.rcl_take_serialized_message(self.subscription.handle.pointer,
                                                        ctypes.byref(self._buffer),
                                                        ctypes.byref(self._info), None)
        if ret == RCL_RET_SUBSCRIPTION_TAKE_FAILED:
            self._rcl.rcutils.rcutils_reset_error()
            return None
        if ret != RCL_RET_OK:
            self._rcl.rcutils.rcutils_reset_error()
            raise RuntimeError(f"rcl_take_serialized_message failed ({ret}) on "
                               f"{self.subscription.topic_name}")
        info = self._info
        return Taken(ctypes.string_at(self._buffer.buffer, self._buffer.buffer_length),
                     bytes(info.publisher_gid.data), info.source_timestamp, info.received_timestamp)

    def destroy(self) -> None:
        """Free the take buffer."""
        if self._buffer.buffer:
            self._rcl.rcutils.rcutils_uint8_array_fini(ctypes.byref(self._buffer))


def publisher_names(node: Any, topic: str) -> dict[bytes, str]:
    """GID -> 'node (gid hex)' of every publisher of ``topic`` in the graph now."""
    return {bytes(info.endpoint_gid[:GID_BYTES]): f"{info.node_namespace.rstrip('/')}/{info.node_name} "
            f"(GID {bytes(info.endpoint_gid[:GID_BYTES]).hex()})"
            for info in node.get_publishers_info_by_topic(topic)}

"""Fields of many messages of one type read at once, as numpy columns.

A topic's messages almost always share one layout: the same strings and array lengths, so
each number sits at the same byte offset in every payload. The layout of a reference
payload (rw_common.cdr.build_layout, offsets from the decoder's own code) is applied to
every payload of the same length whose other bytes (encapsulation header, lengths, strings,
padding) equal the reference's: equal there, the decoder would walk them identically. Each
number is then one strided view over the stacked payloads. Payloads that differ form groups
of their own (up to LAYOUTS_PER_LENGTH per payload length, which bounds the cost of the
comparisons); the rest, and a type without a layout (big-endian, wstring) or a field it
lacks, are decoded message by message. What it saves is measured where it is used (rw_bag.extract).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

DTYPES = {"?": "?", "B": "u1", "b": "i1", "h": "<i2", "H": "<u2", "i": "<i4", "I": "<u4", "q": "<i8",
          "Q": "<u8", "f": "<f4", "d": "<f8"}
_PART = re.compile(r"(\w+)((?:\[\d+\])*)")
LAYOUTS_PER_LENGTH = 8     # past this many layouts among payloads of one length, decode one by one


@dataclass
class Group:
    """Messages of one layout: their positions in the input, one of them decoded, columns by path.

    A scalar's column has shape (n,), an array's (n, length).
    """

    index: np.ndarray
    reference: Any
    columns: dict[str, np.ndarray]


def decode_columns(payloads: Sequence[bytes], decode: Callable[[int], Any],
                   layout: Callable[[bytes], dict | None] | None, paths: Sequence[str]) -> list[Group]:
    """``paths`` (dotted field paths) of every payload, in groups of one layout each.

    ``decode(i)`` decodes payload i (it raises on damaged bytes); ``layout`` is the type's
    rw_common.cdr layout function, or None to decode every message.
    """
    by_length: dict[int, list[int]] = {}
    for i, payload in enumerate(payloads):
        by_length.setdefault(len(payload), []).append(i)
    groups = []
    for length, members in by_length.items():
        index = np.array(members, dtype=np.int64)
        block = np.frombuffer(b"".join([payloads[i] for i in members]), dtype=np.uint8).reshape(-1, length)
        for _ in range(LAYOUTS_PER_LENGTH):
            found = _one_layout(block, index, decode, layout, paths) if len(index) else None
            if found is None:
                break
            group, same = found
            groups.append(group)
            block, index = block[~same], index[~same]
        groups += [_alone(int(i), decode, paths) for i in index]
    return groups


def _one_layout(block: np.ndarray, index: np.ndarray, decode, layout,
                paths) -> tuple[Group, np.ndarray] | None:
    """The group of the first payload of ``block`` and the mask of its rows in ``block``.

    None if that payload has no layout with all ``paths``.
    """
    first = block[0].tobytes()
    offsets = layout(first) if layout is not None else None
    if offsets is None or not all(p in offsets for p in paths):
        return None
    numbers = np.zeros(block.shape[1], dtype=bool)
    for at, code, count in offsets.values():
        numbers[at:at + np.dtype(DTYPES[code]).itemsize * (1 if count is None else count)] = True
    fixed = ~numbers
    same = (block[:, fixed] == block[0, fixed]).all(axis=1)
    rows = block if same.all() else block[same]
    return Group(index[same], decode(int(index[0])), {p: _column(rows, *offsets[p]) for p in paths}), same


def _alone(i: int, decode, paths) -> Group:
    """Payload ``i`` decoded on its own, as a group of one."""
    message = decode(i)
    columns = {p: _as_array(_value(message, p))[None] for p in paths}
    return Group(np.array([i], dtype=np.int64), message, columns)


def _column(rows: np.ndarray, at: int, code: str, count: int | None) -> np.ndarray:
    """The number (or array of ``count``) at byte ``at`` of every row."""
    dtype = np.dtype(DTYPES[code])
    if count == 0:
        return np.zeros((len(rows), 0), dtype=dtype)
    raw = np.ascontiguousarray(rows[:, at:at + dtype.itemsize * (1 if count is None else count)])
    values = raw.view(dtype)
    return values[:, 0] if count is None else values


def _as_array(value: Any) -> np.ndarray:
    """A decoded field as numpy (uint8 arrays come decoded as bytes)."""
    if isinstance(value, (bytes, bytearray)):
        return np.frombuffer(value, dtype=np.uint8)
    return np.asarray(value)


def _value(message: Any, path: str) -> Any:
    """The field at dotted ``path`` (items as ``name[i]``) of a decoded message."""
    for part in path.split("."):
        match = _PART.fullmatch(part)
        message = getattr(message, match.group(1))
        for item in re.findall(r"\[(\d+)\]", match.group(2)):
            message = message[int(item)]
    return message

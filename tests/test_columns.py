"""Layouts (rw_common.cdr.build_layout) and column reading (rw_bag.columns) against one-by-one decoding.

Payloads are serialised by mcap_ros2 (an independent writer), in variants whose strings and
arrays differ in length and content, so that numbers move between payloads, some of equal
total length.
"""

import struct

import numpy as np
from mcap_ros2._dynamic import serialize_dynamic

from rw_bag.cdr_compiled import compile_decoder, compile_layout
from rw_bag.columns import LAYOUTS_PER_LENGTH, decode_columns

TYPE = "pkg/msg/Outer"
TEXT = ("uint8 a\nfloat64 b\nint16[3] c\nbool[] d\nbyte[] e\nstring[<=4] f\nint8 g\nuint64[] h\n"
        "float32[2] i\npkg/Inner[] j\npkg/Empty k\nchar l\nuint32 m\nstring n\nfloat64 z\n"
        "\n" + "=" * 80 + "\nMSG: pkg/Inner\nint32 x\nstring s\nfloat64[] v\n"
        "\n" + "=" * 80 + "\nMSG: pkg/Empty\n")
BASE = {"a": 7, "b": -1.5, "c": [1, -2, 3], "d": [True, False, True], "e": b"\x01\x02\x03",
        "f": ["x", "", "yz"], "g": -3, "h": [2**40, 5], "i": [0.5, 0.25],
        "j": [{"x": 1, "s": "a", "v": [1.0]}, {"x": -2, "s": "bcd", "v": []}], "k": {},
        "l": 65, "m": 9, "n": "end", "z": 2.5}
# f and n trade four characters: equal total length, g, h, i, j ... at other offsets
VARIANTS = [BASE, {**BASE, "f": ["abcd"], "n": ""}, {**BASE, "f": [""], "n": "abcd"},
            {**BASE, "d": [], "h": [], "j": []}, {**BASE, "j": [{"x": 4, "s": "", "v": [3.0, 4.0, 5.0]}]}]
PATHS = ("a", "b", "c", "g", "h", "i", "m", "z", "j[0].x", "j[0].v")


def _field(message, path):
    for part in path.replace("]", "").split("."):
        name, _, item = part.partition("[")
        message = getattr(message, name)
        if item:
            message = message[int(item)]
    return message


def test_the_layout_places_every_number_where_the_decoder_reads_it():
    encode = serialize_dynamic(TYPE, TEXT)[TYPE]
    decode, layout = compile_decoder(TYPE, TEXT), compile_layout(TYPE, TEXT)
    for value in VARIANTS:
        data = encode(value)
        decoded, offsets = decode(data), layout(data)
        assert {"a", "b", "c", "d", "e", "g", "h", "i", "l", "m", "z"} <= offsets.keys()
        assert len([p for p in offsets if p.startswith("j[")]) == 2 * len(value["j"])
        for path, (at, code, count) in offsets.items():
            want = _field(decoded, path)
            got = struct.unpack_from(f"<{'' if count is None else count}{code}", data, at)
            assert (got[0] if count is None else list(got)) == (want if count is None else list(want)), path


def test_columns_equal_message_by_message_decoding_whatever_the_layouts():
    encode = serialize_dynamic(TYPE, TEXT)[TYPE]
    decode, layout = compile_decoder(TYPE, TEXT), compile_layout(TYPE, TEXT)
    rng = np.random.default_rng(3)
    values = [{**VARIANTS[k], "b": float(rng.normal()), "z": float(rng.normal()),
               "m": int(rng.integers(0, 2**32)), "h": rng.integers(0, 2**62, len(VARIANTS[k]["h"])).tolist()}
              for k in rng.integers(0, 4, 200)]
    payloads = [encode(v) for v in values]
    assert len(payloads[0]) in {len(p) for p in payloads[1:]}          # some share a length
    common = ("a", "b", "c", "g", "h", "i", "m", "z")
    for lay in (layout, None):                    # None: message by message
        groups = decode_columns(payloads, lambda i: decode(payloads[i]), lay, common)
        assert sorted(np.concatenate([g.index for g in groups]).tolist()) == list(range(200))
        assert len(groups) == (4 if lay else 200)   # one per layout: equal lengths are told apart
        for g in groups:
            for path in common:
                want = [_field(decode(payloads[i]), path) for i in g.index]
                assert g.columns[path].tolist() == want, path
    nested = [p for v, p in zip(values, payloads) if v["j"]]
    groups = decode_columns(nested, lambda i: decode(nested[i]), layout, PATHS)
    for g in groups:
        assert g.columns["j[0].v"].tolist() == [list(decode(nested[i]).j[0].v) for i in g.index]


def test_past_a_few_layouts_of_one_length_payloads_are_decoded_one_by_one():
    encode = serialize_dynamic(TYPE, TEXT)[TYPE]
    decode, layout = compile_decoder(TYPE, TEXT), compile_layout(TYPE, TEXT)
    names = [f"n{k:03d}" for k in range(3 * LAYOUTS_PER_LENGTH)]      # as many layouts, one length
    payloads = [encode({**BASE, "n": names[k % len(names)], "z": float(k)}) for k in range(300)]
    groups = decode_columns(payloads, lambda i: decode(payloads[i]), layout, ("z", "b"))
    sizes = sorted((len(g.index) for g in groups), reverse=True)
    assert sizes[:LAYOUTS_PER_LENGTH] == [13] * LAYOUTS_PER_LENGTH and set(sizes[LAYOUTS_PER_LENGTH:]) == {1}
    for g in groups:
        assert g.columns["z"].tolist() == [float(i) for i in g.index]
        assert all(decode(payloads[i]).n == g.reference.n for i in g.index)

"""CDR encoders and decoders compiled from message definitions (no rclpy).

One code generator for every place that turns ROS 2 messages into CDR bytes or back: the
bag reader (rw_bag.cdr_compiled, definitions from a bag's schema text) and the nodes' hot
path (:func:`codec`, definitions from the installed rosidl message classes). Definitions are
mcap_ros2's parsed ``MessageSpecification`` objects, keyed ``pkg/Type``. Each type becomes
Python source for one function: nested types inlined, runs of fixed-size fields packed or
unpacked with one ``struct`` call each, alignment as CDR (relative to the end of the 4-byte
encapsulation header), statically known alignment not re-checked at run time.

- A decoder (``bytes -> SimpleNamespace``) gives the fields mcap_ros2 gives: uint8/byte
  arrays as bytes, other arrays as lists. Little-endian payloads only (None otherwise).
- A layout (``bytes -> {path: (offset, struct code, count)}``) says where the numbers of one
  payload lie, for reading a field of many messages at once (rw_bag.columns).
- An encoder (message-like object -> little-endian CDR bytes, header included) reads the
  fields by attribute, from a rosidl message or a namespace of the same shape (such as a
  decoded one: :attr:`Codec.blank`); its bytes equal rclpy's ``serialize_message``
  (tests/test_messages.py). Strings, string arrays and nested messages are supported;
  byte/char arrays and wstring are not (:func:`build_encoder` returns None).
"""

from __future__ import annotations

import importlib
import keyword
import struct
from dataclasses import dataclass
from functools import cache
from types import SimpleNamespace
from typing import Any
from collections.abc import Callable

from mcap_ros2._vendor.rosidl_adapter.parser import parse_message_string

# ROS primitive -> (struct code, size in bytes)
PRIMITIVES = {
    "bool": ("?", 1), "byte": ("B", 1), "char": ("b", 1), "int8": ("b", 1), "uint8": ("B", 1),
    "int16": ("h", 2), "uint16": ("H", 2), "int32": ("i", 4), "uint32": ("I", 4),
    "int64": ("q", 8), "uint64": ("Q", 8), "float32": ("f", 4), "float64": ("d", 8),
}
ENCAPSULATION_LE = b"\x00\x01\x00\x00"      # CDR little-endian, no options
_U32 = struct.Struct("<I").unpack_from
_U32_PACK = struct.Struct("<I").pack
_ZEROS = tuple(bytes(n) for n in range(8))   # padding of 0..7 bytes

STRING_CACHE_SIZE = 256    # distinct string arrays remembered per coder (joint names repeat)


def _string_array_reader():
    """A reader of ``n`` CDR strings that decodes each distinct byte run once.

    Name lists (GroundTruth position_names, JointState name) repeat in every message; the
    lengths are walked, and the bytes of the whole array looked up before decoding them.
    """
    cache: dict[bytes, tuple[str, ...]] = {}

    def read(d, o: int, n: int) -> tuple[list[str], int]:
        start = o
        for _ in range(n):
            o += -(o - 4) % 4
            o += 4 + _U32(d, o)[0]
        key = d[start:o]
        hit = cache.get(key)
        if hit is None:
            values, p = [], start
            for _ in range(n):
                p += -(p - 4) % 4
                k = _U32(d, p)[0]
                p += 4
                values.append(d[p:p + k - 1].decode("utf-8") if k > 1 else "")
                p += k
            if len(cache) >= STRING_CACHE_SIZE:
                cache.clear()
            hit = cache[key] = tuple(values)
        return list(hit), o
    return read


def _string_array_writer():
    """A writer of CDR strings (from a 4-aligned offset) that encodes each distinct list once.

    The bytes of an array of strings starting 4-aligned do not depend on where it starts:
    every string is 4-aligned, so the padding between them follows from their lengths.
    """
    cache: dict[tuple[str, ...], bytes] = {}

    def write(values) -> bytes:
        key = tuple(values)
        hit = cache.get(key)
        if hit is None:
            parts, o = [], 0
            for s in key:
                parts.append(_ZEROS[-o % 4])
                o += -o % 4
                raw = s.encode("utf-8")
                parts += (_U32_PACK(len(raw) + 1), raw, b"\x00")
                o += len(raw) + 5
            if len(cache) >= STRING_CACHE_SIZE:
                cache.clear()
            hit = cache[key] = b"".join(parts)
        return hit
    return write


class _Unsupported(Exception):
    """A schema feature left to the stock (de)serialiser."""


class _Emitter:
    """Python source of one coder: lines, indentation, fresh names, constants, known alignment."""

    def __init__(self, msgdefs: dict) -> None:
        self.msgdefs = msgdefs
        self.lines: list[str] = []
        self.indent = 1
        self.count = 0
        self.consts: dict[str, object] = {}
        self.known = 8          # alignment the offset is known to have here (4 + 0 at the start)

    def name(self, prefix: str) -> str:
        self.count += 1
        return f"{prefix}{self.count}"

    def line(self, text: str) -> None:
        self.lines.append("    " * self.indent + text)

    def align(self, size: int) -> None:
        """Align to ``size``, unless the offset is already known to be aligned."""
        if size > self.known:
            self.emit_align(size)
            self.known = size

    def emit_align(self, size: int) -> None:
        """Code aligning the offset ``o`` to ``size``."""
        self.line(f"o += -(o - 4) % {size}")

    def advance(self, nbytes: int | str) -> None:
        """``o += nbytes``; a run-time count forgets what alignment was known."""
        self.line(f"o += {nbytes}")
        if isinstance(nbytes, int):
            while self.known > 1 and nbytes % self.known:
                self.known //= 2
        else:
            self.known = 1

    def struct_const(self, fmt: str, method: str) -> str:
        key = f"S_{method}_" + "".join(c if c.isalnum() else "_" for c in fmt)
        self.consts[key] = getattr(struct.Struct("<" + fmt), method)
        return key

    def nested(self, t):
        spec = self.msgdefs.get(f"{t.pkg_name}/{t.type}")
        if spec is None:
            raise _Unsupported(f"no definition of {t.pkg_name}/{t.type}")
        return spec

    def fields(self, spec):
        """(run of scalars, None) or (None, field) items of ``spec``, in order."""
        fields = list(spec.fields)
        i = 0
        while i < len(fields):
            run = _scalar_run(fields, i)
            if run:
                yield run, None
                i += len(run)
            else:
                yield None, fields[i]
                i += 1

    def run_layout(self, run) -> tuple[str, int, list[int]]:
        """Aligned to the run's first field: its struct format (with padding), size, field offsets."""
        self.align(PRIMITIVES[run[0].type.type][1])
        fmt, pos, offsets = "", 0, []
        for f in run:
            code, size = PRIMITIVES[f.type.type]
            pad = -pos % size
            fmt += "x" * pad + code
            offsets.append(pos + pad)
            pos += pad + size
        return fmt, pos, offsets


def _attribute(src: str, name: str) -> str:
    """Source reading field ``name`` of ``src``; getattr for a name that is a Python keyword."""
    plain = name.isidentifier() and not keyword.iskeyword(name)
    return f"{src}.{name}" if plain else f"getattr({src}, {name!r})"


def _scalar_run(fields, start: int) -> list:
    """Consecutive primitive scalars whose padding is static after aligning to the first."""
    run = []
    base = None
    for f in fields[start:]:
        t = f.type
        if not t.is_primitive_type() or t.is_array or t.type not in PRIMITIVES:
            break
        size = PRIMITIVES[t.type][1]
        if base is None:
            base = size
        elif size > base:
            break
        run.append(f)
    return run


class _Decoder(_Emitter):
    """Source of ``decode(d)``: reads at offset ``o`` of ``d``."""

    def message(self, spec) -> str:
        """Emit code leaving the decoded ``spec`` in a new variable; return its name."""
        values: list[tuple[str, str]] = []
        if not spec.fields:
            self.advance(1)               # ROS 2 pads an empty message with one uint8
        for run, f in self.fields(spec):
            if run:
                fmt, size, _ = self.run_layout(run)
                names = [self.name("v") for _ in run]
                self.line(f"{', '.join(names)}{',' if len(names) == 1 else ''} = "
                          f"{self.struct_const(fmt, 'unpack_from')}(d, o)")
                self.advance(size)
                values += [(g.name, n) for g, n in zip(run, names)]
            else:
                values.append((f.name, self.field(f)))
        var = self.name("m")
        if all(n.isidentifier() and not keyword.iskeyword(n) for n, _ in values):
            self.line(f"{var} = NS({', '.join(f'{n}={v}' for n, v in values)})")
        else:                                   # a field named 'from' or 'class': no keyword argument
            self.line(f"{var} = NS(**{{{', '.join(f'{n!r}: {v}' for n, v in values)}}})")
        return var

    def field(self, f) -> str:
        t = f.type
        if t.is_array:
            length = self.name("n")
            if t.is_fixed_size_array() and t.array_size is not None:
                self.line(f"{length} = {int(t.array_size)}")
            else:
                self.align(4)
                self.line(f"{length} = U32(d, o)[0]")
                self.advance(4)
            return self.array(t, length)
        if t.is_primitive_type():
            return self.scalar(t.type)
        return self.message(self.nested(t))

    def scalar(self, type_name: str) -> str:
        var = self.name("v")
        if type_name == "string":
            self.align(4)
            self.line(f"{var} = U32(d, o)[0]")
            self.advance(4)
            self.line(f"{var}, o = (d[o:o + {var} - 1].decode('utf-8') if {var} > 1 else ''), o + {var}")
            self.known = 1
            return var
        if type_name not in PRIMITIVES:
            raise _Unsupported(type_name)
        code, size = PRIMITIVES[type_name]
        self.align(size)
        self.line(f"{var} = {self.struct_const(code, 'unpack_from')}(d, o)[0]")
        self.advance(size)
        return var

    def array(self, t, length: str) -> str:
        var = self.name("a")
        kind = t.type
        if t.is_primitive_type() and kind in ("uint8", "byte"):
            self.line(f"{var} = d[o:o + {length}]")
            self.advance(length)
        elif t.is_primitive_type() and kind == "bool":
            self.line(f"{var} = [x != 0 for x in d[o:o + {length}]]")
            self.advance(length)
        elif t.is_primitive_type() and kind in PRIMITIVES:
            code, size = PRIMITIVES[kind]
            self.line(f"if {length}:")
            self.indent += 1
            self.line(f"o += -(o - 4) % {size}" if size > self.known else "pass")
            self.line(f"{var} = list(struct.unpack_from('<%d{code}' % {length}, d, o))")
            self.line(f"o += {size} * {length}")
            self.indent -= 1
            self.line("else:")
            self.line(f"    {var} = []")
            self.known = 1        # aligned or not, depending on the run-time length
        elif t.is_primitive_type() and kind == "string":
            self.line(f"{var}, o = STRS(d, o, {length})")
            self.known = 1
        else:
            item = self.name("i")
            self.line(f"{var} = []")
            self.line(f"for {item} in range({length}):")
            self.indent += 1
            self.known = 1
            value = self.scalar(kind) if t.is_primitive_type() else self.message(self.nested(t))
            self.line(f"{var}.append({value})")
            self.indent -= 1
            self.known = 1
        return var


class _Layout(_Decoder):
    """Source of ``layout(d)``: where each number of the message in ``d`` lies.

    ``F[path] = (offset, struct code, count)``, count None for a scalar; paths dotted, items
    of message arrays ``name[i]``. The offsets follow from the decoder's own code, so payloads
    whose other bytes (header, lengths, strings, padding) are equal share one layout.
    """

    def __init__(self, msgdefs: dict) -> None:
        super().__init__(msgdefs)
        self.path = ""              # f-string text of the path of the message being walked

    def key(self, name: str = "") -> str:
        return f'F[f"{self.path}{"." if self.path and name else ""}{name}"]'

    def message(self, spec) -> str:
        if not spec.fields:
            self.advance(1)
        for run, f in self.fields(spec):
            if run:
                _, size, offsets = self.run_layout(run)
                for g, at in zip(run, offsets):
                    self.line(f"{self.key(g.name)} = (o + {at}, {PRIMITIVES[g.type.type][0]!r}, None)")
                self.advance(size)
            else:
                outer = self.path
                self.path = f"{outer}.{f.name}" if outer else f.name
                self.field(f)
                self.path = outer
        return "None"

    def array(self, t, length: str) -> str:
        if t.is_primitive_type() and t.type in PRIMITIVES:
            code, size = PRIMITIVES[t.type]
            if size > self.known:
                self.line(f"if {length}:")
                self.line(f"    o += -(o - 4) % {size}")
            self.line(f"{self.key()} = (o, {code!r}, {length})")
            self.line(f"o += {size} * {length}")
            self.known = 1
            return "None"
        if t.is_primitive_type():
            return super().array(t, length)          # strings: walked, not recorded
        item, outer = self.name("i"), self.path
        self.line(f"for {item} in range({length}):")
        self.indent += 1
        self.known = 1
        self.path = f"{outer}[{{{item}}}]"
        self.message(self.nested(t))
        self.path = outer
        self.indent -= 1
        self.known = 1
        return "None"


class _Encoder(_Emitter):
    """Source of ``encode(m)``: appends byte strings to ``b``, ``o`` their total length."""

    def emit_align(self, size: int) -> None:
        self.line(f"p = -(o - 4) % {size}")
        self.line("b.append(Z[p])")
        self.line("o += p")

    def put(self, data: str, nbytes: int | str) -> None:
        """Append the bytes ``data`` (an expression) of length ``nbytes``."""
        self.line(f"b.append({data})")
        self.advance(nbytes)

    def message(self, spec, src: str) -> None:
        """Emit code writing the message held in the variable ``src``."""
        if not spec.fields:
            self.put("Z[1]", 1)           # ROS 2 pads an empty message with one uint8
        for run, f in self.fields(spec):
            if run:
                fmt, size, _ = self.run_layout(run)
                args = ", ".join(_attribute(src, g.name) for g in run)
                self.put(f"{self.struct_const(fmt, 'pack')}({args})", size)
            else:
                self.field(f, _attribute(src, f.name))

    def field(self, f, value: str) -> None:
        t = f.type
        if t.is_array:
            var = self.name("a")
            self.line(f"{var} = {value}")
            length = str(int(t.array_size)) if t.is_fixed_size_array() else self.name("n")
            if not t.is_fixed_size_array():
                self.line(f"{length} = len({var})")
                self.align(4)
                self.put(f"U32P({length})", 4)
            self.array(t, var, length)
        elif t.is_primitive_type():
            self.scalar(t.type, value)
        else:
            var = self.name("m")
            self.line(f"{var} = {value}")
            self.message(self.nested(t), var)

    def scalar(self, type_name: str, value: str) -> None:
        if type_name == "string":
            raw = self.name("s")
            self.line(f"{raw} = {value}.encode('utf-8')")
            self.align(4)
            self.line(f"b += (U32P(len({raw}) + 1), {raw}, Z[1])")
            self.advance(f"len({raw}) + 5")
            return
        if type_name not in PRIMITIVES or type_name in ("byte", "char"):
            raise _Unsupported(type_name)
        code, size = PRIMITIVES[type_name]
        self.align(size)
        self.put(f"{self.struct_const(code, 'pack')}({value})", size)

    def array(self, t, var: str, length: str) -> None:
        kind = t.type
        if t.is_primitive_type() and kind == "string":
            self.align(4)
            data = self.name("w")
            self.line(f"{data} = STRW({var})")
            self.put(data, f"len({data})")
        elif t.is_primitive_type() and kind in PRIMITIVES and kind not in ("byte", "char"):
            code, size = PRIMITIVES[kind]
            if t.is_fixed_size_array():
                self.align(size)
                self.put(f"{self.struct_const(length + code, 'pack')}(*{var})", size * int(length))
                return
            pack = f"struct.pack('<%d{code}' % {length}, *{var})"
            self.line(f"if {length}:")
            self.indent += 1
            if size > self.known:
                self.emit_align(size)
            self.line(f"b.append({pack})")
            self.line(f"o += {size} * {length}")
            self.indent -= 1
            self.known = 1        # aligned or not, depending on the run-time length
        elif not t.is_primitive_type():
            item = self.name("i")
            self.line(f"for {item} in {var}:")
            self.indent += 1
            self.known = 1
            self.message(self.nested(t), item)
            self.indent -= 1
            self.known = 1
        else:
            raise _Unsupported(f"{kind}[]")


def build_decoder(msgdefs: dict, type_name: str) -> Callable[[bytes], Any] | None:
    """``bytes -> SimpleNamespace`` for ``type_name`` (a key of msgdefs), or None if unsupported.

    The function returns None for a payload that is not little-endian CDR.
    """
    top = msgdefs.get(type_name)
    if top is None:
        return None
    emitter = _Decoder(msgdefs)
    try:
        result = emitter.message(top)
    except _Unsupported:
        return None
    source = ["def decode(d):", "    if d[1] != 1:", "        return None", "    o = 4",
              *emitter.lines, f"    return {result}"]
    scope = {"NS": SimpleNamespace, "U32": _U32, "STRS": _string_array_reader(), "struct": struct,
             **emitter.consts}
    return _compile(source, scope, f"decoder {type_name}", "decode")


def build_layout(msgdefs: dict, type_name: str) -> Callable[[bytes], dict | None] | None:
    """``bytes -> {path: (offset, struct code, count)}`` (:class:`_Layout`) for ``type_name``.

    None if unsupported; the function returns None for a payload that is not little-endian CDR.
    """
    top = msgdefs.get(type_name)
    if top is None:
        return None
    emitter = _Layout(msgdefs)
    try:
        emitter.message(top)
    except _Unsupported:
        return None
    source = ["def layout(d):", "    if d[1] != 1:", "        return None", "    o = 4", "    F = {}",
              *emitter.lines, "    return F"]
    scope = {"U32": _U32, "STRS": _string_array_reader(), "struct": struct, **emitter.consts}
    return _compile(source, scope, f"layout {type_name}", "layout")


def build_encoder(msgdefs: dict, type_name: str) -> Callable[[Any], bytes] | None:
    """``message -> bytes`` (little-endian CDR) for ``type_name`` of msgdefs, or None if unsupported."""
    top = msgdefs.get(type_name)
    if top is None:
        return None
    emitter = _Encoder(msgdefs)
    try:
        emitter.message(top, "m")
    except _Unsupported:
        return None
    source = ["def encode(m):", "    b = [HEADER]", "    o = 4", *emitter.lines,
              "    return b''.join(b)"]
    scope = {"HEADER": ENCAPSULATION_LE, "U32P": _U32_PACK, "Z": _ZEROS, "STRW": _string_array_writer(),
             "struct": struct, **emitter.consts}
    return _compile(source, scope, f"encoder {type_name}", "encode")


def _compile(source: list[str], scope: dict, label: str, function: str):
    exec(compile("\n".join(source), f"<rw_common.cdr {label}>", "exec"), scope)   # noqa: S102
    return scope[function]


# --- definitions from the installed rosidl message classes ------------------------------------
_IDL_NAMES = {"double": "float64", "float": "float32", "boolean": "bool", "octet": "byte"}


def _msg_type(t) -> str:
    """The .msg spelling of a rosidl_parser.definition type."""
    kind = type(t).__name__
    if kind == "NamespacedType":
        return f"{t.namespaces[0]}/{t.name}"
    if kind == "BasicType":
        return _IDL_NAMES.get(t.typename, t.typename)
    if kind in ("UnboundedString", "UnboundedWString"):
        return "string" if kind == "UnboundedString" else "wstring"
    if kind in ("BoundedString", "BoundedWString"):
        return f"{'string' if kind == 'BoundedString' else 'wstring'}<={t.maximum_size}"
    inner = _msg_type(t.value_type)
    if kind == "Array":
        return f"{inner}[{t.size}]"
    return f"{inner}[]" if kind == "UnboundedSequence" else f"{inner}[<={t.maximum_size}]"


def _nested_classes(msg_class) -> list:
    """The message classes of ``msg_class``'s fields (through arrays)."""
    found = []
    for t in msg_class.SLOT_TYPES:
        while hasattr(t, "value_type"):
            t = t.value_type
        if type(t).__name__ == "NamespacedType":
            found.append(getattr(importlib.import_module(".".join(t.namespaces)), t.name))
    return found


def type_key(msg_class) -> str:
    """``pkg/Type`` of a rosidl message class."""
    return f"{msg_class.__module__.split('.')[0]}/{msg_class.__name__}"


def class_definitions(msg_class) -> dict:
    """Parsed definitions of ``msg_class`` and every type it contains, keyed ``pkg/Type``."""
    defs: dict = {}

    def visit(cls) -> None:
        key = type_key(cls)
        if key in defs:
            return
        text = "\n".join(f"{_msg_type(t)} {name}"
                         for name, t in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES))
        defs[key] = parse_message_string(*key.split("/"), text)
        for nested in _nested_classes(cls):
            visit(nested)

    visit(msg_class)
    return defs


@dataclass(frozen=True)
class Codec:
    """Compiled coder of one message type; ``blank`` is a default message as a namespace."""

    msg_class: type
    encode: Callable[[Any], bytes]
    decode: Callable[[bytes], Any]
    blank: Callable[[], Any]

    def from_bytes(self, data: bytes) -> Any:
        """The message of serialised ``data``: compiled decoder, rclpy's for a big-endian payload.

        :class:`MalformedMessage`, naming what the decoder met, when ``data`` is not a message of
        this type (truncated, or lengths past its end): bytes taken from the graph are anyone's,
        and one short message must not stop a node.
        """
        try:
            msg = self.decode(data)
            if msg is None:
                from rclpy.serialization import deserialize_message   # rclpy only when needed
                msg = deserialize_message(data, self.msg_class)
        except Exception as exc:   # struct.error, IndexError, UnicodeDecodeError, rclpy's errors
            raise MalformedMessage(f"{len(data)} bytes are not a {type_key(self.msg_class)} "
                                   f"({type(exc).__name__}: {exc})") from exc
        return msg


class MalformedMessage(ValueError):
    """Bytes that do not decode into a message of the type they were taken as."""


@cache
def codec(msg_class) -> Codec:
    """The compiled encoder and decoder of a rosidl message class (ValueError if unsupported)."""
    defs = class_definitions(msg_class)
    encode, decode = build_encoder(defs, type_key(msg_class)), build_decoder(defs, type_key(msg_class))
    if encode is None or decode is None:
        raise ValueError(f"{type_key(msg_class)}: a field type the compiled CDR coder does not handle")
    default = encode(msg_class())
    return Codec(msg_class, encode, decode, lambda: decode(default))

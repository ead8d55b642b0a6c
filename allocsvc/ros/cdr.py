"""CDR (little endian, XCDR1 as ROS 2 uses it) for the types of a rosbags type store, compiled
to one Python function per type: the request and response path's codec.

rosbags' own (de)serialisers are general (either endianness, checks per field, a look-up per
nested type); these read and write runs of same-typed numbers with one `struct` call, which
made decoding a 2-arm ``Solve`` request ≈ 3× faster. They produce and take the type store's
own message classes, so the rest of the code cannot tell them apart; a test compares them
with rosbags' on every message type of the package. Alignment is the CDR rule: every number
at a multiple of its size counted from the end of the 4-byte encapsulation header, a
sequence's elements aligned only when there is one.
"""

from __future__ import annotations

import itertools
import struct
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

ENCAPSULATION_LE = b"\x00\x01\x00\x00"
"""CDR, little endian, no options: the header of every payload written here."""

_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4
_FORMATS = {
    "bool": ("?", 1),
    "byte": ("B", 1),
    "char": ("B", 1),
    "int8": ("b", 1),
    "uint8": ("B", 1),
    "int16": ("h", 2),
    "uint16": ("H", 2),
    "int32": ("i", 4),
    "uint32": ("I", 4),
    "int64": ("q", 8),
    "uint64": ("Q", 8),
    "float32": ("f", 4),
    "float64": ("d", 8),
}
_SIZES = {fmt: size for fmt, size in _FORMATS.values()}
_DTYPES = {"float64": "<f8", "float32": "<f4", "int32": "<i4", "uint32": "<u4", "uint8": "u1"}


def _ident(type_name: str) -> str:
    return type_name.replace("/", "__")


class _Compiler:
    """Writes the decoder and encoder source of every type reachable from the roots."""

    def __init__(self, store: Any) -> None:
        self.store = store
        self.done: set[str] = set()
        self.lines: list[str] = []
        self.namespace: dict[str, Any] = {"unpack_from": struct.unpack_from, "np": np}

    def compile(self, type_name: str) -> None:
        if type_name in self.done:
            return
        self.done.add(type_name)
        fields = self.store.fielddefs[type_name][1]
        for _, (kind, detail) in fields:
            nested = detail if kind == _NAME else None
            if kind in (_ARRAY, _SEQUENCE) and detail[0][0] == _NAME:
                nested = detail[0][1]
            if nested:
                self.compile(nested)
        self.namespace[f"C_{_ident(type_name)}"] = self.store.types[type_name]
        self._decoder(type_name, fields)
        self._encoder(type_name, fields)

    def _numbers(self, kind: int, detail: Any) -> list[str] | None:
        """The `struct` formats of a field's numbers in CDR order when the field is numbers
        only (a number, or a message of numbers such as a ``Pose``), else None."""
        if kind == _BASE:
            return [_FORMATS[detail[0]][0]] if detail[0] in _FORMATS else None
        if kind != _NAME:
            return None
        formats: list[str] = []
        for _, (inner_kind, inner) in self.store.fielddefs[detail][1]:
            nested = self._numbers(inner_kind, inner)
            if nested is None:
                return None
            formats += nested
        return formats or None

    def _runs(self, fields: list[tuple[str, Any]]) -> list[tuple[str, Any, list[Any]]]:
        """Fields grouped: consecutive fields of numbers of one size — numbers, or messages of
        numbers — share a ("run", (formats, size), fields), read or written by one `struct`
        call (with one alignment: numbers of one size follow each other with no padding)."""
        groups: list[tuple[str, Any, list[Any]]] = []
        for name, (kind, detail) in fields:
            formats = self._numbers(kind, detail)
            sizes = {_SIZES[f] for f in formats or ()}
            if formats is None or len(sizes) != 1:
                groups.append(("field", (kind, detail), [name]))
                continue
            (size,) = sizes
            if groups and groups[-1][0] == "run" and groups[-1][1][1] == size:
                groups[-1][1][0].extend(formats)
                groups[-1][2].append((name, kind, detail))
                continue
            groups.append(("run", (list(formats), size), [(name, kind, detail)]))
        return groups

    def _built(self, kind: int, detail: Any, numbers: Iterator[int]) -> str:
        """The expression that builds a field of numbers from the unpacked tuple ``t``."""
        if kind == _BASE:
            return f"t[{next(numbers)}]"
        parts = [self._built(k, d, numbers) for _, (k, d) in self.store.fielddefs[detail][1]]
        return f"C_{_ident(detail)}({', '.join(parts)})"

    def _leaves(self, kind: int, detail: Any, path: str) -> list[str]:
        """The attribute paths of a field of numbers' numbers, in CDR order."""
        if kind == _BASE:
            return [path]
        fields = self.store.fielddefs[detail][1]
        return [leaf for n, (k, d) in fields for leaf in self._leaves(k, d, f"{path}.{n}")]

    def _decoder(self, type_name: str, fields: list[tuple[str, Any]]) -> None:
        out = [f"def d_{_ident(type_name)}(buf, pos):"]
        names = []
        for group, detail, members in self._runs(fields):
            if group == "run":
                formats, size = detail
                if size > 1:
                    out.append(f"    pos = (pos + {size - 1}) & -{size}")
                out.append(f"    t = unpack_from('<{_format(formats)}', buf, pos)")
                out.append(f"    pos += {size * len(formats)}")
                numbers = iter(range(len(formats)))
                for name, kind, inner in members:
                    out.append(f"    v_{name} = {self._built(kind, inner, numbers)}")
                    names.append(f"v_{name}")
                continue
            variables = [f"v_{m}" for m in members]
            names += variables
            kind, inner = detail
            (target,) = variables
            if kind == _BASE:  # a string
                out += _read_string(target)
            elif kind == _NAME:
                out.append(f"    {target}, pos = d_{_ident(inner)}(buf, pos)")
            else:
                (element_kind, element), count = inner
                if kind == _SEQUENCE:
                    out.append("    pos = (pos + 3) & -4")
                    out.append("    count, = unpack_from('<I', buf, pos)")
                    out.append("    pos += 4")
                else:
                    out.append(f"    count = {count}")
                if element_kind == _NAME:
                    out.append(
                        f"    {target} = []\n    for _ in range(count):\n"
                        f"        item, pos = d_{_ident(element)}(buf, pos)\n"
                        f"        {target}.append(item)"
                    )
                elif element[0] == "string":
                    out.append(f"    {target} = []\n    for _ in range(count):")
                    out += ["    " + line for line in _read_string("item")]
                    out.append(f"        {target}.append(item)")
                else:
                    fmt, size = _FORMATS[element[0]]
                    dtype = _DTYPES.get(element[0], f"<{fmt}")
                    if size > 1:
                        out.append(f"    if count:\n        pos = (pos + {size - 1}) & -{size}")
                    out.append(f"    {target} = np.frombuffer(buf, '{dtype}', count, pos)")
                    out.append(f"    pos += {size} * count")
        out.append(f"    return C_{_ident(type_name)}({', '.join(names)}), pos")
        self.lines += out

    def _encoder(self, type_name: str, fields: list[tuple[str, Any]]) -> None:
        out = [f"def e_{_ident(type_name)}(out, msg):"]
        for group, detail, members in self._runs(fields):
            if group == "run":
                formats, size = detail
                if size > 1:
                    out.append(f"    out += bytes((4 - len(out)) & {size - 1})")
                values = [
                    leaf
                    for name, kind, inner in members
                    for leaf in self._leaves(kind, inner, f"msg.{name}")
                ]
                out.append(f"    out += struct.pack('<{_format(formats)}', {', '.join(values)})")
                continue
            kind, inner = detail
            (member,) = members
            if kind == _BASE:
                out += _write_string(f"msg.{member}")
            elif kind == _NAME:
                out.append(f"    e_{_ident(inner)}(out, msg.{member})")
            else:
                (element_kind, element), _ = inner
                if kind == _SEQUENCE:
                    out.append("    out += bytes((4 - len(out)) & 3)")
                    out.append(f"    out += struct.pack('<I', len(msg.{member}))")
                if element_kind == _NAME:
                    out.append(
                        f"    for item in msg.{member}:\n        e_{_ident(element)}(out, item)"
                    )
                elif element[0] == "string":
                    out.append(f"    for item in msg.{member}:")
                    out += ["    " + line for line in _write_string("item")]
                else:
                    fmt, size = _FORMATS[element[0]]
                    dtype = _DTYPES.get(element[0], f"<{fmt}")
                    if size > 1:
                        out.append(
                            f"    if len(msg.{member}):\n"
                            f"        out += bytes((4 - len(out)) & {size - 1})"
                        )
                    out.append(f"    out += np.asarray(msg.{member}, '{dtype}').tobytes()")
        out.append("    return out")
        self.lines += out


def _format(formats: list[str]) -> str:
    """A `struct` format of `formats` in turn, repeats counted: ``d d d i`` → ``3di``."""
    out = []
    for fmt, repeats in itertools.groupby(formats):
        count = len(list(repeats))
        out.append(f"{count}{fmt}" if count > 1 else fmt)
    return "".join(out)


def _read_string(target: str) -> list[str]:
    return [
        "    pos = (pos + 3) & -4",
        "    size, = unpack_from('<I', buf, pos)",
        f"    {target} = bytes(buf[pos + 4 : pos + 3 + size]).decode()",
        "    pos += 4 + size",
    ]


def _write_string(value: str) -> list[str]:
    return [
        "    out += bytes((4 - len(out)) & 3)",
        f"    text = {value}.encode()",
        "    out += struct.pack('<I', len(text) + 1)",
        "    out += text",
        "    out += b'\\0'",
    ]


def compile_codec(
    store: Any, type_names: list[str]
) -> dict[str, tuple[Callable[[bytes], Any], Callable[[Any], bytes]]]:
    """Type name → (decode, encode) for each of `type_names` (and what they reference).

    ``decode(payload)`` takes a little-endian CDR payload with its header and returns the
    message (it raises `struct.error`, `ValueError` or `UnicodeDecodeError` on a payload too
    short or not of the type); ``encode(message)`` returns the payload with its header.
    """
    compiler = _Compiler(store)
    for name in type_names:
        compiler.compile(name)
    compiler.namespace["struct"] = struct
    exec("\n".join(compiler.lines), compiler.namespace)  # our own generated source, no input
    codecs = {}
    for name in type_names:
        decoder = compiler.namespace[f"d_{_ident(name)}"]
        encoder = compiler.namespace[f"e_{_ident(name)}"]
        codecs[name] = (_decode_with(decoder), _encode_with(encoder))
    return codecs


def _decode_with(decoder: Callable[[memoryview, int], tuple[Any, int]]) -> Callable[[bytes], Any]:
    def decode(payload: bytes) -> Any:
        if payload[:2] != ENCAPSULATION_LE[:2]:
            raise ValueError(f"not little-endian CDR (header {payload[:4].hex()})")
        data = memoryview(payload)[4:]
        message, end = decoder(data, 0)
        if end > len(data):
            raise ValueError(f"payload of {len(payload)} bytes is shorter than its message")
        return message

    return decode


def _encode_with(encoder: Callable[[bytearray, Any], bytearray]) -> Callable[[Any], bytes]:
    def encode(message: Any) -> bytes:
        return bytes(encoder(bytearray(ENCAPSULATION_LE), message))

    return encode

"""The CTAB constant table fxc writes in a comment block: names, register sets, types, rows
and columns, default values.

Layout (d3dx9shader.h; learn.microsoft.com direct3d9 "D3DXSHADER_CONSTANTTABLE",
"D3DXSHADER_CONSTANTINFO", "D3DXSHADER_TYPEINFO", "D3DXREGISTER_SET", "D3DXPARAMETER_CLASS",
"D3DXPARAMETER_TYPE"): the block starts with the four bytes 'CTAB', then a 28-byte header
(Size, Creator, Version, Constants, ConstantInfo, Flags, Target), 20-byte constant records
(Name, RegisterSet, RegisterIndex, RegisterCount, Reserved, TypeInfo, DefaultValue) and
16-byte type records (Class, Type, Rows, Columns, Elements, StructMembers, StructMemberInfo).
Every offset counts bytes from the start of the header, as D3DX and Wine read them.
"""
from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

from ..diagnostics import Diagnostic, ShaderError
from ..ir import Profile, float32_bits, float32_from_bits

CTAB_FOURCC = int.from_bytes(b"CTAB", "little")
REGISTER_SETS = ("bool", "int4", "float4", "sampler")  # D3DXREGISTER_SET
CLASSES = ("scalar", "vector", "matrix_rows", "matrix_columns", "object", "struct")
TYPES = ("void", "bool", "int", "float", "string", "texture", "texture1d", "texture2d",
         "texture3d", "texturecube", "sampler", "sampler1d", "sampler2d", "sampler3d",
         "samplercube", "pixelshader", "vertexshader", "pixelfragment", "vertexfragment",
         "unsupported")
REGISTER_PREFIX = {"bool": "b", "int4": "i", "float4": "c", "sampler": "s"}
_HEADER_SIZE = 28


@dataclass(frozen=True)
class Constant:
    """One named constant: ``float4x4 g_mWorld`` in c4-c7 is register_set 'float4',
    register_index 4, register_count 4, kind 'matrix_columns', type 'float', 4 x 4."""

    name: str
    register_set: str
    register_index: int
    register_count: int
    kind: str = "vector"  # D3DXPARAMETER_CLASS
    type: str = "float"  # D3DXPARAMETER_TYPE
    rows: int = 1
    columns: int = 4
    elements: int = 1
    default: tuple[float, ...] | None = None  # register_count * 4 values, as stored

    @property
    def register(self) -> str:
        """The first register's name: ``c4``, ``s0``."""
        return f"{REGISTER_PREFIX[self.register_set]}{self.register_index}"


@dataclass(frozen=True)
class ConstantTable:
    constants: tuple[Constant, ...] = ()
    creator: str = ""
    target: str = ""
    flags: int = 0

    def by_name(self, name: str) -> Constant | None:
        for constant in self.constants:
            if constant.name == name:
                return constant
        return None

    def register_names(self) -> dict[str, str]:
        """CTAB name → its first register (``{'g_fTime': 'c2', 'g_tex': 's0'}``)."""
        return {c.name: c.register for c in self.constants}


def find_constant_table(blocks: Sequence[tuple[int, Sequence[int]]],
                        filename: str = "<bytecode>") -> ConstantTable | None:
    """The CTAB of the first comment block that holds one; None if none does."""
    for _, block in blocks:
        if block and block[0] == CTAB_FOURCC:
            data = b"".join((w & 0xFFFFFFFF).to_bytes(4, "little") for w in block[1:])
            return read_constant_table(data, filename)
    return None


def _fail(message: str, filename: str) -> ShaderError:
    return ShaderError(Diagnostic(f"CTAB: {message}", None, "bytecode-ctab", filename=filename,
                                  echo=False))


def read_constant_table(data: bytes, filename: str = "<bytecode>") -> ConstantTable:
    def unpack(fmt: str, offset: int, what: str) -> tuple[int, ...]:
        size = struct.calcsize(fmt)
        if offset < 0 or offset + size > len(data):
            raise _fail(f"the {what} at byte {offset} lies outside the table "
                        f"({len(data)} bytes)", filename)
        values: tuple[int, ...] = struct.unpack_from(fmt, data, offset)
        return values

    def string(offset: int, what: str) -> str:
        if not 0 <= offset < len(data):
            raise _fail(f"the {what} at byte {offset} lies outside the table", filename)
        end = data.find(b"\0", offset)
        if end < 0:
            raise _fail(f"the {what} at byte {offset} has no terminating NUL", filename)
        return data[offset:end].decode("latin-1")

    size, creator, _version, count, info, flags, target = unpack("<7I", 0, "header")
    if size != _HEADER_SIZE:
        raise _fail(f"header size {size}, expected {_HEADER_SIZE}", filename)
    constants = []
    for i in range(count):
        name, rset, rindex, rcount, _, type_at, default_at = unpack(
            "<I4HII", info + 20 * i, f"constant record {i}")
        if rset >= len(REGISTER_SETS):
            raise _fail(f"constant {i}: register set {rset} is not 0-3", filename)
        kind, type_, rows, columns, elements, _members, _member_at = unpack(
            "<6HI", type_at, f"type record of constant {i}")
        default = None
        if default_at:
            raw = unpack(f"<{4 * rcount}I", default_at, f"default value of constant {i}")
            default = tuple(float32_from_bits(w) for w in raw)
        constants.append(Constant(
            string(name, f"name of constant {i}"), REGISTER_SETS[rset], rindex, rcount,
            CLASSES[kind] if kind < len(CLASSES) else f"class{kind}",
            TYPES[type_] if type_ < len(TYPES) else f"type{type_}", rows, columns,
            max(elements, 1), default))
    return ConstantTable(tuple(constants), string(creator, "creator") if creator else "",
                         string(target, "target") if target else "", flags)


def ctab_block(table: ConstantTable, profile: Profile) -> tuple[int, ...]:
    """The comment-block DWORDs ('CTAB' and the table) that ``read_constant_table`` reads
    back as ``table`` (struct members are not written)."""
    records = bytearray()
    tail = bytearray()
    base = _HEADER_SIZE + 20 * len(table.constants)

    def put(blob: bytes, align: int = 4) -> int:
        while (base + len(tail)) % align:
            tail.append(0)
        at = base + len(tail)
        tail.extend(blob)
        return at

    for c in table.constants:
        name_at = put(c.name.encode("latin-1") + b"\0")
        type_at = put(struct.pack("<6HI", CLASSES.index(c.kind), TYPES.index(c.type), c.rows,
                                  c.columns, c.elements, 0, 0))
        default_at = 0
        if c.default is not None:
            if len(c.default) != 4 * c.register_count:
                raise ValueError(f"constant '{c.name}': a default holds 4 values per register")
            default_at = put(struct.pack(f"<{len(c.default)}I",
                                         *(float32_bits(v) for v in c.default)))
        records += struct.pack("<I4HII", name_at, REGISTER_SETS.index(c.register_set),
                               c.register_index, c.register_count, 0, type_at, default_at)
    creator_at = put(table.creator.encode("latin-1") + b"\0")
    target_at = put((table.target or profile.value).encode("latin-1") + b"\0")
    header = struct.pack("<7I", _HEADER_SIZE, creator_at, profile.version_token,
                         len(table.constants), _HEADER_SIZE, table.flags, target_at)
    data = bytes(header + records + tail)
    data += b"\0" * (-len(data) % 4)
    return (CTAB_FOURCC, *(int.from_bytes(data[i:i + 4], "little")
                           for i in range(0, len(data), 4)))

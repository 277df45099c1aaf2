"""API constants (c#, i#, b#) and samplers as GL uniforms, skipping what the GLSL lacks.

The linker drops inactive uniforms and trims arrays to the highest index used + 1, so every
write first asks the program what survived.  Constants the shader ``def``s are compiled into
the code and are not uploaded.
"""
from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..diagnostics import UsageError
from ..glsl.sm1 import bump_matrix_uniform, luminance_uniform, projected_uniform
from .context import GLObject, raw_gl
from .interface import Bindings

_KEY = re.compile(r"^([cib])(\d+)$")
_LIMITS = {"c": 256, "i": 16, "b": 16}

# file letter -> register index -> its row: four numbers (c#, i#) or one bool (b#)
ConstantTable = dict[str, dict[int, tuple[float, ...] | tuple[bool]]]


def constant_table(constants: Mapping[str, Any] | None, stage: str) -> ConstantTable:
    """``{'c': {0: (x, y, z, w)}, 'i': {...}, 'b': {...}}`` from the user's mapping."""
    table: ConstantTable = {"c": {}, "i": {}, "b": {}}
    for key, value in (constants or {}).items():
        m = _KEY.match(str(key))
        if not m:
            raise UsageError("constants", f"{key!r} is not a constant register (c#, i#, b#)")
        file, index = m.group(1), int(m.group(2))
        if index >= _LIMITS[file]:
            raise UsageError("constants", f"{key} is beyond the {file}# file "
                             f"({_LIMITS[file]} registers)")
        if file == "b":
            table["b"][index] = (bool(np.asarray(value).reshape(-1)[0]),)
            continue
        vals = np.asarray(value, dtype=np.float64).reshape(-1)
        if vals.size > 4:
            raise UsageError("constants", f"{key} takes up to 4 values, not {vals.size}")
        table[file][index] = tuple(float(v) for v in vals) + (0.0,) * (4 - vals.size)
    return table


def upload_constants(prog: GLObject, bindings: Bindings, table: ConstantTable,
                     extra: Mapping[str, Any] | None = None) -> None:
    """Upload the API constants (and ``extra`` uniforms such as ``posFixup``) the program
    kept, as loose uniforms or into the stage's uniform block (glsl450)."""
    if bindings.block is not None:
        _upload_block(prog, bindings.block, table, bindings.baked, dict(extra or {}))
    for name, value in (extra or {}).items():
        if name in prog and bindings.block is None:
            prog[name].value = tuple(value)
    for reg, var in bindings.constants.items():
        if var.name not in prog:
            continue  # removed by the linker: nothing reads it
        uniform = prog[var.name]
        m = _KEY.match(reg)
        if m:  # one uniform per register
            file, rows = m.group(1), [int(m.group(2))]
        else:
            file, rows = reg, list(range(max(1, uniform.array_length)))
        data = [_row(file, table[file].get(i), f"{file}{i}" in bindings.baked) for i in rows]
        buf: np.ndarray
        if file == "b":
            buf = np.array([d[0] for d in data], dtype=np.int32)
        elif file == "i" or var.type.startswith("ivec") or var.type == "int":
            buf = np.array(data, dtype=np.int32)[:, :var.components]
        else:
            buf = np.array(data, dtype=np.float32)[:, :var.components]
        uniform.write(np.ascontiguousarray(buf).tobytes())


def _upload_block(prog: GLObject, block: Any, table: ConstantTable, baked: frozenset[str],
                  extra: dict[str, Any]) -> None:
    """One std140 buffer laid out as the emitter's interface says, bound at its binding
    (moderngl sets block members only through a buffer)."""
    if block.name not in prog:
        return  # nothing reads it
    data = bytearray(block.size)
    for m in block.members:
        rows: list[tuple[int, Any]] = []
        if m.name in extra:
            rows = [(m.offset, tuple(extra[m.name]))]
        elif m.file:
            rows = [(m.offset + k * m.array_stride,
                     _row(m.file, table[m.file].get(k), f"{m.file}{k}" in baked))
                    for k in range(max(m.length, 1))]
        for at, row in rows:
            if m.file == "b":
                packed = np.array([1 if row[0] else 0], np.int32)
            elif m.file == "i":
                packed = np.array(row, np.int32)
            else:
                packed = np.array(row, np.float32)
            data[at:at + packed.nbytes] = packed.tobytes()
    keep = prog.extra if isinstance(prog.extra, dict) else {}
    ubo = keep.get(block.name)
    if ubo is None or ubo.size != len(data):
        if ubo is not None:
            ubo.release()
        ubo = prog.ctx.buffer(bytes(data))
        keep[block.name] = ubo  # one buffer per program and block, rewritten each run
        prog.extra = keep
    else:
        ubo.write(bytes(data))
    ubo.bind_to_uniform_block(block.binding)
    prog[block.name].binding = block.binding


def _row(file: str, value: tuple[float, ...] | tuple[bool] | None,
         baked: bool) -> tuple[float, ...] | tuple[bool]:
    if value is None or baked:
        return (False,) if file == "b" else (0, 0, 0, 0)
    if file == "i":
        return tuple(int(round(v)) for v in value)
    return value


def bind_samplers(prog: GLObject, bindings: Bindings, textures: Mapping[str, Any] | None,
                  make_texture: Callable[[Any, str], GLObject | tuple[GLObject, bool]]
                  ) -> list[GLObject]:
    """Upload each s# the shader samples; returns the GL textures to release after the draw.

    ``make_texture`` gives a GL texture (the caller's to release) or a (texture, release?)
    pair, for textures kept between runs."""
    textures = dict(textures or {})
    for key in textures:
        if not re.fullmatch(r"s\d+", str(key)):
            raise UsageError("textures", f"{key!r} is not a sampler register (s0..s15)")
    made, units = [], []
    for unit, (index, var) in enumerate(sorted(bindings.samplers.items())):
        if var.name not in prog:
            continue
        prog[var.name].value = unit
        units.append(unit)
        tex = textures.get(f"s{index}")
        if tex is None:
            # An empty unit reads (0, 0, 0, 1) on llvmpipe, like D3D9 with no texture set.
            continue
        got = make_texture(tex, f"textures['s{index}']")
        made.append((unit, got) if isinstance(got, tuple) else (unit, (got, True)))
    # Bind only after all are made: making one binds it to unit 0 to set its parameters.
    # Each unit is emptied first: a unit keeps what an earlier run bound to it (on each of
    # its targets), which an unbound sampler, or one of another kind, would read.
    gl = raw_gl()
    for unit in units:
        gl.empty_unit(unit)
    for unit, (gl_tex, _) in made:
        gl_tex.use(location=unit)
    bind_stage_state(prog, textures, bindings.block)
    return [t for _, (t, owned) in made if owned]


def bind_stage_state(prog: GLObject, textures: Mapping[str, Any], block: Any = None) -> None:
    """SM1 texture-stage state: each texture's ``bump_matrix`` (m00, m01, m10, m11),
    ``luminance`` (scale, offset) and ``projected`` flag into the stage's uniforms (glsl450:
    the members of the constant block); unset state is written as D3D9's default 0."""
    members = {m.name: m for m in block.members} if block is not None else {}
    ubo = prog.extra.get(block.name) if block is not None and isinstance(prog.extra, dict) \
        else None

    def put(name: str, values: tuple[float, ...]) -> None:
        if name in prog:
            prog[name].value = values[0] if len(values) == 1 else values
        elif name in members and ubo is not None:  # glsl450: a member of the block
            ubo.write(np.array(values, np.float32).tobytes(), offset=members[name].offset)

    # Every stage the program has is written, set or not: programs are cached, so a uniform
    # keeps what an earlier run gave it unless this run writes it again.
    for index in range(16):
        key, tex = f"s{index}", textures.get(f"s{index}")
        put(projected_uniform(index), (1.0 if getattr(tex, "projected", False) else 0.0,))
        for name, attr, count in ((bump_matrix_uniform(index), "bump_matrix", 4),
                                  (luminance_uniform(index), "luminance", 2)):
            if name not in prog and name not in members:
                continue
            value = getattr(tex, attr, None)
            if value is None:
                put(name, (0.0,) * count)
                continue
            values = tuple(float(v) for v in np.asarray(value, dtype=np.float64).reshape(-1))
            if len(values) != count:
                raise UsageError("textures", f"{key}.{attr} takes {count} numbers, not "
                                 f"{len(values)}")
            put(name, values)

"""Texture lookups and texkill in the compiled kernels, bit for bit the numpy sampler's.

The numpy engine samples in texturing.py (the lookup's LOD) and textures.py (addressing,
filtering, mips); this module writes the same arithmetic, in the same order and precision,
as scalar per-lane Python source for numba.  A lookup's *configuration* (sampler kind, texel
format, min/mag and mip filters, address modes, border colour, LOD bias, the level range
and how the LOD is found) goes into the generated source, hence into the kernel's cache key;
the texels (the texture's one store, ``Texture.texel_store``) and each level's offset and
size (``Texture.level_geometry``) are passed as arrays, so a texture of another size or
content reuses the kernel.  Per configuration one helper ``texN(x, y, z, lod, S, G, H)``
returns the four channels; rgba16f texels are read through a 65536-entry float32 table ``H``
made by numpy's own half-to-float cast.

Where the float64 steps are exact (coordinates, texel positions, weights, cube faces) any
order gives numpy's bits; where rounding happens (float32 weight products, the tap sums,
the division by 255, the border term) the generated code keeps numpy's order: taps z-major,
then y, then x, weight ``((wx * wy) * wz) * scale``, one border-weight sum per level.  A
tap of weight 0 is skipped: numpy adds ``texel * 0`` (zeroed for non-finite textures), and
the sum, which starts at +0 and gains only such terms, is never -0, so adding +/-0 leaves it
as it is.  Per lane, a linear-mip lane whose LOD has no fraction reads one level; numpy
decides that per chunk of lanes (``not np.any(frac)``), which gives the same values except
that its single-tap path for point filtering returns float texels as stored (-0 and sNaN
kept) where the accumulating path does not: point filtering with linear mips of a float
texture is left to numpy (``lookup_reason``).

Level of detail.  texldl reads s0.w and texldb adds s0.w (when the texture's mips can
change the result), as texturing.py does.  Implicit LODs (texld, texldp, texldb on a 2D or
volume texture whose lanes form an image) need the coordinates of the lane's 2x2 quad
neighbours, and texldd's come from its gradient operands; both end in numpy's ``log2``
(numba's float64 log2 differs from numpy's SIMD one in the last bit now and then).  So such
a lookup starts a new segment, preceded by a *LOD pass*: a generated function that runs
after every part of the previous segment has finished (the runner waits for all its
threads), so every lane of the tile holds its final coordinates and any neighbour may be
read, whatever part it is in; it writes the footprint ``fmax(sx2, sy2)`` per lane into the
scratch row ``Q``, the runner takes ``0.5 * log2`` of the row with numpy (``finish_lod``),
and the lookup reads ``Q[lane]``.  The quad's shape (the image width and the tile's row
count) comes in the ``Z`` array.

texkill compiled: a lane's ``K`` byte is set when any of x, y, z, w < 0 (NaN is not); the
runner ORs the tile's ``K`` into the killed mask after the kernels (``apply_kills``), as
the numpy KillOp would have.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...ir import (
    INSTRUCTIONS,
    Instruction,
    Lookup,
    Opcode,
    RegisterFile,
    SourceModifier,
    components_read,
)
from ..textures import Texture

if TYPE_CHECKING:
    from ..engine import Plan
    from ..operands import TileState
    from ..texturing import KillOp, TextureOp

__all__ = ["TextureConfig", "CompiledLookup", "CompiledKill", "LodPass", "Layout",
           "lookup_reason", "compiled_lookup", "parameters", "helper_names", "helper_source",
           "emit_step", "emit_lod_pass", "Resources"]

Writer = Callable[[int, str], None]

_LIMIT = 2.0 ** 24   # textures.py's _COORD_LIMIT
_NO_LOD = "none"


@dataclass(frozen=True)
class TextureConfig:
    """Everything about a bound texture (or an unbound sampler) the generated code reads."""

    kind: str                     # 2d | cube | volume
    format: str | None            # rgba8 | rgba16f | rgba32f; None: no texture bound
    filter: str = "point"
    mip_filter: str = "none"
    modes: tuple[str, ...] = ("wrap", "wrap")   # per coordinate axis as sampled
    border: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)   # float32 values
    lod_bias: float = 0.0
    top: int = 0                  # the most detailed level allowed
    last: int = 0                 # levels - 1

    @classmethod
    def of(cls, tex: Texture | None, kind: str) -> TextureConfig:
        if tex is None:
            return cls(kind, None)
        st = tex.state
        modes = ("clamp", "clamp") if kind == "cube" else \
            (st.address_u, st.address_v, st.address_w)[:2 if kind == "2d" else 3]
        last = tex.levels - 1
        return cls(kind, tex.format, st.filter, st.mip_filter, modes,
                   tuple(float(np.float32(c)) for c in st.border_color), st.mip_lod_bias,
                   min(st.max_mip_level, last), last)

    @property
    def uses_lod(self) -> bool:
        """texturing._uses_lod: whether a level of detail can change what is read."""
        return self.format is not None and self.last > 0 and self.mip_filter != "none"

    @property
    def one_level(self) -> bool:
        """Whether every lane reads one level (textures.Texture._mip_plan)."""
        return self.last == 0 or self.mip_filter in ("none", "point")

    @property
    def direct(self) -> bool:
        """The sampler's single-tap path: the texel as stored, not summed into +0."""
        return self.filter == "point" and self.one_level and "border" not in self.modes


@dataclass(frozen=True)
class CompiledLookup:
    """A texld* step written into a kernel: the instruction, its sampler and how its LOD
    is found: 'none', 'w' (texldl: s0.w), 'bias' (s0.w alone: texldb without quads),
    'quads' / 'gradients' (a LOD pass), 'quads+bias' (a LOD pass, then + s0.w)."""

    ins: Instruction
    sampler: int
    config: TextureConfig
    lod: str

    @property
    def needs_pass(self) -> bool:
        return self.lod in ("quads", "gradients", "quads+bias")


@dataclass(frozen=True)
class CompiledKill:
    """A texkill step written into a kernel."""

    ins: Instruction


@dataclass(frozen=True)
class LodPass:
    """The LOD pass before a lookup (a function of its own; see the module docstring)."""

    lookup: CompiledLookup


Entry = CompiledLookup | CompiledKill | LodPass


def lookup_reason(op: TextureOp | KillOp, inputs: Sequence[object], fp32: bool
                  ) -> str | None:
    """Why this lookup or texkill step cannot be compiled (None: it can)."""
    ins = op.ins
    if not fp32:
        return f"registers in {op.fmt.name} (only fp32 lookups are compiled yet)"
    if ins.predicate is not None or ins.shift or ins.coissue:
        return "shift, co-issue or predicate"
    for src in ins.srcs:
        if src.relative is not None or src.modifier is not SourceModifier.NONE:
            return "a relative or modified source"
        if src.register.file in (RegisterFile.INPUT, RegisterFile.TEXCOORD) and \
                src.register not in inputs:
            return f"source {src.register} not loaded"
        if src.register.file not in (RegisterFile.TEMP, RegisterFile.CONST, RegisterFile.INPUT,
                                     RegisterFile.TEXCOORD, RegisterFile.SAMPLER):
            return f"source {src.register}"
    if ins.opcode is Opcode.TEXKILL:
        return None
    if ins.saturate:
        return "a saturated lookup"
    assert ins.dst is not None   # every lookup writes a register
    if ins.dst.relative is not None:
        return "a relative destination"
    tex = getattr(op, "texture", None)
    if tex is not None and tex.format != "rgba8" and tex.state.filter == "point" and \
            tex.state.mip_filter == "linear" and tex.levels > 1:
        return "point filtering with linear mips of a float texture (numpy picks one or " \
               "two levels per chunk of lanes)"
    return None


def compiled_lookup(op: TextureOp | KillOp, plan: Plan) -> CompiledLookup | CompiledKill:
    """The compiled form of a step ``lookup_reason`` accepted."""
    if op.ins.opcode is Opcode.TEXKILL:
        return CompiledKill(op.ins)
    sampler = int(op.sampler)   # type: ignore[union-attr]   # a TextureOp
    kind = str(op.kind)         # type: ignore[union-attr]
    config = TextureConfig.of(op.texture, kind)   # type: ignore[union-attr]
    lookup = INSTRUCTIONS[op.ins.opcode].lookup
    lead = plan.args.lead
    image = len(lead) == 2 and lead[1] > 0
    lod = _NO_LOD
    if config.uses_lod:
        if lookup is Lookup.LOD:
            lod = "w"
        elif kind == "cube" or (not image and lookup is not Lookup.GRADIENTS):
            lod = "bias" if lookup is Lookup.BIASED else _NO_LOD
        elif lookup is Lookup.GRADIENTS:
            lod = "gradients"
        else:
            lod = "quads+bias" if lookup is Lookup.BIASED else "quads"
    return CompiledLookup(op.ins, sampler, config, lod)


# -- the kernels' extra parameters ------------------------------------------------------

_RO = "Array({t}, {d}, 'C', readonly=True)"
_STORE_TYPES = {"rgba8": _RO.format(t="uint32", d=1), "rgba32f": _RO.format(t="float32", d=2),
                "rgba16f": _RO.format(t="uint16", d=2)}


def _lookups(entries: Sequence[object]) -> list[CompiledLookup]:
    out = []
    for e in entries:
        if isinstance(e, LodPass):
            e = e.lookup
        if isinstance(e, CompiledLookup):
            out.append(e)
    return out


def parameters(entries: Sequence[object]) -> list[tuple[str, str]]:
    """(name, numba type) of the parameters a module's kernels take after the outputs:
    ``K`` (kills), ``Q`` (LOD row) and ``Z`` (quad shape) when used, then per bound sampler
    ``S#`` (texels) and ``G#`` (levels: offset, width, height, depth), then ``H`` (the half
    table) when an rgba16f texture is read; [] for a module without lookups or kills."""
    lookups = _lookups(entries)
    out: list[tuple[str, str]] = []
    if any(isinstance(e, CompiledKill) for e in entries):
        out.append(("K", "uint8[::1]"))
    if any(e.needs_pass for e in lookups):
        out += [("Q", "float64[::1]"), ("Z", "int64[::1]")]
    formats: dict[int, str] = {}
    for e in lookups:
        if e.config.format is not None:
            formats[e.sampler] = e.config.format
    for s in sorted(formats):
        out += [(f"S{s}", _STORE_TYPES[formats[s]]), (f"G{s}", _RO.format(t="int64", d=2))]
    if "rgba16f" in formats.values():
        out.append(("H", _RO.format(t="float32", d=1)))
    return out


class Resources:
    """The arrays behind ``parameters`` for one run, and what the runner does with them."""

    def __init__(self, entries: Sequence[object], plan: Plan) -> None:
        self.names = [name for name, _ in parameters(entries)]
        self.textures: dict[str, np.ndarray] = {}
        for e in _lookups(entries):
            tex = plan.args.textures.get(e.sampler)
            if tex is not None and f"S{e.sampler}" not in self.textures:
                store = tex.texel_store()
                self.textures[f"S{e.sampler}"] = store.view(np.uint16) \
                    if tex.format == "rgba16f" else store
                self.textures[f"G{e.sampler}"] = tex.level_geometry()
        if "H" in self.names:
            self.textures["H"] = _half_table()
        lead = plan.args.lead
        self.width = int(lead[1]) if len(lead) == 2 and lead[1] > 0 else 0
        self.n = -1
        self.rows: dict[str, np.ndarray] = {}

    def arguments(self, st: TileState) -> tuple[np.ndarray, ...]:
        """The extra arguments for this tile's kernel calls (the kill bytes cleared)."""
        if st.n != self.n:
            self.n = st.n
            self.rows = {"K": np.zeros(st.n, np.uint8), "Q": np.zeros(st.n, np.float64),
                         "Z": np.zeros(2, np.int64)}
        self.rows["K"].fill(0)
        z = self.rows["Z"]
        z[0] = self.width
        z[1] = st.n // self.width if self.width else 0
        return tuple(self.rows[n] if n in self.rows else self.textures[n] for n in self.names)

    def finish_lod(self, st: TileState) -> None:
        """After a LOD pass: Q = 0.5 * log2(Q), numpy's log2 as Texture.lod_from_derivatives
        takes it."""
        q = self.rows["Q"]
        with np.errstate(divide="ignore", invalid="ignore"):
            np.log2(q, out=q)
            np.multiply(0.5, q, out=q)

    def apply_kills(self, st: TileState) -> None:
        """The compiled texkills' lanes into the tile's killed mask (as KillOp leaves it)."""
        if "K" not in self.names:
            return
        kill = self.rows["K"].view(bool)
        st.killed = kill.copy() if st.killed is None else (st.killed | kill)


def _half_table() -> np.ndarray:
    """float32 of every float16 bit pattern, by numpy's cast (the sampler's own)."""
    table = np.arange(1 << 16, dtype=np.uint32).astype(np.uint16).view(np.float16)
    out: np.ndarray = table.astype(np.float32)
    out.flags.writeable = False
    return out


# -- the per-configuration sampling helper ----------------------------------------------

def helper_names(entries: Sequence[object]) -> dict[tuple[TextureConfig, bool], str]:
    """A helper name per (configuration, whether a LOD is given) the module samples."""
    names: dict[tuple[TextureConfig, bool], str] = {}
    for e in _lookups(entries):
        key = (e.config, e.lod != _NO_LOD)
        if e.config.format is not None and key not in names:
            names[key] = f"tex{len(names)}"
    return names


def helper_source(entries: Sequence[object]) -> list[str]:
    """The source lines of every sampling helper the module's lookups call."""
    lines: list[str] = []
    for (config, has_lod), name in helper_names(entries).items():
        lines += ["", ""] + _helper(name, config, has_lod)
    return lines


def _helper(name: str, cfg: TextureConfig, has_lod: bool) -> list[str]:
    out: list[str] = []

    def w(depth: int, text: str) -> None:
        out.append("    " * depth + text)

    w(0, "@njit(nogil=True, cache=True, error_model=\"numpy\")")
    w(0, f"def {name}(x, y, z, lod, S, G, H):")
    w(1, f"# {cfg}")
    w(1, "ZERO = np.float32(0.0)")
    w(1, "ONE = np.float32(1.0)")
    axes = ["x", "y"] if cfg.kind == "2d" else ["x", "y", "z"]
    for a in axes:   # textures._sanitize: +/-inf -> +/-2**24, NaN -> 0
        w(1, f"{a} = min(max(np.float64({a}), {-_LIMIT!r}), {_LIMIT!r})")
        w(1, f"if {a} != {a}: {a} = 0.0")
    layer = "0"
    if cfg.kind == "cube":
        _cube(w)
        axes, layer = ["s", "t"], "face"
    for c in range(4):
        w(1, f"a{c} = ZERO")
    border = "border" in cfg.modes
    if cfg.last == 0 or cfg.mip_filter == "none":
        _level(w, 1, cfg, axes, layer, str(cfg.top), None, 0)
    else:
        if has_lod:   # np.nan_to_num(lod, nan=0, posinf=1e9, neginf=-1e9) + bias
            w(1, "lam = lod")
            w(1, "if lam != lam: lam = 0.0")
            w(1, "elif lam == np.inf: lam = 1e9")
            w(1, "elif lam == -np.inf: lam = -1e9")
            w(1, f"lam = lam + {cfg.lod_bias!r}")
        else:
            w(1, f"lam = np.float64({cfg.lod_bias!r})")
        w(1, f"lam = min(max(lam, {float(cfg.top)!r}), {float(cfg.last)!r})")
        if cfg.mip_filter == "point":   # the nearest level, ties to the more detailed one
            w(1, f"lv = int(max(np.ceil(lam + 0.5) - 1.0, {float(cfg.top)!r}))")
            _level(w, 1, cfg, axes, layer, "lv", None, 0)
        else:
            w(1, "l0f = np.floor(lam)")
            w(1, "frac = lam - l0f")
            w(1, "l0 = int(l0f)")
            w(1, "if frac == 0.0:")
            _level(w, 2, cfg, axes, layer, "l0", None, 0)
            w(1, "else:")
            w(2, f"l1 = min(l0 + 1, {cfg.last})")
            w(2, "m0 = np.float32(1.0 - frac)")
            w(2, "m1 = np.float32(frac)")
            _level(w, 2, cfg, axes, layer, "l0", "m0", 0)
            _level(w, 2, cfg, axes, layer, "l1", "m1", 1)
            if border:
                w(2, "bw0 = bw0 + bw1")
    if cfg.direct:
        w(1, "return a0, a1, a2, a3")
        return out
    if cfg.format == "rgba8":
        for c in range(4):
            w(1, f"a{c} = a{c} / np.float32(255.0)")
    if border:
        for c in range(4):
            w(1, f"a{c} = a{c} + np.float32({cfg.border[c]!r}) * bw0")
    w(1, "return a0, a1, a2, a3")
    return out


def _cube(w: Writer) -> None:
    """textures.cube_face for one lane: the face, then s, t in [0, 1]."""
    w(1, "ux = abs(x)")
    w(1, "uy = abs(y)")
    w(1, "uz = abs(z)")
    w(1, "if ux >= uy and ux >= uz:")
    w(2, "ma = x")
    w(2, "face = 0 if x >= 0.0 else 1")   # major < 0 picks the negative face (-0 does not)
    w(1, "elif uy >= uz:")
    w(2, "ma = y")
    w(2, "face = 2 if y >= 0.0 else 3")
    w(1, "else:")
    w(2, "ma = z")
    w(2, "face = 4 if z >= 0.0 else 5")
    w(1, "ma = abs(ma)")
    # (sc, tc) per face, textures._CUBE_FACES: a sign times one coordinate (exact)
    faces = [("-z", "-y"), ("z", "-y"), ("x", "z"), ("x", "-z"), ("x", "-y"), ("-x", "-y")]
    for f, (sc, tc) in enumerate(faces):
        w(1, f"{'if' if f == 0 else 'elif'} face == {f}:")
        w(2, f"s = {sc}")
        w(2, f"t = {tc}")
    # a NaN can no longer occur (sanitised); ma == 0 reads the centre
    w(1, "if ma > 0.0:")
    w(2, "s = (s / ma + 1.0) * 0.5")
    w(2, "t = (t / ma + 1.0) * 0.5")
    w(1, "else:")
    w(2, "s = 0.5")
    w(2, "t = 0.5")


def _address(w: Writer, d: int, i: str, size: str, mode: str, j: str, inside: str) -> None:
    """textures._address on one integer index: ``j`` in [0, size), ``inside`` for border."""
    i = f"({i})"
    if mode == "wrap":
        w(d, f"{j} = {i} % {size}")   # Python's (and np.mod's) sign: that of the size
    elif mode == "clamp":
        w(d, f"{j} = min(max({i}, 0), {size} - 1)")
    elif mode == "mirror":
        w(d, f"{j} = {i} % (2 * {size})")
        w(d, f"if {j} >= {size}: {j} = 2 * {size} - 1 - {j}")
    elif mode == "mirror_once":
        w(d, f"{j} = min(-1 - {i} if {i} < 0 else {i}, {size} - 1)")
    else:
        w(d, f"{inside} = {i} >= 0 and {i} < {size}")
        w(d, f"{j} = min(max({i}, 0), {size} - 1)")


def _level(w: Writer, d: int, cfg: TextureConfig, axes: list[str], layer: str, level: str,
           scale: str | None, k: int) -> None:
    """One level's taps into a0..a3 (textures.Texture._accumulate, or _point), and its
    border weight into bw{k}."""
    linear = cfg.filter == "linear"
    border = "border" in cfg.modes
    w(d, f"off = G[{level}, 0]")
    sizes = ["G[{}, 1]", "G[{}, 2]", "G[{}, 3]"]
    w(d, f"sw = G[{level}, 1]")
    w(d, f"sh = G[{level}, 2]")
    # per axis: taps as (index, weight or None, inside or None)
    taps: list[list[tuple[str, str | None, str | None]]] = []
    for a, (coord, mode) in enumerate(zip(axes, cfg.modes)):
        size = sizes[a].format(level)
        q = "xyz"[a]
        w(d, f"p{q} = {coord} * {size}")
        ins = mode == "border"
        if not linear:
            w(d, f"i{q} = int(np.floor(p{q}))")
            _address(w, d, f"i{q}", size, mode, f"j{q}", f"n{q}")
            taps.append([(f"j{q}", None, f"n{q}" if ins else None)])
            continue
        w(d, f"p{q} = p{q} - 0.5")
        w(d, f"f{q} = np.floor(p{q})")
        w(d, f"i{q} = int(f{q})")
        w(d, f"f{q} = p{q} - f{q}")
        _address(w, d, f"i{q}", size, mode, f"j{q}0", f"n{q}0")
        _address(w, d, f"i{q} + 1", size, mode, f"j{q}1", f"n{q}1")
        w(d, f"w{q}0 = np.float32(1.0 - f{q})")
        w(d, f"w{q}1 = np.float32(f{q})")
        taps.append([(f"j{q}{t}", f"w{q}{t}", f"n{q}{t}" if ins else None) for t in (0, 1)])
    if border:
        w(d, f"bw{k} = ZERO")
    xs, ys = taps[0], taps[1]
    zs = taps[2] if len(taps) == 3 else [(layer, None, None)]
    for z, wz, iz in zs:
        for y, wy, iy in ys:
            row = f"{y} * sw"
            if z != "0":
                row += f" + {z} * (sh * sw)"
            for x, wx, ix in xs:
                factors = [f for f in (wx, wy, wz, scale) if f is not None]
                inside = [m for m in (ix, iy, iz) if m is not None]
                _tap(w, d, cfg, f"off + {row} + {x}", factors, inside, k)


def _tap(w: Writer, d: int, cfg: TextureConfig, index: str, factors: list[str],
         inside: list[str], k: int) -> None:
    w(d, f"ti = {index}")
    texel = _texel(cfg)
    if cfg.direct:   # textures.Texture._point: the stored texel (rgba8: k / 255)
        for c in range(4):
            v = texel(c)
            w(d, f"a{c} = {v} / np.float32(255.0)" if cfg.format == "rgba8" else f"a{c} = {v}")
        return
    weight = None
    if factors:
        weight = factors[0]
        for f in factors[1:]:
            weight = f"{weight} * {f}"
        w(d, f"wt = {weight}")
    if inside:
        cond = " and ".join(inside)
        w(d, f"inside = {cond}")
        if weight is None:
            w(d, f"bw{k} = bw{k} + (ZERO if inside else ONE)")
            w(d, "wt = ONE if inside else ZERO")
        else:
            w(d, f"bw{k} = bw{k} + (ZERO if inside else wt)")
            w(d, "wt = wt if inside else ZERO")
        weight = "wt"
    if weight is None:
        for c in range(4):
            w(d, f"a{c} = a{c} + {texel(c)}")
        return
    w(d, "if wt != ZERO:")   # a zero-weight tap adds +/-0 (see the module docstring)
    for c in range(4):
        w(d + 1, f"a{c} = a{c} + {texel(c)} * wt")


def _texel(cfg: TextureConfig) -> Callable[[int], str]:
    if cfg.format == "rgba8":   # one little-endian word per texel: R | G<<8 | B<<16 | A<<24
        return lambda c: f"np.float32((S[ti] >> {8 * c}) & 255)"
    if cfg.format == "rgba16f":
        return lambda c: f"H[S[ti, {c}]]"
    return lambda c: f"S[ti, {c}]"


# -- the steps in a kernel's block loop -------------------------------------------------

class Layout:
    """Where a register component lives in a kernel's arrays (codegen's layout: temps
    ``T``, loaded inputs ``I``, constants ``C``, one ``o#`` per output), as source text
    at a given lane index."""

    def __init__(self, inputs: Sequence[object], outputs: Sequence[object],
                 const_size: int) -> None:
        self.inputs = list(inputs)
        self.outputs = list(outputs)
        self.const_size = const_size

    def read(self, src: Any, p: int, lane: str) -> str:
        """Source ``src`` at result-side position p (swizzle and negation applied)."""
        reg = src.register
        comp = src.swizzle.components[p]
        sign = "-" if src.negate else ""
        if reg.file is RegisterFile.CONST:
            text = f"C[{reg.index}, {comp}]" if reg.index < self.const_size else "np.float32(0.0)"
        elif reg.file is RegisterFile.TEMP:
            text = f"T[{reg.index}, {comp}, {lane}]"
        else:
            text = f"I[{self.inputs.index(reg)}, {comp}, {lane}]"
        return f"({sign}{text})"

    def write(self, reg: Any, c: int, lane: str) -> str:
        if reg.file is RegisterFile.TEMP:
            return f"T[{reg.index}, {c}, {lane}]"
        return f"o{self.outputs.index(reg)}[{c}, {lane}]"


def _coords(e: CompiledLookup) -> tuple[int, ...]:
    info = INSTRUCTIONS[e.ins.opcode]
    return components_read(info, 0, (0, 1, 2, 3), 2 if e.config.kind == "2d" else 3)


def emit_step(e: CompiledLookup | CompiledKill, layout: Layout,
              helpers: dict[tuple[TextureConfig, bool], str], w: Writer) -> None:
    """One lookup or texkill inside a kernel's block loop (lanes lo + i)."""
    lane = "lo + i"
    ins = e.ins
    w(2, "for i in range(hi - lo):")
    if isinstance(e, CompiledKill):   # KillOp: any of x, y, z, w < 0 (NaN is not)
        tests = " or ".join(f"{layout.read(ins.srcs[0], p, lane)} < 0.0" for p in range(4))
        w(3, f"if {tests}:")
        w(4, "K[lo + i] = 1")
        return
    assert ins.dst is not None   # a lookup writes a register
    mask = ins.dst.mask.components
    cfg = e.config
    if cfg.format is None:   # no texture bound: (0, 0, 0, 1), texturing.TextureOp
        for c in mask:
            one = "np.float32(1.0)" if c == 3 else "np.float32(0.0)"
            w(3, f"{layout.write(ins.dst.register, c, lane)} = {one}")
        return
    for p in _coords(e):
        w(3, f"s0_{p} = {layout.read(ins.srcs[0], p, lane)}")
    n = 2 if cfg.kind == "2d" else 3
    for c in range(n):   # texldp: each quotient rounded to float32 (fp32 registers)
        w(3, f"c{c} = s0_{c} / s0_3" if ins.opcode is Opcode.TEXLDP else f"c{c} = s0_{c}")
    lod = {"none": "0.0", "w": "np.float64(s0_3)", "bias": "np.float64(s0_3)",
           "quads": "Q[lo + i]", "gradients": "Q[lo + i]",
           "quads+bias": "Q[lo + i] + np.float64(s0_3)"}[e.lod]
    z = "c2" if n == 3 else "np.float32(0.0)"
    name = helpers[(cfg, e.lod != _NO_LOD)]
    half = "H" if cfg.format == "rgba16f" else f"G{e.sampler}"   # (unused when not rgba16f)
    w(3, f"r0, r1, r2, r3 = {name}(c0, c1, {z}, {lod}, S{e.sampler}, G{e.sampler}, {half})")
    for c in mask:   # every component computed before any is written (dst may be s0)
        w(3, f"{layout.write(ins.dst.register, c, lane)} = r{c}")


def emit_lod_pass(p: LodPass, layout: Layout, w: Writer) -> None:
    """The body of a LOD pass function over lanes [start, stop) (the caller writes the
    ``def``): Q[j] = fmax(sx2, sy2) of Texture.lod_from_derivatives."""
    e = p.lookup
    ins = e.ins
    n = 2 if e.config.kind == "2d" else 3
    s = e.sampler
    w(1, f"W = np.float64(G{s}[0, 1])")   # level 0's size
    w(1, f"HH = np.float64(G{s}[0, 2])")
    w(1, f"DD = np.float64(G{s}[0, 3])")
    w(1, "QW = Z[0]")
    w(1, "QR = Z[1]")
    w(1, "for j in range(start, stop):")

    def coord(c: int, lane: str) -> str:
        v = layout.read(ins.srcs[0], c, lane)
        if ins.opcode is Opcode.TEXLDP:
            v = f"({v} / {layout.read(ins.srcs[0], 3, lane)})"
        return f"np.float64({v})"

    if e.lod == "gradients":   # texldd: s2 = d/dx, s3 = d/dy
        for c in range(n):
            w(2, f"dx{c} = np.float64({layout.read(ins.srcs[2], c, 'j')})")
            w(2, f"dy{c} = np.float64({layout.read(ins.srcs[3], c, 'j')})")
    else:   # quads.quad_derivatives: the pair's difference, an odd last one with its left
        w(2, "r = j // QW")
        w(2, "x = j - r * QW")
        w(2, "if QW >= 2:")
        w(3, "xa = x - x % 2 if x < QW - QW % 2 else QW - 2")
        w(3, "a = r * QW + xa")
        for c in range(n):
            w(3, f"dx{c} = {coord(c, 'a + 1')} - {coord(c, 'a')}")
        w(2, "else:")
        for c in range(n):
            w(3, f"dx{c} = 0.0")
        w(2, "if QR >= 2:")
        w(3, "ya = r - r % 2 if r < QR - QR % 2 else QR - 2")
        w(3, "a = ya * QW + x")
        for c in range(n):
            w(3, f"dy{c} = {coord(c, 'a + QW')} - {coord(c, 'a')}")
        w(2, "else:")
        for c in range(n):
            w(3, f"dy{c} = 0.0")
    for d in ("x", "y"):
        w(2, f"s{d}2 = (d{d}0 * W) * (d{d}0 * W) + (d{d}1 * HH) * (d{d}1 * HH)")
        if e.config.kind == "volume":
            w(2, f"s{d}2 = s{d}2 + (d{d}2 * DD) * (d{d}2 * DD)")
    # np.fmax: a NaN loses to a number
    w(2, "if sx2 != sx2:")
    w(3, "m = sy2")
    w(2, "elif sy2 != sy2:")
    w(3, "m = sx2")
    w(2, "else:")
    w(3, "m = sx2 if sx2 >= sy2 else sy2")
    w(2, "Q[j] = m")

"""IR nodes: frozen dataclasses, spans kept out of equality.

Every node is immutable; passes build new nodes with ``dataclasses.replace``.  Register
swizzles are stored expanded to four components (``.xy`` is ``(0, 1, 1, 1)``), which is what
the hardware reads, so two spellings of the same swizzle compare equal.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from functools import lru_cache

from ..diagnostics import Span
from .opcodes import INSTRUCTIONS, InstructionInfo, Opcode

COMPONENTS = "xyzw"
COLOR_COMPONENTS = "rgba"


class Profile(StrEnum):
    """Every Direct3D 9 shader model.  The value is the canonical version line.

    Version tokens (D3DPS_VERSION / D3DVS_VERSION in d3d9types.h, "Shader version token",
    learn.microsoft.com .../direct3d9/shader-version-token): 0xFFFF for pixel and 0xFFFE for
    vertex shaders in the high word, then major and minor; ``_2_x`` is written as minor 1
    (what fxc and Wine write for vs_2_x/ps_2_x), so ``ps_2_x`` is 0xFFFF0201.
    """

    VS_1_1 = "vs_1_1"
    VS_2_0 = "vs_2_0"
    VS_2_X = "vs_2_x"
    VS_3_0 = "vs_3_0"
    PS_1_1 = "ps_1_1"
    PS_1_2 = "ps_1_2"
    PS_1_3 = "ps_1_3"
    PS_1_4 = "ps_1_4"
    PS_2_0 = "ps_2_0"
    PS_2_X = "ps_2_x"
    PS_3_0 = "ps_3_0"

    @classmethod
    def parse(cls, text: str) -> Profile:
        """``ps_1_4``, ``PS.1.4``, ``vs.2.X`` → the profile; ValueError names the accepted ones."""
        name = text.strip().lower().replace(".", "_")
        try:
            return cls(name)
        except ValueError:
            raise ValueError(f"'{text}' is not a shader profile (one of "
                             f"{', '.join(p.value for p in cls)})") from None

    @classmethod
    def from_token(cls, token: int) -> Profile:
        """The profile a bytecode version token names; ValueError for any other DWORD."""
        for p in cls:
            if p.version_token == token:
                return p
        raise ValueError(f"0x{token & 0xFFFFFFFF:08X} is not a Direct3D 9 shader version token")

    # A member is the str of its value: str methods read it without Enum's ``value``
    # descriptor (these run for every operand the validator and back ends check).
    @property
    def is_pixel(self) -> bool:
        return str.startswith(self, "ps")

    @property
    def is_vertex(self) -> bool:
        return str.startswith(self, "vs")

    @property
    def major(self) -> int:
        return _MAJOR[self[3]]

    @property
    def minor(self) -> int:
        """The minor version; ``_2_x`` counts as 1, as its version token does."""
        tail = self[5]
        return 1 if tail == "x" else int(tail)

    @property
    def is_2_x(self) -> bool:
        return str.endswith(self, "_x")

    @property
    def version_token(self) -> int:
        stage = 0xFFFF if self.is_pixel else 0xFFFE
        return stage << 16 | self.major << 8 | self.minor


_MAJOR = {"1": 1, "2": 2, "3": 3}


class RegisterFile(StrEnum):
    """Register types assembly can name, in every shader model; the value is the canonical
    prefix the printer writes.  D3DSHADER_PARAM_REGISTER_TYPE numbers: ``registers.REGISTER_TYPE``.

    ``t#`` is one file in every pixel model: the texture register of ps_1_1–ps_1_3 (a sampled
    colour, or a coordinate after texcoord), the coordinate input of ps_1_4 and ps_2_0/2_x
    (D3DSPR_TEXTURE in all of them).  ``o#`` is vs_3_0's output file; vPos and vFace are
    ps_3_0's D3DSPR_MISCTYPE registers (index 0 and 1).
    """

    TEMP = "r"
    INPUT = "v"
    CONST = "c"
    TEXCOORD = "t"  # ps t#: texture register (ps_1_1-1_3) / texture coordinate (ps_1_4+)
    SAMPLER = "s"
    CONST_INT = "i"
    CONST_BOOL = "b"
    ADDR = "a"
    LOOP = "aL"
    LABEL = "l"
    PREDICATE = "p"  # p0 (vs_2_x, ps_2_x with predication, vs_3_0, ps_3_0)
    POSITION_IN = "vPos"  # ps_3_0 misc register 0
    FACE_IN = "vFace"  # ps_3_0 misc register 1
    POSITION_OUT = "oPos"
    FOG_OUT = "oFog"
    POINT_SIZE_OUT = "oPts"
    COLOR_OUT = "oD"  # vs colour outputs oD0/oD1
    TEXCOORD_OUT = "oT"
    OUTPUT = "o"  # vs_3_0 outputs o0..o11 (dcl'd with a usage)
    RENDER_TARGET = "oC"  # ps colour outputs oC0..oC3
    DEPTH_OUT = "oDepth"

    @property
    def numbered(self) -> bool:
        """Whether the canonical spelling carries an index (``r0``) or not (``oPos``, ``aL``)."""
        return self not in _UNNUMBERED

    @property
    def is_output(self) -> bool:
        return self in _OUTPUTS


class RegisterFiles:
    """``RegisterFile``'s members as plain class attributes, for code that tests a register's
    file per operand (the validator, the GLSL back end): on Python 3.11 every
    ``RegisterFile.TEMP`` passes through ``EnumType.__getattr__``'s lookup hook, several
    times the cost of a plain attribute.  ``RegisterFiles.TEMP is RegisterFile.TEMP``
    (tests/ir/test_registries.py checks every member is here)."""

    TEMP = RegisterFile.TEMP
    INPUT = RegisterFile.INPUT
    CONST = RegisterFile.CONST
    TEXCOORD = RegisterFile.TEXCOORD
    SAMPLER = RegisterFile.SAMPLER
    CONST_INT = RegisterFile.CONST_INT
    CONST_BOOL = RegisterFile.CONST_BOOL
    ADDR = RegisterFile.ADDR
    LOOP = RegisterFile.LOOP
    LABEL = RegisterFile.LABEL
    PREDICATE = RegisterFile.PREDICATE
    POSITION_IN = RegisterFile.POSITION_IN
    FACE_IN = RegisterFile.FACE_IN
    POSITION_OUT = RegisterFile.POSITION_OUT
    FOG_OUT = RegisterFile.FOG_OUT
    POINT_SIZE_OUT = RegisterFile.POINT_SIZE_OUT
    COLOR_OUT = RegisterFile.COLOR_OUT
    TEXCOORD_OUT = RegisterFile.TEXCOORD_OUT
    OUTPUT = RegisterFile.OUTPUT
    RENDER_TARGET = RegisterFile.RENDER_TARGET
    DEPTH_OUT = RegisterFile.DEPTH_OUT


_UNNUMBERED = frozenset(
    {RegisterFile.LOOP, RegisterFile.POSITION_OUT, RegisterFile.FOG_OUT,
     RegisterFile.POINT_SIZE_OUT, RegisterFile.DEPTH_OUT, RegisterFile.POSITION_IN,
     RegisterFile.FACE_IN}
)
_OUTPUTS = frozenset(
    {RegisterFile.POSITION_OUT, RegisterFile.FOG_OUT, RegisterFile.POINT_SIZE_OUT,
     RegisterFile.COLOR_OUT, RegisterFile.TEXCOORD_OUT, RegisterFile.OUTPUT,
     RegisterFile.RENDER_TARGET, RegisterFile.DEPTH_OUT}
)


@dataclass(frozen=True, order=True)
class Register:
    file: RegisterFile
    index: int = 0

    def __str__(self) -> str:
        if self.file is RegisterFiles.ADDR:
            return f"a{self.index}"
        if self.file not in _UNNUMBERED:
            return f"{self.file:s}{self.index}"
        return str.__str__(self.file)

    @property
    def name(self) -> str:
        return str(self)


@dataclass(frozen=True)
class Swizzle:
    """Which source component feeds each of the four result components."""

    components: tuple[int, int, int, int] = (0, 1, 2, 3)

    @classmethod
    def parse(cls, letters: str) -> Swizzle:
        """``'xy'`` → xyyy: fewer than four letters repeat the last one (xyzw and rgba mix)."""
        idx = [_letter_index(ch) for ch in letters]
        if not 1 <= len(idx) <= 4:
            raise ValueError(f"a swizzle has 1 to 4 components, not {len(idx)}")
        while len(idx) < 4:
            idx.append(idx[-1])
        return cls(tuple(idx))  # type: ignore[arg-type]

    @classmethod
    def replicate(cls, component: int) -> Swizzle:
        return cls((component,) * 4)

    @property
    def is_identity(self) -> bool:
        return self.components == (0, 1, 2, 3)

    @property
    def is_replicate(self) -> bool:
        return len(set(self.components)) == 1

    @property
    def scalar_component(self) -> int:
        """The component a scalar instruction reads: the last one (Wine's finding, §5.3)."""
        return self.components[3]

    def __getitem__(self, i: int) -> int:
        return self.components[i]

    def text(self) -> str:
        """Shortest canonical spelling, without the dot ('' for the identity)."""
        text = _SWIZZLE_TEXT.get(self.components)
        if text is None:
            text = _SWIZZLE_TEXT[self.components] = _swizzle_text(self.components)
        return text

    def __str__(self) -> str:
        t = self.text()
        return f".{t}" if t else ""


IDENTITY = Swizzle()
# the spelling of each swizzle met (at most 256; the printer and the GLSL comments ask often)
_SWIZZLE_TEXT: dict[tuple[int, ...], str] = {}


def _swizzle_text(components: tuple[int, ...]) -> str:
    if components == (0, 1, 2, 3):
        return ""
    comps = list(components)
    while len(comps) > 1 and comps[-1] == comps[-2]:
        comps.pop()
    return "".join(COMPONENTS[c] for c in comps)


@dataclass(frozen=True)
class WriteMask:
    """Bit i set means component i is written (x = bit 0)."""

    bits: int = 0b1111

    @classmethod
    def parse(cls, letters: str) -> WriteMask:
        idx = [_letter_index(ch) for ch in letters]
        if not idx:
            raise ValueError("a write mask names at least one component")
        if any(b <= a for a, b in zip(idx, idx[1:])):
            raise ValueError("write-mask components must be in xyzw order without repeats")
        return cls(sum(1 << i for i in idx))

    @classmethod
    def of(cls, components: Iterable[int]) -> WriteMask:
        return cls(sum(1 << c for c in set(components)))

    @property
    def components(self) -> tuple[int, ...]:
        if 0 <= self.bits < 16:
            return _MASK_COMPONENTS[self.bits]
        return tuple(i for i in range(4) if self.bits >> i & 1)  # a malformed IR's mask

    @property
    def is_full(self) -> bool:
        return self.bits == 0b1111

    def __contains__(self, component: int) -> bool:
        return bool(self.bits >> component & 1)

    def __len__(self) -> int:
        return len(self.components)

    def __and__(self, other: WriteMask) -> WriteMask:
        return WriteMask(self.bits & other.bits)

    def __or__(self, other: WriteMask) -> WriteMask:
        return WriteMask(self.bits | other.bits)

    def text(self) -> str:
        if 0 <= self.bits < 16:
            return _MASK_TEXT[self.bits]
        return "".join(COMPONENTS[i] for i in self.components)

    def __str__(self) -> str:
        t = self.text()
        return f".{t}" if t else ""


FULL_MASK = WriteMask()
# the components of each 4-bit mask (WriteMask.components, asked for every operand checked)
_MASK_COMPONENTS = tuple(tuple(i for i in range(4) if bits >> i & 1) for bits in range(16))
_MASK_TEXT = tuple("" if bits == 0b1111 else "".join(COMPONENTS[i] for i in comps)
                   for bits, comps in enumerate(_MASK_COMPONENTS))


def _letter_index(ch: str) -> int:
    ch = ch.lower()
    if ch in COMPONENTS:
        return COMPONENTS.index(ch)
    if ch in COLOR_COMPONENTS:
        return COLOR_COMPONENTS.index(ch)
    raise ValueError(f"'{ch}' is not a component letter (x, y, z, w or r, g, b, a)")


@dataclass(frozen=True)
class RelativeAddress:
    """``[a0.x + n]`` or ``[aL + n]``: the offset n is already folded into the register index."""

    register: Register  # a0 or aL
    swizzle: Swizzle = IDENTITY  # a0's component: the validator requires a replicate

    @property
    def component(self) -> int:
        return self.swizzle.components[0]

    def text(self) -> str:
        if self.register.file is RegisterFile.LOOP:
            return "aL"
        return f"{self.register}{self.swizzle}"


class SourceModifier(StrEnum):
    """D3DSHADER_PARAM_SRCMOD_TYPE without its negation, which stays ``Src.negate``: D3D's
    NEG variants (BIASNEG, SIGNNEG, X2NEG, ABSNEG) are a modifier plus negate.  The value is
    the suffix as written (``r0_bias``); ``COMPLEMENT`` is written ``1 - r0`` instead.
    ``_db`` and ``_da`` are ps_1_4's other spellings of ``_dz`` and ``_dw`` (MODIFIER_ALIASES).
    Source: D3DSHADER_PARAM_SRCMOD_TYPE (d3d9types.h) and "Source Register Modifiers
    (ps_1_x)" on learn.microsoft.com.
    """

    NONE = ""
    BIAS = "bias"  # x - 0.5
    SIGNED_SCALE = "bx2"  # 2 * (x - 0.5)
    COMPLEMENT = "comp"  # 1 - x
    X2 = "x2"  # 2 * x (ps_1_4)
    DZ = "dz"  # divide xy by z (ps_1_4 texld/texcrd)
    DW = "dw"  # divide xy by w (ps_1_4 texld/texcrd)
    ABS = "abs"  # |x| (vs_3_0, ps_3_0)

    def token(self, negate: bool = False) -> int:
        """The D3DSPSM_* number of this modifier with ``negate`` (D3DSPSM_NOT = 13 is ``!``
        on a b#/p0 operand, which the caller knows from the register)."""
        key = (self, negate)
        if key not in _SRCMOD_TOKENS:
            raise ValueError(f"'{self.value or 'none'}' cannot be negated")
        return _SRCMOD_TOKENS[key]


MODIFIER_ALIASES = {"db": SourceModifier.DZ, "da": SourceModifier.DW}

_M = SourceModifier
_SRCMOD_TOKENS = {
    (_M.NONE, False): 0, (_M.NONE, True): 1, (_M.BIAS, False): 2, (_M.BIAS, True): 3,
    (_M.SIGNED_SCALE, False): 4, (_M.SIGNED_SCALE, True): 5, (_M.COMPLEMENT, False): 6,
    (_M.X2, False): 7, (_M.X2, True): 8, (_M.DZ, False): 9, (_M.DW, False): 10,
    (_M.ABS, False): 11, (_M.ABS, True): 12,
}
SRCMOD_NOT = 13  # D3DSPSM_NOT: '!b0', '!p0'


# Instruction.shift → its suffix (ps_1_x result shifts, "Instruction Modifiers (ps_1_x)")
SHIFT_SUFFIXES = {1: "x2", 2: "x4", 3: "x8", -1: "d2", -2: "d4", -3: "d8"}


class Comparison(StrEnum):
    """The ``_comp`` of if_comp, break_comp and setp_comp; ``token`` is D3DSHADER_COMPARISON
    (the instruction token's bits 16-18): gt 1, eq 2, ge 3, lt 4, ne 5, le 6."""

    GT = "gt"
    EQ = "eq"
    GE = "ge"
    LT = "lt"
    NE = "ne"
    LE = "le"

    @property
    def token(self) -> int:
        return ("gt", "eq", "ge", "lt", "ne", "le").index(self.value) + 1


@dataclass(frozen=True)
class Src:
    register: Register
    swizzle: Swizzle = IDENTITY
    negate: bool = False  # '-r0', or '!b0' / '!p0' on a boolean or predicate operand
    relative: RelativeAddress | None = None
    span: Span | None = field(default=None, compare=False, repr=False)
    modifier: SourceModifier = SourceModifier.NONE  # last, so positional SM2 code is unchanged


@dataclass(frozen=True)
class Predicate:
    """``(p0)``, ``(!p0)``, ``(p0.x)``: the instruction writes only where p0's (swizzled)
    component is true (false with ``negate``)."""

    register: Register
    swizzle: Swizzle = IDENTITY
    negate: bool = False
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Dst:
    register: Register
    mask: WriteMask = FULL_MASK
    span: Span | None = field(default=None, compare=False, repr=False)
    relative: RelativeAddress | None = None  # vs_3_0 'o[a0.x + 2]' (after span: SM2 code unchanged)


@dataclass(frozen=True)
class Instruction:
    opcode: Opcode
    dst: Dst | None = None
    srcs: tuple[Src, ...] = ()
    saturate: bool = False
    partial: bool = False  # _pp
    centroid: bool = False
    span: Span | None = field(default=None, compare=False, repr=False)
    opcode_span: Span | None = field(default=None, compare=False, repr=False)
    # Shader models other than SM2 (defaults keep SM2 instructions as they were):
    shift: int = 0  # ps_1_x result shift: _x2 1, _x4 2, _x8 3, _d2 -1, _d4 -2, _d8 -3
    coissue: bool = False  # '+' prefix: paired with the previous instruction (ps_1_x)
    predicate: Predicate | None = None  # '(p0.x) add ...'
    comparison: Comparison | None = None  # if_gt, break_lt, setp_ge

    @property
    def info(self) -> InstructionInfo:
        return INSTRUCTIONS[self.opcode]

    @property
    def operands(self) -> tuple[Dst | Src, ...]:
        return ((self.dst,) if self.dst is not None else ()) + self.srcs


class SamplerType(StrEnum):
    TWO_D = "2d"
    CUBE = "cube"
    VOLUME = "volume"

    @property
    def coordinate_count(self) -> int:
        return 2 if self is SamplerType.TWO_D else 3


class Usage(StrEnum):
    """D3DDECLUSAGE names for vs input declarations."""

    POSITION = "position"
    BLENDWEIGHT = "blendweight"
    BLENDINDICES = "blendindices"
    NORMAL = "normal"
    PSIZE = "psize"
    TEXCOORD = "texcoord"
    TANGENT = "tangent"
    BINORMAL = "binormal"
    TESSFACTOR = "tessfactor"
    POSITIONT = "positiont"
    COLOR = "color"
    FOG = "fog"
    DEPTH = "depth"
    SAMPLE = "sample"


@dataclass(frozen=True)
class Declaration:
    """``dcl t0.xy``, ``dcl_2d s0``, ``dcl_texcoord1 v2``, ``dcl_pp t1``, ``dcl_centroid t0``."""

    dst: Dst
    usage: Usage | None = None
    usage_index: int = 0
    sampler_type: SamplerType | None = None
    partial: bool = False
    centroid: bool = False
    span: Span | None = field(default=None, compare=False, repr=False)

    @property
    def register(self) -> Register:
        return self.dst.register


class DefinitionKind(StrEnum):
    FLOAT = "def"
    INT = "defi"
    BOOL = "defb"


@dataclass(frozen=True, eq=False)
class Definition:
    """``def c#, f, f, f, f`` / ``defi i#, n, n, n, n`` / ``defb b#, true``.

    Float values are float32 (what the token stream holds); equality compares their bits so
    that a NaN definition equals itself and -0 differs from +0.
    """

    kind: DefinitionKind
    register: Register
    values: tuple[float, ...]  # int and bool values for defi / defb
    span: Span | None = field(default=None, compare=False, repr=False)

    def _key(self) -> tuple[DefinitionKind, Register, tuple[float, ...]]:
        if self.kind is DefinitionKind.FLOAT:
            return (self.kind, self.register, tuple(float32_bits(v) for v in self.values))
        return (self.kind, self.register, tuple(self.values))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Definition) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


Statement = Declaration | Definition | Instruction


@dataclass(frozen=True)
class Comment:
    """A comment of the source text, kept for ``fmt``: ``anchor`` is the index of the
    statement it precedes (or trails, if ``trailing``); -1 is the version line and
    ``len(statements)`` the end of the program."""

    text: str  # as written: "// ...", "; ..." or "/* ... */"
    anchor: int
    trailing: bool = False
    blank_line_before: bool = False  # a blank line separated it from what came before


@dataclass(frozen=True)
class Program:
    profile: Profile
    statements: tuple[Statement, ...] = ()
    span: Span | None = field(default=None, compare=False, repr=False)
    # Like spans, comments are not part of what a program is (parse(print(p)) == p).
    comments: tuple[Comment, ...] = field(default=(), compare=False, repr=False)

    @property
    def declarations(self) -> tuple[Declaration, ...]:
        return tuple(s for s in self.statements if isinstance(s, Declaration))

    @property
    def definitions(self) -> tuple[Definition, ...]:
        return tuple(s for s in self.statements if isinstance(s, Definition))

    @property
    def instructions(self) -> tuple[Instruction, ...]:
        return tuple(s for s in self.statements if isinstance(s, Instruction))


def float32_bits(value: float) -> int:
    bits: int = struct.unpack("<I", struct.pack("<f", value))[0]
    return bits


def float32_from_bits(bits: int) -> float:
    value: float = struct.unpack("<f", struct.pack("<I", bits & 0xFFFFFFFF))[0]
    return value


def to_float32(value: float) -> float:
    """Round a Python float to the nearest float32 (overflow gives ±inf, NaN stays NaN)."""
    if math.isnan(value) or math.isinf(value):
        return value
    try:
        rounded: float = struct.unpack("<f", struct.pack("<f", value))[0]
        return rounded
    except OverflowError:
        # struct refuses values beyond FLT_MAX; IEEE round-to-nearest overflows to inf
        # past FLT_MAX + half an ulp.
        limit = 3.4028235677973366e38  # FLT_MAX + ulp/2 rounds to inf
        return math.copysign(math.inf if abs(value) >= limit else 3.4028234663852886e38, value)


def format_float32(value: float) -> str:
    """Shortest decimal text that reads back as the same float32 (``nan``, ``inf``, ``-inf``)."""
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value == 0:
        return "-0" if math.copysign(1.0, value) < 0 else "0"
    bits = float32_bits(value)
    if float32_from_bits(bits) == value:
        return _shortest_float32_text(bits)
    return _shortest_text(value, bits)  # a double that is no float32: its own digits


@lru_cache(maxsize=4096)  # a program's constants recur (every read of a def'd c#)
def _shortest_float32_text(bits: int) -> str:
    return _shortest_text(float32_from_bits(bits), bits)


def _shortest_text(value: float, bits: int) -> str:
    for digits in range(1, 10):
        text = f"{value:.{digits}g}"
        if float32_bits(to_float32(float(text))) == bits:
            break
    if "e" in text:
        mant, exp = text.split("e")
        text = f"{mant}e{int(exp)}"
    return text

"""IR nodes: frozen dataclasses, spans kept out of equality.

Every node is immutable; passes build new nodes with ``dataclasses.replace``.  Register
swizzles are stored expanded to four components (``.xy`` is ``(0, 1, 1, 1)``), which is what
the hardware reads, so two spellings of the same swizzle compare equal.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from enum import StrEnum

from ..diagnostics import Span
from .opcodes import INSTRUCTIONS, Opcode

COMPONENTS = "xyzw"
COLOR_COMPONENTS = "rgba"


class Profile(StrEnum):
    VS_2_0 = "vs_2_0"
    PS_2_0 = "ps_2_0"

    @property
    def is_pixel(self) -> bool:
        return self is Profile.PS_2_0

    @property
    def is_vertex(self) -> bool:
        return self is Profile.VS_2_0


class RegisterFile(StrEnum):
    """Register types of SM2; the value is the canonical prefix the printer writes."""

    TEMP = "r"
    INPUT = "v"
    CONST = "c"
    TEXCOORD = "t"
    SAMPLER = "s"
    CONST_INT = "i"
    CONST_BOOL = "b"
    ADDR = "a"
    LOOP = "aL"
    LABEL = "l"
    POSITION_OUT = "oPos"
    FOG_OUT = "oFog"
    POINT_SIZE_OUT = "oPts"
    COLOR_OUT = "oD"  # vs colour outputs oD0/oD1
    TEXCOORD_OUT = "oT"
    RENDER_TARGET = "oC"  # ps colour outputs oC0..oC3
    DEPTH_OUT = "oDepth"

    @property
    def numbered(self) -> bool:
        """Whether the canonical spelling carries an index (``r0``) or not (``oPos``, ``aL``)."""
        return self not in _UNNUMBERED

    @property
    def is_output(self) -> bool:
        return self in _OUTPUTS


_UNNUMBERED = frozenset(
    {RegisterFile.LOOP, RegisterFile.POSITION_OUT, RegisterFile.FOG_OUT,
     RegisterFile.POINT_SIZE_OUT, RegisterFile.DEPTH_OUT}
)
_OUTPUTS = frozenset(
    {RegisterFile.POSITION_OUT, RegisterFile.FOG_OUT, RegisterFile.POINT_SIZE_OUT,
     RegisterFile.COLOR_OUT, RegisterFile.TEXCOORD_OUT, RegisterFile.RENDER_TARGET,
     RegisterFile.DEPTH_OUT}
)


@dataclass(frozen=True, order=True)
class Register:
    file: RegisterFile
    index: int = 0

    def __str__(self) -> str:
        if self.file is RegisterFile.ADDR:
            return f"a{self.index}"
        if self.file.numbered:
            return f"{self.file.value}{self.index}"
        return self.file.value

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
        if self.is_identity:
            return ""
        comps = list(self.components)
        while len(comps) > 1 and comps[-1] == comps[-2]:
            comps.pop()
        return "".join(COMPONENTS[c] for c in comps)

    def __str__(self) -> str:
        t = self.text()
        return f".{t}" if t else ""


IDENTITY = Swizzle()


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
    def of(cls, components) -> WriteMask:
        return cls(sum(1 << c for c in set(components)))

    @property
    def components(self) -> tuple[int, ...]:
        return tuple(i for i in range(4) if self.bits >> i & 1)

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
        return "" if self.is_full else "".join(COMPONENTS[i] for i in self.components)

    def __str__(self) -> str:
        t = self.text()
        return f".{t}" if t else ""


FULL_MASK = WriteMask()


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


@dataclass(frozen=True)
class Src:
    register: Register
    swizzle: Swizzle = IDENTITY
    negate: bool = False  # '-r0', or '!b0' on a boolean operand
    relative: RelativeAddress | None = None
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Dst:
    register: Register
    mask: WriteMask = FULL_MASK
    span: Span | None = field(default=None, compare=False, repr=False)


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

    @property
    def info(self):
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
    for digits in range(1, 10):
        text = f"{value:.{digits}g}"
        if float32_bits(to_float32(float(text))) == bits:
            break
    if "e" in text:
        mant, exp = text.split("e")
        text = f"{mant}e{int(exp)}"
    return text

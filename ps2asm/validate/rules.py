"""Rule names of the validator, the rules ``lenient=True`` relaxes, and the reporter.

Every diagnostic the validator raises names one of ``RULES``; the CLI and the docs print
this table.  ``LENIENT_RULES`` lists the rules where Wine's assembler (and shipped drivers)
accept more than Microsoft's documentation allows; under ``lenient=True`` their violations
become warnings in ``ProgramInfo.warnings`` instead of errors.
"""
from __future__ import annotations

from ..diagnostics import Diagnostic, Severity, Span
from ..ir import Statement, format_statement

RULES: dict[str, str] = {
    # statements and declarations
    "statement-order": "every dcl/def comes before the first executable instruction",
    "declaration": "dcl form allowed for this register and profile (usage, sampler type, mask)",
    "duplicate-declaration": "a register is declared once",
    "sampler-dimension": "a sampler is declared with dcl_2d, dcl_cube or dcl_volume",
    "definition-register": "def writes c#, defi writes i#, defb writes b#",
    "definition-values": "def takes 4 floats, defi 4 integers, defb one boolean",
    "definition-profile": "defi is a vs_2_0 statement",
    "definition-range": "defi: count (x) and start (y) 0..255, step (z) -128..127",
    "ps-defb": "defb is a vs_2_0 statement (the native assembler accepts it in ps_2_0)",
    # instructions and operands
    "instruction-profile": "the instruction exists in this profile",
    "operand-count": "the instruction has the operands its table row lists",
    "register-type": "the register type is allowed in this operand slot and profile",
    "register-index": "the register index is within the profile's register count",
    "label-range": "labels are l0-l15 in vs_2_0 (the native assembler takes up to l2047)",
    "undeclared-register": "v#, t# (ps) and s# are declared before use",
    "input-component": "only declared components of an input register are read",
    "texture-coordinate-count": "a t# coordinate declares every component the sampler needs",
    "destination-temp": "texld*, sincos, crs, nrm and pow write an r# register",
    "destination-aliases-source": "the destination is not the source register the table names",
    "write-mask": "the write mask is non-empty and one the instruction allows",
    "scalar-mask": "vs scalar ops (rcp, rsq, exp, log, expp, logp, pow) write one component",
    "ps-swizzle": "ps_2_0 swizzles: identity, replicate, .yzxw, .zxyw, .wzyx",
    "replicate-swizzle": "scalar sources carry a replicate swizzle (.x/.y/.z/.w)",
    "no-swizzle": "crs sources, texld operands, the matrix operand and flow operands "
                  "take no swizzle",
    "source-modifier": "negate only on value sources; '!' only on a b# operand",
    "saturate": "_sat needs a destination and is not allowed on frc, sincos, mova or tex*",
    "vs-saturate": "_sat is a vs_3_0 modifier (Wine's assembler accepts it in vs_2_0)",
    "output-saturate": "no _sat on ps_2_0 outputs oC#/oDepth",
    "partial-precision": "_pp is a ps_2_0 modifier",
    "centroid": "_centroid only on ps dcl t# and texture lookups",
    "read-port": "at most 3 different r# and 1 of each other register type per instruction",
    "constant-read-port": "at most one different c# per instruction",
    "relative-addressing": "relative addressing only on c# value sources in vs_2_0, by a0 or aL",
    "address-swizzle": "the a0 index carries one component (c0[a0.x])",
    "address-write": "a0 is written by mova only (mov to a0 is vs_1_1 style)",
    "sincos-constants": "sincos src1 and src2 are two different c#",
    "sgn-scratch": "sgn's two scratch operands are two different temporaries",
    # data flow
    "uninitialized-temp": "every temp component is written before it is read",
    "uninitialized-address": "the a0 component used as an index was written by mova",
    "loop-counter-scope": "aL is read only inside loop...endloop",
    # outputs
    "missing-output": "ps writes oC0; vs writes all four components of oPos",
    "render-target-write": "oC# written once, by mov, full mask, plain source",
    "render-target-order": "writing oCn needs oC0..oCn-1 written",
    "depth-write": "oDepth written once, by mov, no mask, replicate source, no modifier",
    "texcoord-output-mask": "the combined oT# mask is .x, .xy, .xyz or .xyzw",
    "texcoord-output-order": "writing oTn needs oT0..oTn-1 written",
    "scalar-output-mask": "oFog/oPts take no mask or .x",
    # counts
    "slot-limit": "ps: 64 arithmetic + 32 texture slots; vs: 256 slots (macros cost their slots)",
    "dependent-read": "ps texture reads depend at most to the 3rd order",
    # flow control (vs)
    "flow-balance": "if/else/endif, rep/endrep, loop/endloop are balanced and closed before ret",
    "flow-straddle": "blocks nest properly (no if straddling a loop)",
    "loop-nesting": "rep/loop do not nest in vs_2_0",
    "call-nesting": "a subroutine calls no other subroutine in vs_2_0",
    "flow-count": "at most 16 static flow instructions (if, else, rep, loop, call, callnz)",
    "label-duplicate": "each label is defined once",
    "label-placement": "label directly follows a ret",
    "label-undefined": "a called label is defined",
    "call-forward": "calls go forward (the label comes after the call)",
    "unreachable-code": "nothing but a label follows a routine's ret",
    # shader model 1 (validate/sm1.py)
    "constant-range": "ps_1_x def values lie in [-1, 1]",
    "result-shift": "_x2/_x4/_d2 in ps_1_x, _x8/_d4/_d8 in ps_1_4 only; none in vertex shaders",
    "coissue": "'+' pairs an .rgb and an .a arithmetic instruction (not dp4), in ps_1_x only",
    "texture-register": "ps_1_1-1_3: t# written once by a texture instruction, read after, "
                        "from earlier stages only",
    "texture-order": "ps_1_x texture instructions come before the arithmetic ones (per phase)",
    "phase": "ps_1_4: one phase; bem in phase 1, texdepth in phase 2",
    "cnd-condition": "ps_1_1-1_3 cnd takes r0.a as its condition",
    # vs_2_x, ps_2_x, vs_3_0, ps_3_0 (validate/sm3.py)
    "caps": "2_x: the instruction or feature is within the caps checked against (--caps)",
    "predication": "an instruction is predicated on p0 where the profile has predication; "
                   "flow instructions are not predicated",
    "flow-depth": "if / if_comp / if p0 blocks nest no deeper than the profile allows",
}

# Rules where Wine's assembler accepts more than the documentation (see RULES for each).
LENIENT_RULES: tuple[str, ...] = (
    "constant-read-port",   # Wine does not count read ports; fxc never emits two c#
    "vs-saturate",          # _sat in vs_2_0
    "scalar-mask",          # multi-component masks on vs rcp/rsq/exp/log/...
    "address-swizzle",      # c0[a0] / c0[a0.xyww]: the full swizzle is encoded
    "address-write",        # mov a0, ... in vs_2_0 (DXVK rounds like mova)
    "render-target-write",  # oC# by other instructions, partial masks, more than once
    "depth-write",          # oDepth by other instructions or with a mask
    "output-saturate",      # _sat on oC#/oDepth
    "label-range",          # l16..l2047
    "ps-defb",              # defb in ps_2_0
    "result-shift",         # _x8/_d4/_d8 in ps_1_1-1_3
    "constant-range",       # ps_1_x def beyond [-1, 1]: the runtime clamps (Wine's visual
                            # constant_clamp_ps_test creates such a shader)
)
assert set(LENIENT_RULES) <= set(RULES)


class Reporter:
    """Collects every diagnostic of one validation run, in source order, without repeats."""

    def __init__(self, lenient: bool) -> None:
        self.lenient = lenient
        self._diags: list[tuple[int, int, Diagnostic]] = []
        self._seen: set = set()

    def report(self, rule: str, message: str, span: Span | None,
               statement: Statement | None = None,
               position: int = 0) -> None:
        assert rule in RULES, rule
        if span is None and statement is not None:
            # programs built in code have no spans: name the statement instead
            message = f"{message} (in `{format_statement(statement)}`)"
        key = (rule, message, None if span is None else (span.start, span.end), position)
        if key in self._seen:
            return
        self._seen.add(key)
        severity = Severity.WARNING if self.lenient and rule in LENIENT_RULES else Severity.ERROR
        order = span.start if span is not None else -1
        self._diags.append((order, position, Diagnostic(message, span, rule, severity)))

    def _sorted(self, severity: Severity) -> list[Diagnostic]:
        items = [(o, p, i, d) for i, (o, p, d) in enumerate(self._diags)
                 if d.severity is severity]
        items.sort(key=lambda t: (t[0] if t[0] >= 0 else 0, t[1], t[2]))
        return [d for *_, d in items]

    @property
    def errors(self) -> list[Diagnostic]:
        return self._sorted(Severity.ERROR)

    @property
    def warnings(self) -> list[Diagnostic]:
        return self._sorted(Severity.WARNING)

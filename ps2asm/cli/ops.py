"""``ps2asm ops``: the instruction reference, generated from the instruction table.

``docs/instructions.md`` is this command's ``--markdown`` output (a test keeps it current).
"""
from __future__ import annotations

import argparse
import sys

from ..ir import INSTRUCTIONS, InstructionInfo, Lookup
from ..ir.opcodes import PS_PROFILES, VS_PROFILES

# The slot costs are grouped by stage: one cell per stage, the profiles' costs joined by '/'.
STAGE_COLUMNS = {"vs": VS_PROFILES, "ps": PS_PROFILES}
COLUMNS = ("mnemonic", "kind", "token", *STAGE_COLUMNS, "operands", "reads", "result", "doc")
REGENERATE = "python -m ps2asm ops --markdown > docs/instructions.md"

_INTRO = """\
# Direct3D 9 shader instruction reference

Generated from the instruction table (`ps2asm/ir/opcodes.py`) by `ps2asm ops --markdown`;
do not edit by hand (regenerate: `{regenerate}`).

Columns: the D3DSIO token number (texldp/texldb: D3DSIO_TEX with control bits 1/2); the slot
cost in each profile, `-` where the profile lacks the instruction, grouped by stage: `vs` is
{vs}, `ps` is {ps}; the operands, destination first, by role (the form most profiles use;
notes give the others); what each source feeds (`mask`: the destination's masked
components, `scalar`: one replicated component, letters: those components, `coord`: the
sampler's coordinates); how the result fills the mask (`vector` per component, `replicate`
one value in every component, `special` per-instruction rules); the semantics, then notes
from the table's other columns.
"""


def configure_ops(p: argparse.ArgumentParser) -> None:
    p.description = ("Print every Direct3D 9 shader instruction from the instruction table: "
                     "kind, token number, slots per profile, operands, what each source reads, "
                     "result kind and semantics.")
    _arguments(p)
    p.set_defaults(func=ops_command)


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--markdown", action="store_true",
                   help="print the Markdown page docs/instructions.md holds")


def ops_command(args: argparse.Namespace) -> int:
    sys.stdout.write(reference(markdown=args.markdown))
    return 0


def reference(markdown: bool = False) -> str:
    rows = [_row(info) for info in INSTRUCTIONS.values()]
    if markdown:
        return _markdown(rows)
    return _text(rows)


def _row(info: InstructionInfo) -> tuple[str, ...]:
    operands = (["dst"] if info.has_dst else []) + [role.value for role in info.roles]
    reads = [spec or "-" for spec in info.reads]
    stages = ["/".join(str(n) if n is not None else "-" for n in map(info.slots, profiles))
              for profiles in STAGE_COLUMNS.values()]
    doc = "; ".join([info.doc or "-"] + _notes(info))
    return (info.mnemonic, info.kind.value, str(info.token), *stages,
            ", ".join(operands) or "-", ", ".join(reads) or "-", info.result.value, doc)


def _notes(info: InstructionInfo) -> list[str]:
    """The table's other columns, in words."""
    notes = []
    for profiles, roles, _ in info.forms:
        notes.append(f"{', '.join(profiles)}: operands " +
                     ", ".join((["dst"] if info.has_dst else []) + [r.value for r in roles]))
    if info.token_controls:
        notes.append(f"token controls {info.token_controls}")
    if info.slot_note:
        notes.append(f"slots: {info.slot_note}")
    if info.matrix_rows:
        notes.append(f"matrix: {info.matrix_rows} rows of {info.matrix_width}")
    if info.lookup is not Lookup.NONE:
        notes.append(f"lookup: {info.lookup.value}")
    if info.dst_masks is not None:
        notes.append("masks " + " ".join(info.dst_masks))
    if info.dst_temp_only:
        notes.append("dst r# only")
    if info.dst_not_src:
        notes.append("dst differs from " + ", ".join(f"src{i}" for i in info.dst_not_src))
    if info.no_swizzle:
        notes.append("no swizzle on " + ", ".join(f"src{i}" for i in info.no_swizzle))
    if info.clobbers_srcs:
        notes.append(", ".join(f"src{i}" for i in info.clobbers_srcs) + " undefined after")
    if info.undefined_dst:
        notes.append(f"d.{info.undefined_dst} outside the mask undefined after")
    if info.has_dst and not info.saturate_ok:
        notes.append("no saturate")
    if info.has_dst and not info.folds:
        notes.append("never folded")
    return notes


def _text(rows) -> str:
    widths = [max(len(r[i]) for r in [COLUMNS, *rows]) for i in range(len(COLUMNS) - 1)]
    lines = []
    for r in [COLUMNS, *rows]:
        cells = [cell.ljust(w) for cell, w in zip(r, widths)] + [r[-1]]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines) + "\n"


def _markdown(rows) -> str:
    def cells(r):
        return "| " + " | ".join(c.replace("|", "\\|") for c in r) + " |"
    intro = _INTRO.format(regenerate=REGENERATE, vs="/".join(VS_PROFILES),
                          ps="/".join(PS_PROFILES))
    lines = [intro, cells(COLUMNS),
             "|" + "---|" * len(COLUMNS)]
    lines += [cells(r) for r in rows]
    return "\n".join(lines) + "\n"

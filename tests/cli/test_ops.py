"""``ps2asm ops``: the instruction reference printed from the table, and the committed page."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from ps2asm.cli import main
from ps2asm.cli.ops import COLUMNS, REGENERATE, STAGE_COLUMNS, reference
from ps2asm.ir import INSTRUCTIONS

MNEMONICS = sorted(info.mnemonic for info in INSTRUCTIONS.values())  # if_comp for ifc

PAGE = Path(__file__).resolve().parents[2] / "docs" / "instructions.md"


def _run(argv, capsys) -> str:
    assert main(argv) == 0  # through the real command table
    return capsys.readouterr().out


def _markdown_rows(text: str) -> dict[str, list[str]]:
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("| mnemonic"):
            cells = [c.strip().replace("\\|", "|")
                     for c in re.split(r"(?<!\\)\|", line.strip("|"))]
            rows[cells[0]] = cells
    return rows


def test_the_committed_page_is_current():
    assert PAGE.read_text(encoding="utf-8") == reference(markdown=True), \
        f"docs/instructions.md is out of date; regenerate it with: {REGENERATE}"


def test_text_lists_every_instruction_once(capsys):
    out = _run(["ops"], capsys)
    lines = out.splitlines()
    assert lines[0].split() == list(COLUMNS)
    firsts = [ln.split()[0] for ln in lines[1:]]
    assert sorted(firsts) == MNEMONICS


def test_markdown_rows_have_every_column(capsys):
    rows = _markdown_rows(_run(["ops", "--markdown"], capsys))
    assert sorted(rows) == MNEMONICS
    assert all(len(cells) == len(COLUMNS) for cells in rows.values())
    assert rows["abs"][-1] == "d = |s|"  # the escaped bar reads back


def _slots(cells, profile):
    stage = profile[:2]
    costs = cells[COLUMNS.index(stage)].split("/")
    return costs[STAGE_COLUMNS[stage].index(profile)]


# slot costs and availability from the D3D9 instruction tables ("Instructions - vs_2_0",
# "ps_2_0 Instructions", "Instructions - vs_1_1", "ps_1_x Instructions", "ps_3_0 Instructions")
@pytest.mark.parametrize("mnemonic, vs, ps", [
    ("sincos", "8", "8"), ("m4x4", "4", "4"), ("m3x2", "2", "2"), ("dp2add", "-", "2"),
    ("cmp", "-", "1"), ("texld", "-", "1"), ("sgn", "3", "-"), ("lit", "3", "-"),
    ("pow", "3", "3"), ("label", "0", "-"), ("loop", "3", "-"),
])
def test_slot_columns(mnemonic, vs, ps, capsys):
    cells = _markdown_rows(_run(["ops", "--markdown"], capsys))[mnemonic]
    assert (_slots(cells, "vs_2_0"), _slots(cells, "ps_2_0")) == (vs, ps)


@pytest.mark.parametrize("mnemonic, profile, slots", [
    ("exp", "vs_1_1", "10"), ("frc", "vs_1_1", "3"), ("cmp", "ps_1_2", "2"),
    ("cmp", "ps_1_1", "-"), ("bem", "ps_1_4", "2"), ("texm3x2depth", "ps_1_3", "1"),
    ("texkill", "ps_3_0", "2"), ("texldb", "ps_3_0", "6"), ("if_comp", "vs_2_x", "3"),
    ("texldl", "vs_3_0", "2"), ("phase", "ps_1_4", "0"), ("loop", "ps_2_x", "-"),
])
def test_other_models_slot_columns(mnemonic, profile, slots, capsys):
    cells = _markdown_rows(_run(["ops", "--markdown"], capsys))[mnemonic]
    assert _slots(cells, profile) == slots


def test_token_column(capsys):
    rows = _markdown_rows(_run(["ops", "--markdown"], capsys))
    at = COLUMNS.index("token")
    # D3DSIO_TEX 66 for tex and texld; D3DSIO_BEM 89; D3DSIO_BREAKP 96; D3DSIO_PHASE 0xFFFD
    assert [rows[m][at] for m in ("tex", "texld", "texldp", "bem", "breakp", "phase")] == \
        ["66", "66", "66", "89", "96", str(0xFFFD)]
    assert "token controls 1" in rows["texldp"][-1]
    assert "vs_3_0, ps_3_0: operands dst, scalar" in rows["sincos"][-1]


def test_notes_come_from_the_table_columns(capsys):
    rows = _markdown_rows(_run(["ops", "--markdown"], capsys))
    assert "matrix: 3 rows of 4" in rows["m4x3"][-1]
    assert "lookup: projected" in rows["texldp"][-1]
    assert "src1, src2 undefined after" in rows["sgn"][-1]
    assert "127.9961" in rows["lit"][-1]


def test_unknown_option_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        _run(["ops", "--html"], capsys)
    assert exc.value.code == 2

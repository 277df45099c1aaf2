"""vs_2_0 static flow control and relative addressing."""
from __future__ import annotations

import numpy as np
import pytest

import ps2asm
from ps2asm.diagnostics import ShaderError
from ps2asm.interp.flow import MAX_EXECUTED, schedule


def vs(body, constants=None, inputs=None):
    lines = body.splitlines(keepends=True)
    defs = "".join(ln for ln in lines if ln.startswith("def"))
    code = "".join(ln for ln in lines if not ln.startswith("def"))
    text = "vs_2_0\ndcl_position v0\n" + defs + "mov oPos, v0\n" + code
    res = ps2asm.parse(text).run(inputs=inputs or {"v0": np.zeros((3, 4))}, constants=constants)
    return res["oD0"]


@pytest.mark.parametrize("count", [0, 1, 5, 255])
def test_rep_runs_its_body_count_times(count):
    out = vs("def c1, 1, 0, 0, 0\nmov r0, c0\nrep i0\nadd r0, r0, c1\nendrep\nmov oD0, r0\n",
             {"i0": (count, 0, 0, 0)})
    assert (out[:, 0] == count).all()


@pytest.mark.parametrize("count,start,step", [(3, 0, 1), (2, 10, -3), (4, 1, 2), (0, 5, 1)])
def test_loop_sets_al_from_start_and_step(count, start, step):
    consts = {f"c{k}": (k, 1, 0, 0) for k in range(1, 20)}
    consts.update({"i0": (count, start, step, 0)})
    out = vs("mov r0, c0\nloop aL, i0\nadd r0, r0, c[aL + 1]\nendloop\nmov oD0, r0\n", consts)
    want = sum(start + k * step + 1 for k in range(count))
    assert (out[:, 0] == want).all() and (out[:, 1] == count).all()


def test_nested_if_else():
    body = ("def c1, 1, 0, 0, 0\ndef c2, 0, 1, 0, 0\ndef c3, 0, 0, 1, 0\nmov r0, c0\n"
            "if b0\nif !b1\nadd r0, r0, c1\nelse\nadd r0, r0, c2\nendif\nelse\nadd r0, r0, c3\n"
            "endif\nmov oD0, r0\n")
    for b0, b1, want in [(True, False, 0), (True, True, 1), (False, True, 2), (False, False, 2)]:
        out = vs(body, {"b0": b0, "b1": b1})
        assert out[0].tolist().index(1.0) == want


def test_call_callnz_ret():
    body = ("def c1, 1, 0, 0, 0\ndef c2, 0, 1, 0, 0\nmov r0, c0\ncall l0\ncallnz l1, b0\n"
            "callnz l1, !b0\ncall l0\nmov oD0, r0\nret\n"
            "label l0\nadd r0, r0, c1\nret\nlabel l1\nadd r0, r0, c2\nret\n")
    out = vs(body, {"b0": True})
    assert out[0, :2].tolist() == [2, 1]  # l0 twice, l1 once (callnz !b0 skipped)


def test_relative_addressing_per_lane_and_out_of_range_reads_zero():
    consts = {f"c{k}": (k, 0, 0, 0) for k in range(10)}
    # lane value x -> mova a0.x = round(x); read c[a0.x + 2]
    x = np.array([[0, 0, 0, 1], [3.4, 0, 0, 1], [-1.5, 0, 0, 1], [-2.6, 0, 0, 1], [300, 0, 0, 1]])
    text = "vs_2_0\ndcl_position v0\nmova a0.x, v0.x\nmov oD0, c[a0.x + 2]\nmov oPos, v0\n"
    out = ps2asm.parse(text).run(inputs={"v0": x}, constants=consts)["oD0"]
    # round half away from zero: 0, 3, -2, -3, 300 -> c2, c5, c0, c-1 (out of range), c302
    assert out[:, 0].tolist() == [2, 5, 0, 0, 0]


def test_mova_rounds_half_away_from_zero():
    x = np.array([[0.5, -0.5, 1.5, -2.5]])
    text = ("vs_2_0\ndcl_position v0\nmova a0, v0\nmov r0.x, c[a0.x + 10]\nmov r0.y, c[a0.y + 10]\n"
            "mov r0.z, c[a0.z + 10]\nmov r0.w, c[a0.w + 10]\nmov oD0, r0\nmov oPos, v0\n")
    consts = {f"c{k}": (k - 10,) * 4 for k in range(0, 20)}
    out = ps2asm.parse(text).run(inputs={"v0": x}, constants=consts)["oD0"]
    assert out[0].tolist() == [1, -1, 2, -3]


# -- the executed-instruction cap counts every pass, whatever the body holds ---------------

CAP_BODIES = {
    "empty rep": "rep i0\nendrep\n",
    "false if": "rep i0\nif b0\nmov r0, v0\nendif\nendrep\n",
    "empty routine": "rep i0\ncall l1\nendrep\nmov oPos, v0\nret\nlabel l1\nret",
    "empty loop": "loop aL, i0\nendloop\n",
}


@pytest.mark.parametrize("name", sorted(CAP_BODIES))
def test_cap_counts_every_pass_of_an_empty_body(name):
    import time
    body = CAP_BODIES[name]
    text = "vs_2_0\ndcl_position v0\n" + (body if "ret" in body else body + "mov oPos, v0\n")
    instructions = ps2asm.parse(text).program.instructions
    start = time.perf_counter()
    with pytest.raises(ShaderError) as err:
        schedule(instructions, {0: (2_147_483_647, 0, 0, 0)}, {0: False})
    assert time.perf_counter() - start < 5
    diag = err.value.diagnostics[0]
    assert diag.rule == "executed-limit" and diag.span.line == 3   # the rep/loop line
    assert str(MAX_EXECUTED) in diag.message


def test_cap_counts_flow_instructions_and_passes():
    # rep with an empty body: rep + N endrep passes + mov  -> N + 2 counted
    text = "vs_2_0\ndcl_position v0\nrep i0\nendrep\nmov oPos, v0\n"
    instructions = ps2asm.parse(text).program.instructions
    assert len(schedule(instructions, {0: (MAX_EXECUTED - 2, 0, 0, 0)}, {})) == 1
    with pytest.raises(ShaderError):
        schedule(instructions, {0: (MAX_EXECUTED - 1, 0, 0, 0)}, {})


def test_calls_in_a_rep_over_the_cap_are_a_located_error():
    # 255 passes x 12 calls x 24 instructions = 73440 > 65535: a valid vs_2_0 program
    routine = "add r0, r0, c1\n" * 23
    text = ("vs_2_0\ndef c1, 1, 0, 0, 0\ndefi i0, 255, 0, 0, 0\ndcl_position v0\nmov r0, c0\n"
            "rep i0\n" + "call l1\n" * 12 + "endrep\nmov oPos, r0\nret\nlabel l1\n" + routine
            + "ret\n")
    with pytest.raises(ShaderError) as err:
        ps2asm.parse(text, "calls.vsh").run(inputs={"v0": np.zeros((2, 4))})
    assert err.value.diagnostics[0].span.line == 6

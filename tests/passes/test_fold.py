"""Pass 1: static flow, exact constant folding, identities that rest on range facts."""
from __future__ import annotations

import numpy as np
import pytest

from .helpers import assert_same, body, spec

UV = np.array([[0.1, 0.2, 0.3, 0.4], [0.9, 0.5, -0.0, 1.0], [np.inf, np.nan, 0.0, -2.0]],
              np.float32)
ATLAS = (np.arange(64).reshape(4, 4, 4) * 4).astype(np.uint8)


def test_exact_products_fold_into_a_def():
    text = ("ps_2_0\ndef c0, 1.5, 2, -3, 0.25\nmov r1, c1\nmul r0, c0, r1\nadd r0, r0, c2\n"
            "mov oC0, r0\n")
    consts = {"c1": (2, 0.5, 0.5, 4), "c2": (1, 1, 1, 1)}
    res = spec(text, constants=consts)
    (line,) = body(res)
    assert line.startswith("mov oC0, c")
    (d,) = [d for d in res.program.definitions if str(d.register) == line.split(", ")[1]]
    assert tuple(d.values) == (4.0, 2.0, -0.5, 2.0)  # 1.5*2+1, 2*0.5+1, -3*0.5+1, 0.25*4+1
    assert_same(text, res, {"oC0": [0, 1, 2, 3]}, constants=consts)


def test_values_that_fp16_would_round_are_not_folded():
    text = "ps_2_0\nmov r1, c1\nmul r0, c0, r1\nmov oC0, r0\n"
    consts = {"c0": (0.1, 1, 1, 1), "c1": (3, 1, 1, 1)}
    res = spec(text, constants=consts)
    # r1 = 3 is exact, but reading it from a def would make two c# in one instruction
    assert body(res) == ["mov r1, c1", "mul r0, c0, r1", "mov oC0, r0"]
    assert_same(text, res, {"oC0": [0, 1, 2, 3]}, constants=consts)


def test_zero_weight_drops_a_lookup_only_when_the_texture_is_known_finite():
    text = ("ps_2_0\ndcl t0\ndcl_2d s0\ndcl_2d s1\ntexld r0, t0, s0\ntexld r1, t0, s1\n"
            "mul r1, r1, c1.x\nmad r0, r0, c2.x, r1\nmov oC0, r0\n")
    consts = {"c1": (0, 0, 0, 0), "c2": (1, 0, 0, 0)}
    res = spec(text, constants=consts, textures={"s0": "rgba8", "s1": "rgba8"})
    assert body(res) == ["texld r0, t0, s0", "mov oC0, r0"]
    tex = {"s0": ATLAS, "s1": ATLAS}
    assert_same(text, res, {"oC0": [0, 1, 2, 3]}, constants=consts, inputs={"t0": UV},
                textures=tex)
    # float textures may hold inf: 0 * inf is NaN, so nothing may be dropped
    unknown = spec(text, constants=consts)
    assert sum(ln.startswith("texld") for ln in body(unknown)) == 2
    inf_tex = np.full((4, 4, 4), np.inf, np.float32)
    assert_same(text, unknown, {"oC0": [0, 1, 2, 3]}, constants=consts, inputs={"t0": UV},
                textures={"s0": ATLAS, "s1": inf_tex})


def test_lrp_with_weight_zero_becomes_a_move_of_its_last_source():
    text = ("ps_2_0\ndcl t0\ndcl_2d s0\ntexld r0, t0, s0\ntexld r1, r0, s0\n"
            "lrp r2, c0.x, r1, r0\nmov oC0, r2\n")
    res = spec(text, constants={"c0": (0, 0, 0, 0)}, textures={"s0": "unorm"})
    assert body(res) == ["texld r0, t0, s0", "mov r2, r0", "mov oC0, r2"]
    assert_same(text, res, {"oC0": [0, 1, 2, 3]}, constants={"c0": (0, 0, 0, 0)},
                inputs={"t0": UV}, textures={"s0": ATLAS})


def test_multiply_by_one_keeps_values_that_may_be_negative_zero_or_nan():
    text = "ps_2_0\ndcl t0\nmul r0, t0, c0.x\nmov oC0, r0\n"
    res = spec(text, constants={"c0": (1, 0, 0, 0)})
    assert body(res)[0] == "mul r0, t0, c0.x"  # t0 may be -0: legacy mul gives +0
    assert_same(text, res, {"oC0": [0, 1, 2, 3]}, constants={"c0": (1, 0, 0, 0)},
                inputs={"t0": UV})


def test_cmp_with_a_known_condition_selects_one_source():
    text = "ps_2_0\ndcl t0\ndcl v0\ncmp r0, c0, t0, v0\nmov oC0, r0\n"
    res = spec(text, constants={"c0": (-0.0, 1, 2, 0)})
    assert body(res) == ["mov r0, t0", "mov oC0, r0"]  # -0 >= 0 picks src1
    assert_same(text, res, {"oC0": [0, 1, 2, 3]}, constants={"c0": (-0.0, 1, 2, 0)},
                inputs={"t0": UV, "v0": np.abs(UV[::-1])})


VS_FLOW = """vs_2_0
dcl_position v0
if b0
  add r0, v0, c0
else
  mul r0, v0, c1
endif
rep i0
  add r0, r0, c2
endrep
mov oPos, r0
"""


@pytest.mark.parametrize("b0, count", [(True, 0), (False, 1), (True, 3)])
def test_static_flow_resolved_by_known_booleans_and_counts(b0, count):
    consts = {"b0": b0, "i0": (count, 0, 0, 0)}
    res = spec(VS_FLOW, constants=consts)
    lines = body(res)
    assert not any(ln.startswith("if") for ln in lines)
    assert (lines[0].startswith("add r0, v0") if b0 else lines[0].startswith("mul r0, v0"))
    assert any(ln.startswith("rep") for ln in lines) == (count > 1)
    assert sum(ln.startswith("add r0, r0") for ln in lines) == min(count, 1)
    full = dict(consts, c0=(1, 2, 3, 4), c1=(0.5, 0.5, 0.5, 0.5), c2=(0.1, 0.2, 0.3, 0.4))
    pos = np.array([[1, 2, 3, 1], [np.inf, -0.0, 0.5, 2]], np.float32)
    assert_same(VS_FLOW, res, {"oPos": [0, 1, 2, 3]}, constants=full, inputs={"v0": pos})


def test_relative_read_with_a_known_address_becomes_a_plain_register():
    text = "vs_2_0\ndcl_position v0\nmova a0.x, c0.x\nadd r0, v0, c1[a0.x]\nmov oPos, r0\n"
    res = spec(text, constants={"c0": (2, 0, 0, 0)})
    assert body(res) == ["add r0, v0, c3", "mov oPos, r0"]
    consts = {"c0": (2, 0, 0, 0), "c3": (1, 2, 3, 4), "c1": (9, 9, 9, 9)}
    assert_same(text, res, {"oPos": [0, 1, 2, 3]}, constants=consts,
                inputs={"v0": np.ones((2, 4), np.float32)})

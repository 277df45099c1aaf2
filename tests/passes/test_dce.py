"""Passes 2-5: dead code, write-mask narrowing, outputs a valid program must keep, cleanup."""
from __future__ import annotations

import numpy as np
import pytest

from ps2asm import UsageError

from .helpers import assert_same, body, spec

UV = np.array([[0.1, 0.2, 0.3, 0.4], [0.9, 0.5, -0.0, 1.0], [np.inf, np.nan, 0.0, -2.0]],
              np.float32)
ATLAS = (np.arange(64).reshape(4, 4, 4) * 4).astype(np.uint8)


def test_unconsumed_components_narrow_masks_and_kill_their_producers():
    text = ("ps_2_0\ndcl t0\ndcl t1\ndcl_2d s0\ntexld r0, t0, s0\nmul r1, r0, t1\n"
            "rcp r2.w, t1.w\nmul r1.w, r1.w, r2.w\nmov oC0, r1\n")
    res = spec(text, consume="oC0.rgb")
    # alpha need only be initialised (mov oC0 reads all of r1): the rcp chain is gone
    lines = body(res)
    assert lines[:2] == ["texld r0, t0, s0", "mul r1.xyz, r0, t1"]
    assert lines[2].startswith("mov r1.w, c") and lines[3] == "mov oC0, r1"
    assert_same(text, res, {"oC0": [0, 1, 2]}, inputs={"t0": UV, "t1": UV + 1},
                textures={"s0": ATLAS})


def test_texture_masks_and_macro_masks_stay_legal():
    text = ("vs_2_0\ndcl_position v0\nm4x4 r0, v0, c0\nmov oPos, r0\nmov oT0.xy, r0\n")
    res = spec(text, consume="oT0.x")
    lines = body(res)
    assert lines[0] == "m4x4 r0.xyz, v0, c0"  # the smallest mask the table allows
    assert lines[1].startswith("mov oPos, c")  # oPos must be written: any value will do
    assert lines[2] == "mov oT0.x, r0"
    res2 = spec("ps_2_0\ndcl t0\ndcl_2d s0\nmov r0, t0\ntexld r1, r0, s0\nmov oC0, r1\n",
                consume="oC0.r")
    assert body(res2)[1] == "texld r1, r0, s0"  # texld keeps .xyzw
    pos = np.array([[1, 2, 3, 1], [0.5, -1, 2, 1]], np.float32)
    consts = {f"c{i}": (i, 1, 0.5, -1) for i in range(5)}
    assert_same(text, res, {"oT0": [0]}, constants=consts, inputs={"v0": pos})
    assert body(res2)[0] == "mov r0.xy, t0"  # a 2D lookup reads only .xy


def test_required_outputs_are_kept_as_moves_of_zero_when_not_consumed():
    text = ("vs_2_0\ndcl_position v0\ndcl_texcoord0 v1\nm4x4 oPos, v0, c0\n"
            "mov oT0.xy, v1\n")
    res = spec(text, consume="oT0.xy")
    lines = body(res)
    assert lines[0] == "mov oPos, c4" or lines[0].startswith("mov oPos, c")
    assert "mov oT0.xy, v1" in lines and len(lines) == 2
    (zero,) = [d for d in res.program.definitions if str(d.register) == lines[0].split(", ")[1]]
    assert tuple(zero.values) == (0, 0, 0, 0)


def test_texkill_is_kept_and_dead_lookups_are_removed():
    text = ("ps_2_0\ndcl t0\ndcl_2d s0\ndcl_2d s1\ntexld r0, t0, s0\ntexld r1, t0, s1\n"
            "texkill t0\nmov oC0, r0\n")
    res = spec(text)
    assert body(res) == ["texld r0, t0, s0", "texkill t0", "mov oC0, r0"]
    decls = [str(d.register) for d in res.program.declarations]
    assert decls == ["t0", "s0"]  # the unused sampler is no longer declared


def test_unused_defs_go_and_known_constants_become_defs():
    text = "ps_2_0\ndef c5, 1, 2, 3, 4\ndcl t0\nmul r0, t0, c1\nmov oC0, r0\n"
    res = spec(text, constants={"c1": (0.5, 0.25, 2, 0.125)})
    defs = {str(d.register): tuple(d.values) for d in res.program.definitions}
    assert defs == {"c1": (0.5, 0.25, 2.0, 0.125)}  # c5 was never read
    # a value float32 cannot hold stays a run-time constant (a def would round it)
    res = spec(text, constants={"c1": (0.5, 0.25, 2, 0.1)})
    assert not res.program.definitions


def test_stats_table_counts_before_and_after():
    text = ("ps_2_0\ndcl t0\ndcl_2d s0\ntexld r0, t0, s0\ntexld r1, t0, s0\n"
            "mul r1, r1, c0.x\nadd r0, r0, r1\nmov oC0, r0\n")
    res = spec(text, constants={"c0": (0, 0, 0, 0)}, textures={"s0": "rgba8"})
    assert (res.before.texture_slots, res.after.texture_slots) == (2, 1)
    assert (res.before.arithmetic_slots, res.after.arithmetic_slots) == (3, 1)
    rows = {r[0]: r[1:] for r in res.rows()}
    assert rows["instructions"] == (5, 2)
    table = res.table()
    assert "texture slots" in table and "-1" in table


@pytest.mark.parametrize("kw, fragment", [
    ({"consume": "oC1"}, "does not write oC1"),
    ({"consume": "oQ0.x"}, "not an output"),
    ({"consume": "oC0.xq"}, "oC0.xq"),
    ({"constants": {"i0": (1, 0, 0, 0)}}, "not a constant register"),
    ({"constants": {"c40": 1}}, "out of range"),
    ({"constants": {"c0": (1, 2, 3, 4, 5)}}, "1 to 4"),
    ({"textures": {"s0": "bogus"}}, "unknown texture range"),
    ({"textures": {"s0": (1.0, 0.0)}}, "lo <= hi"),
    ({"profile_rules": "nosuch"}, "unknown profile"),
])
def test_bad_arguments_are_usage_errors(kw, fragment):
    with pytest.raises(UsageError, match=None) as err:
        spec("ps_2_0\ndcl t0\nmov oC0, t0\n", **kw)
    assert fragment in str(err.value)


def test_a_program_argument_that_is_not_a_program_is_a_usage_error():
    from ps2asm.passes import specialize
    with pytest.raises(UsageError):
        specialize("ps_2_0\nmov oC0, c0\n")

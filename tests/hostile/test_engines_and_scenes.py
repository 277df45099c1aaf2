"""Hostile inputs for the engines and the scene renderer: loop counts that would hang, inf/NaN
positions, out-of-range scene values, deep documents, huge indices, paths outside the scene."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from .conftest import assert_handled, run_cli

LIMIT = 60  # seconds; each case finishes in a few


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


# -- 1. loop counts --------------------------------------------------------------------------
HUGE_REP = "vs_2_0\ndefi i0, 2147483647, 0, 0, 0\ndcl_position v0\n{body}mov oPos, v0\n"
BODIES = {"empty": "rep i0\nendrep\n",
          "false-if": "defb b0, false\nrep i0\nif b0\nmov r0, v0\nendif\nendrep\n"}


@pytest.mark.parametrize("body", sorted(BODIES))
@pytest.mark.parametrize("command", [["run"], ["report", "accuracy", "--no-gl", "--repeat", "1"]])
def test_huge_defi_count_is_a_located_error(tmp_path, body, command):
    shader = _write(tmp_path / "loop.vsh", HUGE_REP.format(body=BODIES[body]))
    out = run_cli([*command, shader, *(["-o", tmp_path / "o.npz"] if command == ["run"] else [])],
                  timeout=LIMIT)
    assert_handled(out)
    assert out.returncode == 1
    assert "loop.vsh:2:1: error:" in out.stderr and "[definition-range]" in out.stderr
    assert not (tmp_path / "o.npz").exists()


def test_defi_step_out_of_range(tmp_path):
    shader = _write(tmp_path / "step.vsh", "vs_2_0\ndefi i0, 1, 0, 200, 0\ndcl_position v0\n"
                    "loop aL, i0\nendloop\nmov oPos, v0\n")
    out = run_cli(["run", shader, "-o", tmp_path / "o.npz"], timeout=LIMIT)
    assert out.returncode == 1 and "step (z)" in out.stderr and "step.vsh:2:1" in out.stderr


def test_calls_in_a_rep_past_the_executed_cap(tmp_path):
    routine = "add r0, r0, c1\n" * 23
    text = ("vs_2_0\ndef c1, 1, 0, 0, 0\ndcl_position v0\nmov r0, c0\n"
            "rep i0\n" + "call l1\n" * 12 + "endrep\nmov oPos, r0\nret\nlabel l1\n" + routine
            + "ret\n")
    shader = _write(tmp_path / "calls.vsh", text)
    out = run_cli(["run", shader, "-c", "i0=255", "-o", tmp_path / "o.npz"], timeout=LIMIT)
    assert_handled(out)
    assert out.returncode == 1
    assert "calls.vsh:5:1: error:" in out.stderr and "65535" in out.stderr
    assert not (tmp_path / "o.npz").exists()


# -- scenes ----------------------------------------------------------------------------------
SHADERS = Path(__file__).resolve().parents[2] / "shaders"

SCENE = """[scene]
profile = "ieee"
width = 16
height = 12
consume = ["oC0.rgb"]
[vertex]
shader = "{vsh}"
eye = "c4"
[pixel]
shader = "{psh}"
[pixel.constants]
c0 = [3, 0, 0, 0]
[pixel.textures.s0]
image = "builtin:atlas3x3"
[mesh]
{mesh}
[camera]
{camera}
{sweep}
"""


def scene_text(*, camera="distance = 5.0\nfov_y = 30", mesh='kind = "quad"', sweep="",
               vsh=None, psh=None):
    return SCENE.format(vsh=vsh or (SHADERS / "hologram.vsh").as_posix(),
                        psh=psh or (SHADERS / "hologram.psh").as_posix(),
                        mesh=mesh, camera=camera, sweep=sweep)


def render(tmp_path, text, name="s.scene.toml", cwd=None):
    scene = _write(tmp_path / name, text)
    return run_cli(["render", scene, "-o", tmp_path / "out", "--no-gl", "--quiet"],
                   timeout=LIMIT, cwd=cwd)


def line_of(text, needle):
    return next(i for i, ln in enumerate(text.splitlines(), 1) if needle in ln)


BAD_CAMERAS = {
    "fov 0": ("distance = 5.0\nfov_y = 0", "fov_y = 0", "fov_y"),
    "fov nan": ("distance = 5.0\nfov_y = nan", "fov_y = nan", "fov_y"),
    "fov inf": ("distance = 5.0\nfov_y = inf", "fov_y = inf", "fov_y"),
    "fov 180": ("distance = 5.0\nfov_y = 180", "fov_y = 180", "fov_y"),
    "fov 360": ("distance = 5.0\nfov_y = 360", "fov_y = 360", "fov_y"),
    "fov -30": ("distance = 5.0\nfov_y = -30", "fov_y = -30", "fov_y"),
    "distance 0": ("distance = 0.0", "distance = 0.0", "distance"),
    "distance nan": ("distance = nan", "distance = nan", "distance"),
    "eye at target": ("eye = [1, 2, 3]\ntarget = [1, 2, 3]", "eye = [1, 2, 3]", "eye"),
    "up along view": ("eye = [0, 0, 5]\nup = [0, 0, 1]", "up = [0, 0, 1]", "up"),
    "up zero": ("eye = [0, 0, 5]\nup = [0, 0, 0]", "up = [0, 0, 0]", "up"),
    "eye inf": ("eye = [0, inf, 5]", "eye = [0, inf, 5]", "eye"),
    "far inf": ("distance = 5.0\nfar = inf", "far = inf", "far"),
}


@pytest.mark.parametrize("case", sorted(BAD_CAMERAS))
def test_bad_camera_values_are_located_scene_errors(tmp_path, case):
    camera, needle, key = BAD_CAMERAS[case]
    text = scene_text(camera=camera)
    out = render(tmp_path, text)
    assert_handled(out)
    assert out.returncode == 1, out.stdout
    where = f"s.scene.toml:{line_of(text, needle)}:1: error: [camera] {key}:"
    assert where in out.stderr, out.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("sweep,needle,key", [
    ("[sweep]\nfrom = -inf\nto = 30\nsteps = 3", "from = -inf", "[sweep] from"),
    ("[sweep]\nfrom = -30\nto = nan\nsteps = 3", "to = nan", "[sweep] to"),
    # an orbit about x passes over the top: the view runs along up at +90 degrees
    ("[sweep]\naxis = \"x\"\nfrom = 0\nto = 90\nsteps = 3", "from = 0", "[sweep] from"),
])
def test_bad_sweeps_are_located_scene_errors(tmp_path, sweep, needle, key):
    text = scene_text(sweep=sweep)
    out = render(tmp_path, text)
    assert_handled(out)
    assert out.returncode == 1
    assert f"s.scene.toml:{line_of(text, needle)}:1: error: {key}:" in out.stderr, out.stderr


@pytest.mark.parametrize("size", ["[nan, 2.0]", "[2.0, inf]", "[0, 2]", "[-1, 2]"])
def test_bad_mesh_size_is_a_located_scene_error(tmp_path, size):
    text = scene_text(mesh=f'kind = "quad"\nsize = {size}')
    out = render(tmp_path, text)
    assert_handled(out)
    assert out.returncode == 1
    assert f"s.scene.toml:{line_of(text, 'size =')}:1: error: [mesh] size:" in out.stderr


def test_deep_toml_is_a_located_error(tmp_path):
    text = scene_text() + "deep = " + "[" * 5000 + "]" * 5000 + "\n"
    out = render(tmp_path, text)
    assert_handled(out)
    assert out.returncode == 1
    assert f"s.scene.toml:{line_of(text, 'deep =')}:" in out.stderr
    assert "nested more than" in out.stderr


def _mesh_scene(tmp_path, mesh_doc: str, **kw):
    _write(tmp_path / "m.json", mesh_doc)
    return scene_text(mesh='file = "m.json"', **kw)


def test_deep_json_mesh_is_a_located_error(tmp_path):
    doc = '{"vertices": {"v0": ' + "[" * 100000 + "]" * 100000 + '}, "triangles": []}'
    out = render(tmp_path, _mesh_scene(tmp_path, doc))
    assert_handled(out)
    assert out.returncode == 1
    assert "m.json:1:" in out.stderr and "nested more than" in out.stderr


@pytest.mark.parametrize("index", ["1000000000000000000000000000000", "-1", "4", "1.5", "true"])
def test_bad_mesh_index_is_an_error(tmp_path, index):
    doc = ('{"vertices": {"v0": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]]}, "triangles": [[0, 1, 2], '
           f'[2, 1, {index}]]' + "}")
    out = render(tmp_path, _mesh_scene(tmp_path, doc))
    assert_handled(out)
    assert out.returncode == 1
    assert "m.json" in out.stderr and "triangles[1]" in out.stderr, out.stderr


QUAD_V = "[[-1,1,0],[1,1,0],[-1,-1,0],[1,-1,0]]"
QUAD_T = "[[0,1,2],[2,1,3]]"


@pytest.mark.parametrize("bad", ["NaN", "1e39", "Infinity"])
def test_nan_and_huge_mesh_vertices_drop_their_triangles(tmp_path, bad):
    verts = QUAD_V.replace("[1,-1,0]", f"[1,-1,{bad}]")
    doc = ('{"vertices": {"v0": ' + verts + ', "v1": [[1,0,0],[1,0,0],[1,0,0],[1,0,0]], '
           '"v2": [[0,0],[1,0],[0,1],[1,1]]}, "triangles": ' + QUAD_T + "}")
    out = render(tmp_path, _mesh_scene(tmp_path, doc))
    assert_handled(out)
    assert out.returncode == 0, out.stderr
    # the second triangle holds vertex 3; one view
    assert "dropped triangles (inf/NaN positions, summed over the views): 1" in out.stdout
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["dropped_triangles"] == 1


def test_rcp_of_zero_in_a_valid_vertex_shader_drops_the_triangles(tmp_path):
    # oPos.w = 1 / z = 1 / 0 (inf, profile ieee) for every vertex of the card (z = 0): a valid
    # vs_2_0 program, every triangle dropped
    vsh = _write(tmp_path / "rcp0.vsh", "vs_2_0\ndcl_position v0\ndcl_texcoord v2\n"
                 "m4x4 r0, v0, c0\nrcp r0.w, v0.z\nmov oPos, r0\nmov oT0.xy, v2\n"
                 "mov oT1.x, v0.z\n")
    text = scene_text(vsh=vsh.as_posix(), sweep="[sweep]\nfrom = -30\nto = 30\nsteps = 3")
    text = text.replace('eye = "c4"\n', "")
    out = render(tmp_path, text)
    assert_handled(out)
    assert out.returncode == 0, out.stderr
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["dropped_triangles"] == 6


def test_scene_paths_resolve_against_the_scene_file_not_the_working_directory(tmp_path):
    (tmp_path / "assets").mkdir()
    for name in ("hologram.vsh", "hologram.psh"):
        (tmp_path / "assets" / name).write_bytes((SHADERS / name).read_bytes())
    doc = ('{"vertices": {"v0": ' + QUAD_V + ', "v1": [[1,0,0],[1,0,0],[1,0,0],[1,0,0]], '
           '"v2": [[0,0],[1,0],[0,1],[1,1]]}, "triangles": ' + QUAD_T + "}")
    _write(tmp_path / "assets" / "m.json", doc)
    text = scene_text(vsh="hologram.vsh", psh="hologram.psh", mesh='file = "m.json"')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = render(tmp_path / "assets", text, cwd=elsewhere)
    assert_handled(out)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "assets" / "out" / "interp_sheet.png").is_file()
    # and a name that only exists relative to the working directory is not found
    _write(elsewhere / "only_here.vsh", (SHADERS / "hologram.vsh").read_text())
    out = render(tmp_path / "assets", text.replace('"hologram.vsh"', '"only_here.vsh"'),
                 name="t.scene.toml", cwd=elsewhere)
    assert out.returncode == 1 and "no such shader file: only_here.vsh" in out.stderr

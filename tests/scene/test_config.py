"""Scene files: the shipped scene loads; malformed ones give located errors, never tracebacks."""
from pathlib import Path

import pytest

from ps2asm import ShaderError
from ps2asm.scene.config import load_scene, parse_scene

SHADERS = Path(__file__).resolve().parents[2] / "shaders"

GOOD = """
[scene]
width = 64
height = 48
consume = ["oC0.rgb"]
[vertex]
shader = "hologram.vsh"
eye = "c4"
[pixel]
shader = "hologram.psh"
[pixel.constants]
c0 = [3, 0, 0, 0]
[pixel.textures.s0]
image = "builtin:atlas3x3"
filter = "linear"
address = "clamp"
[sweep]
from = -30
to = 30
steps = 3
"""


def test_shipped_scene_loads():
    scene = load_scene(SHADERS / "hologram.scene.toml")
    assert scene.sweep.steps == 9 and len(scene.eyes()) == 9
    assert scene.pixel.textures["s0"].filter == "linear"
    assert scene.consume == ("oC0.rgb",)


def test_orbit_keeps_the_distance_and_spans_the_angles():
    import math
    scene = parse_scene(GOOD, str(SHADERS / "x.toml"), SHADERS)
    eyes = [e for _, e in scene.eyes()]
    for e in eyes:
        assert math.isclose(math.dist(e, (0, 0, 0)), 3.0)
    assert math.isclose(math.degrees(math.atan2(eyes[0][0], eyes[0][2])), -30)
    assert math.isclose(math.degrees(math.atan2(eyes[-1][0], eyes[-1][2])), 30)


def errors_of(text):
    with pytest.raises(ShaderError) as exc:
        parse_scene(text, str(SHADERS / "bad.scene.toml"), SHADERS)
    return exc.value.diagnostics


@pytest.mark.parametrize("change,key,line_has", [
    (('filter = "linear"', 'filter = "bilinear"'), "[pixel.textures.s0] filter", "filter"),
    (("width = 64", 'width = "wide"'), "[scene] width", "width"),
    (("steps = 3", "steps = 0"), "[sweep] steps", "steps"),
    (('shader = "hologram.psh"', 'shader = "missing.psh"'), "[pixel] shader", "missing.psh"),
    (("c0 = [3, 0, 0, 0]", "c0 = [3, 0, 0, 0, 5]"), "[pixel.constants] c0", "c0"),
    (("c0 = [3, 0, 0, 0]", "x7 = [1]"), "[pixel.constants] x7", "x7"),
    (('eye = "c4"', 'eye = "r4"'), "[vertex] eye", "eye"),
    (("[sweep]", "[sweep]\nspeed = 2"), "[sweep] speed", "speed"),
])
def test_bad_scene_is_located(change, key, line_has):
    text = GOOD.replace(*change)
    diags = errors_of(text)
    d = next(d for d in diags if d.message.startswith(key))
    assert d.span is not None, d.message
    assert line_has in d.span.source.line_text(d.span.line)
    assert "expected" in d.message or "no such" in d.message or "unknown" in d.message
    rendered = d.render()
    assert rendered.startswith(str(SHADERS / "bad.scene.toml") + f":{d.span.line}:")


def test_toml_syntax_error_is_located():
    diags = errors_of(GOOD.replace("height = 48", "height = = 48"))
    assert diags[0].rule == "scene-syntax" and diags[0].span.line == 4


def test_missing_shader_key_and_all_errors_reported():
    diags = errors_of(GOOD.replace('shader = "hologram.vsh"', "")
                      .replace("width = 64", "width = 0"))
    msgs = [d.message for d in diags]
    assert any("[vertex] shader: missing" in m for m in msgs)
    assert any("[scene] width" in m for m in msgs)


def test_cli_render_bad_scene_exits_1_without_traceback(tmp_path, capsys):
    from ps2asm.cli import main
    bad = tmp_path / "bad.scene.toml"
    bad.write_text(GOOD.replace('"hologram.vsh"', '"nope.vsh"'))
    assert main(["render", str(bad), "-o", str(tmp_path / "out"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "bad.scene.toml:" in err and "nope.vsh" in err
    assert not (tmp_path / "out").exists()

"""`ps2asm render` without a GL context renders the interpreter alone, and says why; any other
failure of the GL pipeline is a bug and surfaces as one (not as "GL unavailable")."""
from __future__ import annotations

import pytest
from test_pipeline import FLAT_PS, tiny_scene

from ps2asm.gl import GlUnavailable
from ps2asm.scene import render as render_module


def _pipeline_raising(exc):
    class Pipeline:
        def __init__(self, prepared, **options):
            raise exc
    return Pipeline


def test_no_gl_context_renders_the_interpreter_alone(tmp_path, monkeypatch):
    monkeypatch.setattr(render_module, "GlScenePipeline",
                        _pipeline_raising(GlUnavailable("no EGL display here (planted)")))
    out = tmp_path / "out"
    summary = render_module.render_scene(tiny_scene(tmp_path, FLAT_PS), out, progress=False)
    assert "no EGL display here (planted)" in summary["gl_unavailable"]
    assert summary["agreement"] is None and "gl_sheet" not in summary["files"]
    assert (out / "interp_sheet.png").is_file() and not (out / "gl_sheet.png").exists()
    assert "GL engine unavailable: GlUnavailable: " in (out / "summary.txt").read_text()


@pytest.mark.parametrize("bug", [ZeroDivisionError("planted"), KeyError("planted"),
                                 RuntimeError("planted")])
def test_a_bug_in_the_gl_pipeline_surfaces(tmp_path, monkeypatch, bug):
    monkeypatch.setattr(render_module, "GlScenePipeline", _pipeline_raising(bug))
    with pytest.raises(type(bug), match="planted"):
        render_module.render_scene(tiny_scene(tmp_path, FLAT_PS), tmp_path / "out",
                                   progress=False)

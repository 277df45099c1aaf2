"""Report figures go through ps2asm.files: the umask's mode for a new file, the old mode kept."""
from __future__ import annotations

import os
import stat

from ps2asm.analysis.plots import _pyplot, _save


def test_figure_modes(tmp_path):
    plt = _pyplot()
    fig = plt.figure(figsize=(1, 1))
    old = os.umask(0o022)
    try:
        fresh = _save(fig, tmp_path / "fresh.png")
        kept = tmp_path / "kept.png"
        kept.write_bytes(b"old")
        kept.chmod(0o664)
        _save(fig, kept)
    finally:
        os.umask(old)
        plt.close(fig)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o644
    assert stat.S_IMODE(kept.stat().st_mode) == 0o664
    assert kept.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []

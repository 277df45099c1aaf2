"""The README's Python examples run as written (the library API contract)."""
import re

import pytest


def python_blocks(root):
    text = (root / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_readme_has_the_api_examples(root):
    blocks = python_blocks(root)
    assert len(blocks) >= 2
    assert any('sh.run(inputs={"t0": uv, "t1": dp}' in b for b in blocks)


@pytest.mark.gl
def test_readme_examples_run(root, monkeypatch):
    monkeypatch.chdir(root)
    for block in python_blocks(root):
        scope: dict = {}
        exec(compile(block, "README.md", "exec"), scope)
        for name, fn in list(scope.items()):
            if name.startswith("test_") and callable(fn):
                fn()
    assert scope  # the last block ran

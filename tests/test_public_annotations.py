"""Every public function of the package carries type hints (issue 9: tooling people expect).

Public means: a module, class and function name without a leading underscore (``__init__`` of a
public class counts).  mypy checks that the hints are right; this test checks that they exist,
which mypy's non-strict modules do not require.
"""
from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "ps2asm"


def _unannotated(tree: ast.Module, rel: str) -> list[str]:
    missing: list[str] = []

    def visit(body: list[ast.stmt], prefix: str, in_class: bool) -> None:
        for node in body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                visit(node.body, f"{prefix}{node.name}.", True)
            elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if node.name.startswith("_") and node.name != "__init__":
                    continue
                a = node.args
                params = a.posonlyargs + a.args + a.kwonlyargs
                if in_class and params and params[0].arg in ("self", "cls"):
                    params = params[1:]
                bad = [p.arg for p in params if p.annotation is None]
                bad += [f"*{v.arg}" for v in (a.vararg, a.kwarg) if v and v.annotation is None]
                if node.returns is None and node.name != "__init__":
                    bad.append("return")
                if bad:
                    missing.append(f"{rel}:{node.lineno} {prefix}{node.name}: {', '.join(bad)}")

    visit(tree.body, "", False)
    return missing


def public_modules() -> list[Path]:
    return [f for f in sorted(PACKAGE.rglob("*.py"))
            if not any(part.startswith("_") and part != "__init__.py"
                       for part in f.relative_to(PACKAGE).parts)]


def test_the_checker_sees_a_missing_hint() -> None:
    tree = ast.parse("def f(x, y: int) -> int: ...\nclass C:\n    def m(self, z): ...\n"
                     "def _private(q): ...\n")
    assert _unannotated(tree, "m.py") == ["m.py:1 f: x", "m.py:3 C.m: z, return"]


def test_every_public_function_is_annotated() -> None:
    missing: list[str] = []
    for path in public_modules():
        missing += _unannotated(ast.parse(path.read_text()), str(path.relative_to(PACKAGE)))
    assert not missing, f"{len(missing)} public functions lack hints:\n" + "\n".join(missing)

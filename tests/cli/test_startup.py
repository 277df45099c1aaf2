"""What a command loads: only its own module, and no numpy for check, fmt and glsl; one version
string; the public names of ``ps2asm`` loaded on first use.

Each check runs in a fresh interpreter, since this test process has long imported everything.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib

import pytest

import ps2asm
from ps2asm.cli import COMMANDS, main


def fresh_python(root, code: str) -> list[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(root)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    run = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return run.stdout.split("\n")


LOADED = ("import sys\nprint(sorted(m for m in sys.modules if m.startswith('ps2asm.cli.')))\n"
          "print('numpy' in sys.modules)\n")


@pytest.mark.parametrize("argv", [["check", "shaders/hologram.psh"],
                                  ["check", "shaders/hologram.psh", "shaders/hologram.vsh"],
                                  ["fmt", "shaders/hologram.psh"],
                                  ["glsl", "shaders/hologram.psh"],
                                  ["glsl", "shaders/hologram.vsh", "--target", "glsl450",
                                   "--emulate", "fp24", "--profile", "r300"],
                                  ["glsl", "shaders/hologram.psh", "--interface"]],
                         ids=lambda argv: " ".join(argv))
def test_light_commands_load_their_module_and_no_numpy(root, argv):
    out = fresh_python(root, "import ps2asm.cli\n"
                             f"rc = ps2asm.cli.main({argv!r})\n"
                             "print('exit', rc)\n" + LOADED)
    assert "exit 0" in out
    module = "check" if argv[0] in ("check", "fmt") else argv[0]
    assert out[-3:-1] == [f"['ps2asm.cli.{module}']", "False"]


def test_a_broken_shader_is_reported_without_numpy_too(root, tmp_path):
    bad = tmp_path / "bad.psh"
    bad.write_text("ps_2_0\nmov oC0, r1\n")
    out = fresh_python(root, "import ps2asm.cli\n"
                             f"print('exit', ps2asm.cli.main(['check', {str(bad)!r}]))\n" + LOADED)
    assert "exit 1" in out and out[-2] == "False"


def test_top_level_help_imports_no_command_module(root):
    out = fresh_python(root, "import ps2asm.cli\ntry:\n    ps2asm.cli.main(['--help'])\n"
                             "except SystemExit as e:\n    print('exit', e.code)\n" + LOADED
                             + "print('ps2asm.shader' in sys.modules)\n")
    assert "exit 0" in out
    assert out[-4:-1] == ["[]", "False", "False"]


def test_top_level_help_lists_every_command_of_the_table(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    for command in COMMANDS:
        assert f"{command.name} {command.help}" in text


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.name)
def test_each_command_module_configures_its_parser(command, capsys):
    with pytest.raises(SystemExit) as stop:
        main([command.name, "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: ps2asm {command.name} ")
    assert f"{command.module}" in sys.modules


def test_unknown_and_missing_commands_are_usage_errors(capsys):
    for argv, message in ((["bogus"], "invalid choice: 'bogus'"), ([], "required")):
        with pytest.raises(SystemExit) as stop:
            main(argv)
        assert stop.value.code == 2
        assert message in capsys.readouterr().err


def test_the_version_is_written_once(root, capsys):
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"ps2asm {ps2asm.__version__}"
    project = tomllib.loads((root / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["hatch"]["version"]["path"] == "ps2asm/__init__.py"
    literal = re.compile(re.escape(ps2asm.__version__).join(["[\"']", "[\"']"]))
    holders = [p.relative_to(root).as_posix() for p in
               [root / "pyproject.toml", *sorted((root / "ps2asm").rglob("*.py"))]
               if literal.search(p.read_text(encoding="utf-8"))]
    assert holders == ["ps2asm/__init__.py"]


def test_the_build_backend_reads_that_version(root):
    metadata = pytest.importorskip("hatchling.metadata.core")
    from hatchling.plugin.manager import PluginManager
    assert metadata.ProjectMetadata(str(root), PluginManager()).version == ps2asm.__version__


def test_public_names_load_on_first_use(root):
    out = fresh_python(root, "\n".join([
        "import sys, ps2asm",
        "print('ps2asm.shader' in sys.modules, 'numpy' in sys.modules)",
        "sh = ps2asm.parse('ps_2_0\\ndef c0, 1, 0, 0, 1\\nmov oC0, c0\\n')",
        "print(type(sh) is ps2asm.Shader, ps2asm.load is sys.modules['ps2asm.shader'].load)",
        "print('numpy' in sys.modules)",
        "print(ps2asm.Texture.__module__, 'numpy' in sys.modules)",
        "print(sorted({'Shader', 'Texture', 'parse', 'load'} - set(dir(ps2asm))))",
        "try:\n    ps2asm.no_such_name\nexcept AttributeError as e:\n    print(e)",
    ]))
    assert out[:6] == ["False False", "True True", "False", "ps2asm.interp.textures True", "[]",
                       "module 'ps2asm' has no attribute 'no_such_name'"]


# Standard-library modules (and one of the package's) that a valid `check` has no use for:
# each costs start-up time and loads only on the path that needs it.
CHECK_SKIPS = ("subprocess", "zipfile", "difflib", "fractions", "decimal",
               "ps2asm.files.processes")


def test_check_skips_what_only_other_paths_need(root):
    out = fresh_python(root, "import sys, ps2asm.cli\n"
                             "rc = ps2asm.cli.main(['check', 'shaders/hologram.psh'])\n"
                             f"print(rc, [m for m in {CHECK_SKIPS!r} if m in sys.modules])\n")
    assert out[-2] == "0 []"


def test_the_lazily_loaded_names_still_load(root):
    out = fresh_python(root, "import sys, ps2asm.files as files\n"
                             "print('ps2asm.files.processes' in sys.modules,"
                             " {'ToolError', 'run_tool'} <= set(dir(files)))\n"
                             "from ps2asm.files import ToolError, run_tool\n"
                             "print(ToolError.__module__, run_tool.__module__)\n")
    assert out[:2] == ["False True", "ps2asm.files.processes ps2asm.files.processes"]

"""The ``ps2asm`` command line: one subcommand per job, errors as diagnostics.

Every subcommand module offers ``add_parser(subparsers)`` which registers itself with a
``func(args) -> int``.  Bad input (ShaderError, UsageError, unreadable files) prints located
diagnostics on stderr and exits 1; argparse usage errors exit 2; nothing else shows a traceback
unless PS2ASM_DEBUG is set.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from ..diagnostics import ShaderError, UsageError

# (module, attribute) of each subcommand's parser builder, in --help order.  Engines are
# imported only when their command runs, so `ps2asm check` stays quick.
SUBCOMMANDS = [
    ("ps2asm.cli.check", "add_check_parser"),
    ("ps2asm.cli.check", "add_fmt_parser"),
    ("ps2asm.cli.run", "add_run_parser"),
    ("ps2asm.glsl.cli", "add_glsl_parser"),
    ("ps2asm.passes.cli", "add_specialize_parser"),
    ("ps2asm.scene.cli", "add_render_parser"),
    ("ps2asm.analysis.cli", "add_report_parser"),
]


class CommandError(Exception):
    """A user-facing failure of a command that is not about a shader (exit 1)."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ps2asm",
        description="Direct3D 9 shader model 2 assembly (vs_2_0/ps_2_0): check, format, run, "
                    "translate to GLSL, specialise, render scenes, report numerics.")
    parser.add_argument("--version", action="version", version="ps2asm 0.1.0")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module, attr in SUBCOMMANDS:
        getattr(importlib.import_module(module), attr)(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from ..files import unwind_on_sigterm
    unwind_on_sigterm()  # SIGTERM cleans up like Ctrl-C (temp files removed), exit 143
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ShaderError as exc:
        print(str(exc), file=sys.stderr)
        return 1
    except (UsageError, CommandError) as exc:
        print(f"ps2asm {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # noqa: BLE001 - last resort: no tracebacks for users
        if os.environ.get("PS2ASM_DEBUG"):
            raise
        print(f"ps2asm {args.command}: internal error: {type(exc).__name__}: {exc}\n"
              f"(set PS2ASM_DEBUG=1 for the traceback)", file=sys.stderr)
        return 3

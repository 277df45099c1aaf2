"""``ps2asm asm FILE -o OUT.cso``: assembly (or any input form) → D3D9 bytecode."""
from __future__ import annotations

import argparse
import re
from pathlib import Path

from ..bytecode import encode_program
from ..files import check_output_path, write_bytes, write_text_or_stdout
from ..ir import print_program
from ..shader import Shader, load
from . import CommandError

FORMATS = ("raw", "hex", "header")


def configure_asm(p: argparse.ArgumentParser) -> None:
    p.description = ("Assemble a shader to Direct3D 9 bytecode, DWORD for DWORD what "
                     "Microsoft's and Wine's assemblers write. FILE may be assembly text or "
                     "any bytecode container (.cso, /Fh header, hex DWORDs).")
    p.add_argument("file", metavar="FILE")
    p.add_argument("-o", "--output", metavar="OUT",
                   help="write here (raw bytecode unless --format says otherwise); without "
                        "it the DWORDs are printed as hex text")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="raw: little-endian DWORDs (.cso); hex: one statement's DWORDs a "
                        "line; header: a C header like fxc /Fh (a DWORD array, the listing "
                        "in '#if 0')")
    p.add_argument("--name", default="g_shader", help="the array's name for --format header")
    p.add_argument("--lenient", action="store_true",
                   help="accept what Wine's assembler accepts beyond the D3D9 docs")
    p.set_defaults(func=asm_command)


def asm_command(args: argparse.Namespace) -> int:
    form = args.format or ("raw" if args.output else "hex")
    if form == "raw" and not args.output:
        raise CommandError("raw bytecode goes to a file: give -o OUT.cso (or --format hex)")
    if form == "header" and not re.fullmatch(r"[A-Za-z_]\w*", args.name):
        raise CommandError(f"--name '{args.name}' is not a C identifier")
    if args.output:
        check_output_path(Path(args.output))
    shader = load(args.file, lenient=args.lenient)
    data = shader.to_bytecode()
    if form == "raw":
        write_bytes(Path(args.output), data)
        return 0
    text = hex_text(shader) if form == "hex" else header_text(shader, data, args.name)
    write_text_or_stdout(args.output, text)
    return 0


def hex_text(shader: Shader) -> str:
    """The DWORDs as hex words, the version token, each statement and the end token on a
    line of their own (what ``load`` reads back as a hex-DWORD file)."""
    words = list(encode_program(shader.program, shader.comment_blocks))
    lines = [f"0x{words[0]:08x}"]
    pieces = [encode_program(shader.program.__class__(shader.program.profile, (s,)))[1:-1]
              for s in shader.program.statements]
    if sum(len(p) for p in pieces) + 2 != len(words):  # comment blocks: one plain block
        return " ".join(f"0x{w:08x}" for w in words) + "\n"
    lines += [", ".join(f"0x{w:08x}" for w in piece) for piece in pieces]
    lines.append(f"0x{words[-1]:08x}")
    return ",\n".join(lines) + "\n"


def header_text(shader: Shader, data: bytes, name: str) -> str:
    words = [int.from_bytes(data[i:i + 4], "little") for i in range(0, len(data), 4)]
    listing = "".join(f"    {line}\n" if line else "\n"
                      for line in print_program(shader.program).splitlines())
    rows = [", ".join(f"0x{w:08x}" for w in words[i:i + 6]) for i in range(0, len(words), 6)]
    body = ",\n".join(f"    {row}" for row in rows)
    return (f"#if 0\n//\n// Written by ps2asm asm\n//\n{listing}#endif\n\n"
            f"const DWORD {name}[] =\n{{\n{body}\n}};\n")

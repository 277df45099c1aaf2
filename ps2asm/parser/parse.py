"""``parse_program``: text → ``ir.Program``, or ``ShaderError`` with every problem found.

Error recovery is line based, since a statement is a line: after a syntax error the
offending line is blanked out (same length, so every later offset is unchanged) and the
text is parsed again, up to ``MAX_SYNTAX_ERRORS`` times.  The tree of the last, successful
parse still goes through the builder, which reports bad statements on the other lines.
The version line is checked before anything after it, because text for another profile
(``ps_1_4``, ``vs_3_0``) is not expected to follow this grammar at all.
"""
from __future__ import annotations

from lark import Token, Tree
from lark.exceptions import UnexpectedInput, VisitError

from ..diagnostics import Diagnostic, ShaderError, SourceFile, Span, UsageError
from ..ir import Profile, Program
from ..ir.profiles import supports
from .builder import ProgramBuilder
from .grammar import sm2_parser
from .syntax_errors import syntax_problem

MAX_SYNTAX_ERRORS = 20
SUPPORTED = tuple(p.value for p in Profile if supports("parser", p))


def profile_name(version_text: str) -> str:
    """``PS.2.0`` → ``ps_2_0``."""
    return version_text.lower().replace(".", "_")


def _check_profile(source: SourceFile, token: Token) -> None:
    name = profile_name(str(token))
    if name not in SUPPORTED:
        raise ShaderError(Diagnostic(
            f"profile '{name}' is not supported yet (ps2asm reads vs_2_0 and ps_2_0)",
            Span(source, token.start_pos, token.end_pos), "unsupported-profile"))


def _parse_once(source: SourceFile, text: str, version_at: list[int]) -> Tree:
    """One LALR parse; the first token after the prelude is the version, checked at once."""
    interactive = sm2_parser().parse_interactive(text)
    for token in interactive.iter_parse():
        if token.type == "VERSION":
            _check_profile(source, token)
            version_at.append(token.start_pos)
            interactive.feed_token(token)
            return interactive.resume_parse()
    return interactive.feed_eof(interactive.lexer_thread.state.last_token)


def _blank_line(text: str, offset: int) -> tuple[str, int, int]:
    start = text.rfind("\n", 0, offset) + 1
    end = text.find("\n", offset)
    end = len(text) if end < 0 else end
    return text[:start] + " " * (end - start) + text[end:], start, end


def parse_tree(source: SourceFile) -> tuple[Tree | None, list[Diagnostic]]:
    """The Lark tree (of the text with bad lines blanked) and the syntax diagnostics."""
    text, problems, last_offset = source.text, [], -1
    for _ in range(MAX_SYNTAX_ERRORS):
        version_at: list[int] = []
        try:
            return _parse_once(source, text, version_at), problems
        except UnexpectedInput as exc:
            problem = syntax_problem(source, exc)
        problems.append(problem.diagnostic)
        if not problem.recoverable or problem.offset <= last_offset:
            return None, problems
        last_offset = problem.offset
        text, start, end = _blank_line(text, problem.offset)
        if end <= start or not version_at or start <= version_at[0]:
            return None, problems  # nothing to drop, or dropping would lose the version
    return None, problems


def parse_program(source: SourceFile) -> Program:
    """Parse SM2 assembly (no validation).  Raises ``ShaderError`` with located diagnostics."""
    if not isinstance(source.text, str):
        raise UsageError("text", f"shader text must be a str, not {type(source.text).__name__}")
    tree, diagnostics = parse_tree(source)
    program = None
    if tree is not None:
        builder = ProgramBuilder(source)
        try:
            program = builder.transform(tree)
        except VisitError as exc:  # a builder bug surfaces as itself, not as Lark's wrapper
            raise exc.orig_exc from None
        diagnostics = diagnostics + builder.diagnostics
    if diagnostics or program is None:
        raise ShaderError(sorted(diagnostics, key=lambda d: d.span.start if d.span else 0))
    return program

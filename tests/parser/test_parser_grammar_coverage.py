"""Every grammar rule has a builder method, and the builder has no method for a lost rule."""
from __future__ import annotations

from lark import Transformer

from ps2asm.parser import sm2_parser
from ps2asm.parser.builder import ProgramBuilder


def grammar_rules() -> set[str]:
    # '_rule's are inlined and '?rule's collapse into their child: neither reaches the builder.
    return {r.origin.name for r in sm2_parser().rules
            if not r.origin.name.startswith("_") and not r.options.expand1} | \
           {r.alias for r in sm2_parser().rules if r.alias}


def test_every_rule_has_a_handler():
    missing = {name for name in grammar_rules() if not callable(getattr(ProgramBuilder, name,
                                                                        None))}
    assert not missing, f"grammar rules without a ProgramBuilder method: {sorted(missing)}"


def test_every_public_handler_is_a_rule():
    base = set(dir(Transformer))
    handlers = {n for n in vars(ProgramBuilder) if not n.startswith("_") and n not in base}
    assert handlers - grammar_rules() == set()


def test_the_grammar_is_lalr_and_has_the_statement_rules():
    assert sm2_parser().options.parser == "lalr"
    assert {"start", "version", "instruction", "definition", "operand", "register",
            "address"} <= grammar_rules()

"""Syntax: the Lark grammar's parser and the positioned AST (:mod:`dexlang.syntax.ast`)."""

from dexlang.syntax.parser import parse, parse_expression, parse_statements

__all__ = ["parse", "parse_statements", "parse_expression"]

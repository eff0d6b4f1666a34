"""Parser: tokens -> ``ast.Program`` (recursive descent, one method per rule).

Input: the token list of ``lexer.tokenize`` and a Reporter. Output: a Program whose every
node has a span. On a syntax error the parser reports it (E2xxx) and resynchronises at the
next ``;``, ``}`` or line start, so one run reports several errors; the returned tree is
then partial and must not be translated (the driver stops at the first stage with errors).

Operator precedence, lowest first (RISpec 3.2 chapter 11; the same table as Pixie's sdrc
and PRMan): assignment (right assoc.), ``?:``, ``||``, ``&&``, ``== !=``,
``< > <= >=``, ``+ -``, ``^`` (cross product), ``* /``, ``.`` (dot product), unary
``- ! +``, type casts ``type ["space"] expr``, postfix ``[]`` and ``->``.
"""

from __future__ import annotations

import sys

from ..diagnostics import Reporter
from ..source import Span
from . import ast as A
from .lexer import Token
from .treedepth import first_too_deep

TYPE_WORDS = frozenset(("float", "point", "vector", "normal", "color", "matrix", "string",
                        "void", "shader"))
STORAGE_WORDS = frozenset(("uniform", "varying", "output", "extern"))
SHADER_WORDS = frozenset(A.SHADER_KINDS)
ASSIGN_OPS = frozenset(("=", "+=", "-=", "*=", "/="))
# binary operator levels, lowest first; each level is left associative
BINARY_LEVELS: tuple[frozenset[str], ...] = (
    frozenset(("||",)),
    frozenset(("&&",)),
    frozenset(("==", "!=")),
    frozenset(("<", ">", "<=", ">=")),
    frozenset(("+", "-")),
    frozenset(("^",)),
    frozenset(("*", "/")),
    frozenset((".",)),
)
_BINARY_LEVEL = {op: level for level, ops in enumerate(BINARY_LEVELS) for op in ops}
MAX_DEPTH = 200  # nesting limit: deeper input is reported, never a RecursionError
# The stages after the parser (checker, lowering, writer, reference) recurse over the tree
# and take up to 4 Python frames per tree level: a deeper tree (a 500-term `1+1+...` sum is
# 500 levels deep, an `else if` link is one level) is reported (E2014) before they run.
MAX_TREE_DEPTH = 256
MAX_ARRAY_SIZE = 4096  # elements of one array (the reference evaluator keeps one per point)
_FRAMES_PER_LEVEL = 20  # Python frames one nesting level may take (measured: at most ~17)


_new, _set_start, _set_end = object.__new__, Span.start.__set__, Span.end.__set__


def _cover(a: Span, b: Span) -> Span:
    """``a.to(b)``, the span covering both, made in place (one call, not two: the
    expression rules make one per operator)."""
    span = _new(Span)
    _set_start(span, a.start if a.start < b.start else b.start)
    _set_end(span, a.end if a.end > b.end else b.end)
    return span


class _Bail(Exception):
    """Unwinds to the nearest recovery point after an error was reported."""


class Parser:
    def __init__(self, tokens: list[Token], text: str, reporter: Reporter) -> None:
        self.toks = tokens
        self.text = text
        self.rep = reporter
        self.i = 0
        self.depth = 0
        self.too_deep = False  # the nesting limit was reported
        self.structs: set[str] = set()

    # ------------------------------------------------------------------ helpers
    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def peek(self, k: int = 1) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def at(self, text: str) -> bool:
        """Whether the token is the operator or keyword ``text``. Only those tokens can
        have such a text (a name is never a keyword, a string has its quotes, the end
        of file has none), so the text alone decides; the hot paths inline it as
        ``self.toks[self.i].text == text``."""
        return self.toks[self.i].text == text

    def advance(self) -> Token:
        t = self.toks[self.i]
        if t.kind != "eof":
            self.i += 1
        return t

    def accept(self, text: str) -> Token | None:
        """The operator or keyword ``text`` when it is next (consumed), else None."""
        t = self.toks[self.i]
        if t.text == text:  # (not the end of file: its text is empty)
            self.i += 1
            return t
        return None

    def expect(self, text: str, what: str | None = None) -> Token:
        t = self.toks[self.i]
        if t.text == text:
            self.i += 1
            return t
        self.error_expected(what or f"'{text}'")
        raise _Bail

    def error_expected(self, expected: str, help: str | None = None) -> None:
        t = self.tok
        self.rep.report("E2005", t.span, help=help, expected=expected, found=t.describe())

    def span_from(self, start: Span) -> Span:
        """From ``start`` to the end of the last token consumed."""
        end = self.toks[self.i - 1 if self.i else 0].span.end
        span = _new(Span)  # make_span(start.start, max(end, start.end)), no call
        _set_start(span, start.start)
        _set_end(span, end if end > start.end else start.end)
        return span

    def starts_line(self, t: Token) -> bool:
        j = t.span.start - 1
        while j >= 0 and self.text[j] in " \t\r\f\v":
            j -= 1
        return j < 0 or self.text[j] == "\n"

    def nest(self) -> None:
        """One nesting level more (the caller's ``finally`` takes it off again)."""
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.past_nesting_limit()

    def past_nesting_limit(self) -> None:
        """Report the nesting limit (once) and bail out; inlined ``nest`` calls it."""
        self.depth -= 1  # the caller's try/finally has not started yet
        if not self.too_deep:  # once: every level past the limit would repeat it
            self.too_deep = True
            self.error_expected("less deeply nested code (nesting limit reached)")
        raise _Bail

    def sync_statement(self, start_index: int) -> None:
        """Skip to just after ``;``, before ``}``, or before a new line's first token."""
        while self.tok.kind != "eof":
            t = self.tok
            if t.is_("punct", ";"):
                self.advance()
                return
            if t.is_("punct", "}") or t.is_("punct", "{"):
                return
            if self.i > start_index and self.starts_line(t):
                return
            self.advance()

    def sync_toplevel(self) -> None:
        depth = 0
        while self.tok.kind != "eof":
            t = self.tok
            if depth == 0 and self.i > 0 and self.starts_line(t) and self._starts_definition():
                return
            if t.is_("punct", "{"):
                depth += 1
            elif t.is_("punct", "}"):
                depth -= 1
                if depth <= 0:
                    self.advance()
                    if depth == 0:
                        return
                    depth = 0
                    continue
            self.advance()

    def _starts_definition(self) -> bool:
        t = self.tok
        return t.kind == "keyword" and (
            t.text in SHADER_WORDS or t.text in TYPE_WORDS or t.text in ("class", "struct")
        )

    # ------------------------------------------------------------------ program
    def parse_program(self) -> A.Program:
        """program := { shader | class | struct | function | declaration }"""
        start = self.tok.span
        items: list[A.Node] = []
        while self.tok.kind != "eof":
            before, depth = self.i, self.depth
            try:
                items.append(self.parse_definition())
            except _Bail:
                self.depth = depth
                self.sync_toplevel()
            if self.i == before:  # no progress: skip the token to guarantee termination
                self.advance()
        return A.Program(self.span_from(start), items)

    def parse_definition(self) -> A.Node:
        t = self.tok
        if t.kind == "keyword" and t.text in SHADER_WORDS and self.peek().kind == "ident":
            return self.parse_shader()
        if t.is_("keyword", "class"):
            return self.parse_class()
        if t.is_("keyword", "struct"):
            return self.parse_struct()
        if self.is_type_start():
            ts = self.parse_typespec()
            if self.peek().is_("punct", "(") and self.is_name_token(self.tok):
                return self.parse_function_rest(ts)
            return self.parse_declaration_rest(ts)
        if t.kind == "ident" and self.peek().kind == "ident" and self.peek(2).is_("punct", "("):
            self.rep.report("E2008", t.span, name=t.text)
            raise _Bail
        self.error_expected("a shader, function or declaration")
        raise _Bail

    def parse_shader(self) -> A.ShaderDef:
        """shader := kind NAME '(' params ')' block"""
        kind_tok = self.advance()
        name = self.advance()
        params = self.parse_param_list()
        body = self.parse_block()
        return A.ShaderDef(self.span_from(kind_tok.span), kind_tok.text, name.text, params, body,
                           name.span)

    def parse_class(self) -> A.ClassDef:
        """class := 'class' NAME '(' params ')' '{' { member | method } '}'"""
        start = self.advance().span
        name = self.expect_name("a class name")
        params = self.parse_param_list()
        self.expect("{")
        members: list[A.VarDecl] = []
        methods: list[A.FunctionDef] = []
        while not self.at("}") and self.tok.kind != "eof":
            before, depth = self.i, self.depth
            try:
                public = self.accept("public") is not None
                if not public:
                    self.accept("private")
                ts = self.parse_typespec()
                if self.peek().is_("punct", "(") and self.is_name_token(self.tok):
                    fn = self.parse_function_rest(ts)
                    fn.public = public
                    methods.append(fn)
                else:
                    members.append(self.parse_declaration_rest(ts))
            except _Bail:
                self.depth = depth
                self.sync_statement(before)
            if self.i == before:
                self.advance()
        self.expect("}")
        return A.ClassDef(self.span_from(start), name.text, params, members, methods, name.span)

    def parse_struct(self) -> A.StructDef:
        """struct := 'struct' NAME '{' { declaration } '}' [';']"""
        start = self.advance().span
        name = self.expect_name("a struct name")
        self.structs.add(name.text)
        self.expect("{")
        fields: list[A.VarDecl] = []
        while not self.at("}") and self.tok.kind != "eof":
            fields.append(self.parse_declaration_rest(self.parse_typespec()))
        self.expect("}")
        self.accept(";")
        return A.StructDef(self.span_from(start), name.text, fields)

    def parse_param_list(self) -> list[A.VarDecl]:
        """params := '(' { ';' } [ group { (';'|',') group } { ';' } ] ')' ; group := type
    declarators. Stray ``;`` (a macro's) are skipped with W2003."""
        self.expect("(")
        groups: list[A.VarDecl] = []
        while True:
            while self.at(";"):  # `(float a = 1;;)` left by a macro: W2003
                self.rep.report("W2003", self.advance().span)
            if self.at(")"):
                break
            ts = self.parse_typespec()
            decls = [self.parse_declarator()]
            while self.accept(","):
                if self.is_type_start():  # `float a, color b` written with commas
                    break
                decls.append(self.parse_declarator())
            groups.append(A.VarDecl(self.span_from(ts.span), ts, decls))
            if self.at(")"):
                break
            if not self.accept(";") and not self.is_type_start():
                self.error_expected("';' or ')'")
                raise _Bail
        self.expect(")")
        return groups

    def parse_function_rest(self, ts: A.TypeSpec) -> A.FunctionDef:
        """function := type NAME '(' params ')' block   (type already parsed)"""
        name = self.advance()
        formals = self.parse_param_list()
        body = self.parse_block()
        return A.FunctionDef(self.span_from(ts.span), ts, name.text, formals, body,
                             name_span=name.span)

    def parse_declaration_rest(self, ts: A.TypeSpec) -> A.VarDecl:
        """declaration := type declarator { ',' declarator } ';'"""
        decls = [self.parse_declarator()]
        while self.accept(","):
            decls.append(self.parse_declarator())
        self.expect_semicolon()
        return A.VarDecl(self.span_from(ts.span), ts, decls)

    def parse_declarator(self) -> A.Declarator:
        """declarator := NAME [ '[' [NUMBER] ']' ] [ '=' (expr | '{' exprs '}') ]"""
        name = self.expect_name("a variable name")
        array: int | None = None
        if self.toks[self.i].text == "[":  # self.accept("["), inlined
            self.i += 1
            array = 0
            if self.tok.kind == "number":
                num = self.advance()
                value = num.value
                if not (isinstance(value, float) and value >= 1 and value == int(value)):
                    self.rep.report("E2011", num.span)
                elif value > MAX_ARRAY_SIZE:
                    self.rep.report("E2015", num.span, size=num.text, limit=MAX_ARRAY_SIZE)
                else:
                    array = int(value)
            elif not self.at("]"):
                self.rep.report("E2011", self.tok.span)
                raise _Bail
            self.expect("]")
        init = None
        if self.toks[self.i].text == "=":
            self.i += 1
            init = self.parse_array_literal() if self.at("{") else self.parse_assignment()
        return A.Declarator(self.span_from(name.span), name.text, array, init, name.span)

    def expect_name(self, what: str) -> Token:
        t = self.toks[self.i]
        if t.kind == "ident":
            self.i += 1
            return t
        if t.kind == "keyword" and t.text in SHADER_WORDS:
            # `float light = 1;`: PRMan and BMRT allowed shader-type words as names (W2002)
            self.rep.report("W2002", t.span, word=t.text)
            return self.advance()
        if t.kind == "keyword":
            self.rep.report("E2010", t.span, word=t.text)
        else:
            self.error_expected(what)
        raise _Bail

    def is_name_token(self, t: Token) -> bool:
        """A function name: an identifier or a shader-kind word (RSL 2.0 methods)."""
        return t.kind == "ident" or (t.kind == "keyword" and t.text in SHADER_WORDS)

    def expect_semicolon(self) -> None:
        if self.accept(";"):
            return
        t = self.tok
        prev = self.toks[self.i - 1] if self.i else None
        if prev is not None and prev.kind == "ident" and t.kind == "ident":
            help = ("two names in a row: if this line is a comment, start it with `//`; "
                    f"if it is a declaration, '{prev.text}' is not a type")
            self.rep.report("E2005", t.span, help=help, expected="';'", found=t.describe())
        elif prev is not None and self.starts_line(t):
            # point just past the previous token, at the end of its line
            self.rep.report("E2005", Span(prev.span.end, prev.span.end + 1),
                            help="add `;` at the end of this line", expected="';'",
                            found=f"{t.describe()} on the next line")
        else:
            self.error_expected("';'")
        raise _Bail

    # ------------------------------------------------------------------ types
    def is_type_start(self) -> bool:
        t = self.toks[self.i]
        if t.kind == "keyword" and (t.text in TYPE_WORDS or t.text in STORAGE_WORDS):
            return True
        return t.kind == "ident" and t.text in self.structs and self.peek().kind == "ident"

    def parse_typespec(self) -> A.TypeSpec:
        """type := { 'extern' | 'output' | 'uniform' | 'varying' } base"""
        toks = self.toks
        t = toks[self.i]
        start = t.span
        detail: str | None = None
        output = extern = False
        while t.kind == "keyword" and t.text in STORAGE_WORDS:
            self.i += 1  # (a keyword: never the end of file)
            w = t.text
            if w == "output":
                output = True
            elif w == "extern":
                extern = True
            else:
                detail = w
            t = toks[self.i]
        if (t.kind == "keyword" and t.text in TYPE_WORDS) or (
            t.kind == "ident" and t.text in self.structs
        ):
            self.i += 1
            return A.TypeSpec(self.span_from(start), t.text, detail, output, extern)
        self.rep.report("E2007", t.span, found=t.describe())
        raise _Bail

    # ------------------------------------------------------------------ statements
    def parse_block(self) -> A.Block:
        """block := '{' { statement } '}'"""
        start = self.expect("{").span
        stmts: list[A.Stmt] = []
        toks = self.toks
        while toks[self.i].text != "}" and toks[self.i].kind != "eof":
            before, depth = self.i, self.depth
            try:
                stmts.append(self.parse_statement())
            except _Bail:
                self.depth = depth
                self.sync_statement(before)
            if self.i == before:
                self.advance()
        self.expect("}")
        return A.Block(self.span_from(start), stmts)

    def parse_statement(self) -> A.Stmt:
        t = self.toks[self.i]
        if t.kind == "punct":
            if t.text == "{":
                self.nest()
                try:
                    return self.parse_block()
                finally:
                    self.depth -= 1
            if t.text == ";":
                self.advance()
                return A.Empty(t.span)
        if t.kind == "keyword":
            method = _STATEMENT_KEYWORDS.get(t.text)
            if method is not None:
                self.nest()
                try:
                    return method(self)
                finally:
                    self.depth -= 1
            if self.is_type_start() and not self._is_cast_start():
                return self.parse_local_declaration()
        elif self.is_type_start():  # a struct name: `Ray r;`
            return self.parse_local_declaration()
        expr = self.parse_expression()
        self.expect_semicolon()
        return A.ExprStmt(self.span_from(t.span), expr)

    def _is_cast_start(self) -> bool:
        """``color (1,0,0) ...`` or ``point "world" ...`` at statement start is an expression."""
        nxt = self.peek()
        return self.tok.text in TYPE_WORDS and (nxt.kind == "string" or nxt.is_("punct", "("))

    def parse_local_declaration(self) -> A.Stmt:
        ts = self.parse_typespec()
        if self.is_name_token(self.tok) and self.peek().is_("punct", "("):
            self.nest()  # nested function definitions recurse here
            try:
                return self.parse_function_rest(ts)
            finally:
                self.depth -= 1
        return self.parse_declaration_rest(ts)

    def parse_if(self) -> A.If:
        """if := 'if' '(' expr ')' stmt [ 'else' stmt ]

        An ``else if`` chain is read in a loop, so its length is not nesting."""
        chain: list[tuple[Span, A.Expr, A.Stmt]] = []
        other: A.Stmt | None = None
        while True:
            start = self.advance().span
            chain.append((start, self.parse_paren_expr(), self.parse_statement()))
            if not self.accept("else"):
                break
            if not self.at("if"):
                other = self.parse_statement()
                break
        for start, cond, then in reversed(chain):
            other = A.If(self.span_from(start), cond, then, other)
        assert isinstance(other, A.If)
        return other

    def parse_while(self) -> A.While:
        """while := 'while' '(' expr ')' stmt"""
        start = self.advance().span
        cond = self.parse_paren_expr()
        return A.While(self.span_from(start), cond, self.parse_statement())

    def parse_for(self) -> A.For:
        """for := 'for' '(' [expr] ';' [expr] ';' [expr] ')' stmt"""
        start = self.advance().span
        self.expect("(")
        init = None if self.at(";") else self.parse_expression()
        self.expect(";")
        cond = None if self.at(";") else self.parse_expression()
        self.expect(";")
        step = None if self.at(")") else self.parse_expression()
        self.expect(")")
        return A.For(self.span_from(start), init, cond, step, self.parse_statement())

    def parse_break_continue(self) -> A.Stmt:
        """break := 'break' [NUMBER] ';'   (likewise continue)"""
        word = self.advance()
        level = 1
        if self.tok.kind == "number":
            num = self.advance()
            value = num.value
            if isinstance(value, float) and value >= 1 and value == int(value):
                level = int(value)
            else:
                self.rep.report("E2012", num.span)
        self.expect_semicolon()
        cls = A.Break if word.text == "break" else A.Continue
        return cls(self.span_from(word.span), level)

    def parse_return(self) -> A.Return:
        """return := 'return' [expr] ';'"""
        start = self.advance().span
        value = None if self.at(";") else self.parse_expression()
        self.expect_semicolon()
        return A.Return(self.span_from(start), value)

    def parse_illuminance(self) -> A.Illuminance:
        """illuminance := 'illuminance' '(' [category ','] P [',' axis ',' angle] ')' stmt"""
        start = self.advance().span
        args = self.parse_call_args()
        category = None
        if len(args) in (2, 4) or (len(args) > 4 and isinstance(args[0], A.StringLit)):
            category = args.pop(0)
        if len(args) not in (1, 3):
            self.rep.report("E2005", self.span_from(start),
                            expected="illuminance([category,] position [, axis, angle])",
                            found=f"{len(args) + (category is not None)} arguments")
            raise _Bail
        axis, angle = (args[1], args[2]) if len(args) == 3 else (None, None)
        body = self.parse_statement()
        return A.Illuminance(self.span_from(start), category, args[0], axis, angle, body)

    def parse_illuminate(self) -> A.Illuminate:
        """illuminate := 'illuminate' '(' P [',' axis ',' angle] ')' stmt"""
        start = self.advance().span
        args = self.parse_call_args()
        if len(args) not in (1, 3):
            self.rep.report("E2005", self.span_from(start),
                            expected="illuminate(position [, axis, angle])",
                            found=f"{len(args)} arguments")
            raise _Bail
        axis, angle = (args[1], args[2]) if len(args) == 3 else (None, None)
        return A.Illuminate(self.span_from(start), args[0], axis, angle, self.parse_statement())

    def parse_solar(self) -> A.Solar:
        """solar := 'solar' '(' [axis ',' angle] ')' stmt"""
        start = self.advance().span
        args = self.parse_call_args()
        if len(args) not in (0, 2):
            self.rep.report("E2005", self.span_from(start), expected="solar([axis, angle])",
                            found=f"{len(args)} arguments")
            raise _Bail
        axis, angle = (args[0], args[1]) if args else (None, None)
        return A.Solar(self.span_from(start), axis, angle, self.parse_statement())

    def parse_gather(self) -> A.Gather:
        """gather := 'gather' '(' cat, P, dir, angle, samples {, opt} ')' stmt ['else' stmt]"""
        start = self.advance().span
        args = self.parse_call_args()
        if len(args) < 5:
            self.rep.report("E2005", self.span_from(start),
                            expected="gather(category, P, dir, angle, samples, ...)",
                            found=f"{len(args)} arguments")
            raise _Bail
        body = self.parse_statement()
        other = self.parse_statement() if self.accept("else") else None
        return A.Gather(self.span_from(start), *args[:5], list(args[5:]), body, other)

    def parse_paren_expr(self) -> A.Expr:
        self.expect("(")
        e = self.parse_expression()
        self.expect(")")
        return e

    # ------------------------------------------------------------------ expressions
    # The hot paths below read ``self.toks[self.i]`` and step ``self.i`` themselves
    # instead of calling ``tok``/``at``/``accept``/``advance`` (the same checks: see
    # ``at``; a token that is not the end of file may be stepped over): one expression
    # passes through every one of these functions. Nodes are made with positional
    # arguments, in their fields' order (ast.py): calling a class with keywords builds a
    # dict per call, which made a node cost twice as much.
    def parse_assignment(self) -> A.Expr:
        """assignment := ternary [ ('='|'+='|'-='|'*='|'/=') assignment ]"""
        self.depth += 1  # self.nest(), inlined
        if self.depth > MAX_DEPTH:
            self.past_nesting_limit()
        try:
            toks, i = self.toks, self.i
            first = toks[i]
            if first.kind in _LEAF_KINDS and toks[i + 1].text in _AFTER_OPERAND:
                # the commonest expressions, a name or a number alone (an argument, a
                # value), made here as parse_primary makes them: no rule would add to it
                self.i = i + 1
                if first.kind == "ident":
                    return A.Name(first.span, first.text)
                return A.FloatLit(first.span, float(first.value),  # type: ignore[arg-type]
                                  first.text)
            left = self.parse_binary(0)
            t = toks[self.i]
            if t.text == "?":
                left = self.ternary_rest(left)
                t = self.toks[self.i]
            if t.text in ASSIGN_OPS:
                self.i += 1
                if not isinstance(left, A.Name | A.Index | A.Arrow):
                    self.rep.report("E2009", left.span)
                value = self.parse_assignment()
                return A.Assign(_cover(left.span, value.span), t.text, left, value)
            return left
        finally:
            self.depth -= 1

    parse_expression = parse_assignment

    def parse_ternary(self) -> A.Expr:
        """ternary := binary [ '?' assignment ':' ternary ]"""
        cond = self.parse_binary(0)
        if self.toks[self.i].text != "?":
            return cond
        return self.ternary_rest(cond)

    def ternary_rest(self, cond: A.Expr) -> A.Ternary:
        """A ternary after its condition, at the ``?``."""
        self.i += 1
        then = self.parse_assignment()
        self.expect(":")
        self.nest()  # `a ? b : c ? d : ...` recurses here
        try:
            other = self.parse_ternary()
        finally:
            self.depth -= 1
        return A.Ternary(_cover(cond.span, other.span), cond, then, other)

    def parse_binary(self, level: int) -> A.Expr:
        """binary(level) := binary(level+1) { op(level) binary(level+1) }, parsed by
        precedence climbing (one call per operand, not one per level and operand)."""
        left = self.parse_unary()
        toks, levels = self.toks, _BINARY_LEVEL
        while True:
            op = toks[self.i].text
            op_level = levels.get(op, -1)
            if op_level < level:
                return left
            self.i += 1
            right = self.parse_binary(op_level + 1)
            left = A.Binary(_cover(left.span, right.span), op, left, right)

    def parse_unary(self) -> A.Expr:
        """unary := ('-'|'!'|'+') unary | cast | postfix"""
        t = self.toks[self.i]
        if t.text in _PREFIX_OPS:
            self.i += 1
            self.nest()
            try:
                operand = self.parse_unary()
            finally:
                self.depth -= 1
            return A.Unary(_cover(t.span, operand.span), t.text, operand)
        if t.text in _CAST_WORDS:
            return self.parse_cast()
        e = self.parse_primary()  # postfix := primary { '[' ... | '->' ... }
        text = self.toks[self.i].text
        return self.postfix_rest(e) if text == "[" or text == "->" else e

    def parse_cast(self) -> A.Expr:
        """cast := TYPE [STRING] unary   (at the type word)"""
        t = self.advance()
        space = None
        if self.toks[self.i].kind == "string":
            s = self.advance()
            space = A.StringLit(s.span, s.value)
        self.nest()  # `float float ... x` recurses here
        try:
            operand = self.parse_unary()
        finally:
            self.depth -= 1
        return A.Cast(_cover(t.span, operand.span), t.text, space, operand)

    def postfix_rest(self, e: A.Expr) -> A.Expr:
        """postfix := primary { '[' expr ']' | '->' NAME [ '(' args ')' ] }, after the
        primary ``e``."""
        toks = self.toks
        while True:
            text = toks[self.i].text
            if text == "[":
                self.i += 1
                idx = self.parse_expression()
                self.expect("]")
                e = A.Index(self.span_from(e.span), e, idx)
            elif text == "->":
                self.i += 1
                member = toks[self.i]
                if not self.is_name_token(member):
                    self.error_expected("a member name")
                    raise _Bail
                self.i += 1
                args = self.parse_call_args() if toks[self.i].text == "(" else None
                e = A.Arrow(self.span_from(e.span), e, member.text, args)
            else:
                return e

    def parse_primary(self) -> A.Expr:
        """primary := NUMBER | STRING | NAME | call | '(' expr {',' expr} ')' | '{' exprs '}'"""
        t = self.toks[self.i]
        kind = t.kind
        if kind == "ident" or (kind == "keyword" and t.text in SHADER_WORDS
                               and self.peek().text == "("):
            self.i += 1
            if self.toks[self.i].text == "(":
                args = self.parse_call_args()
                return A.Call(self.span_from(t.span), t.text, args, t.span)
            return A.Name(t.span, t.text)
        if kind == "number":
            self.i += 1
            return A.FloatLit(t.span, float(t.value), t.text)  # type: ignore[arg-type]
        if kind == "string":
            self.i += 1
            return A.StringLit(t.span, str(t.value))
        if t.text == "(":
            self.i += 1
            items = [self.parse_expression()]
            while self.toks[self.i].text == ",":
                self.i += 1
                items.append(self.parse_expression())
            self.expect(")")
            if len(items) == 1:
                return items[0]
            return A.Tuple(self.span_from(t.span), items)
        if t.text == "{":
            return self.parse_array_literal()
        return self.primary_keyword(t)

    def primary_keyword(self, t: Token) -> A.Expr:
        """A keyword or another token where an expression starts: a shader-type word
        (a variable named ``light``) is a name; anything else is reported."""
        if t.kind == "keyword" and t.text in SHADER_WORDS:
            self.advance()
            return A.Name(t.span, t.text)
        if t.kind == "keyword":
            self.rep.report("E2010", t.span, word=t.text) if t.text in _NAME_LIKE else \
                self.rep.report("E2006", t.span, found=t.describe())
            raise _Bail
        self.rep.report("E2006", t.span, found=t.describe())
        raise _Bail

    def parse_array_literal(self) -> A.ArrayLit:
        start = self.expect("{").span
        items: list[A.Expr] = []
        if not self.at("}"):
            items.append(self.parse_expression())
            while self.accept(","):
                items.append(self.parse_expression())
        self.expect("}")
        return A.ArrayLit(self.span_from(start), items)

    def parse_call_args(self) -> list[A.Expr]:
        """args := '(' [ expr { ',' expr } ] ')'"""
        self.expect("(")
        args: list[A.Expr] = []
        toks = self.toks
        if toks[self.i].text != ")":
            args.append(self.parse_expression())
            while toks[self.i].text == ",":
                self.i += 1
                args.append(self.parse_expression())
        self.expect(")")
        return args


_PREFIX_OPS = frozenset(("-", "!", "+"))
#: tokens that end an expression: after a name, nothing of an expression follows
_AFTER_OPERAND = frozenset((",", ")", ";", "]", "}", ":"))
_LEAF_KINDS = frozenset(("ident", "number"))  # (never the last token: the end of file is)
_CAST_WORDS = TYPE_WORDS - {"void", "shader"}  # `type ["space"] expr`
_NAME_LIKE = frozenset(("uniform", "varying", "output", "extern", "class", "struct", "public",
                        "private", "surface", "displacement", "light", "volume", "imager",
                        "transformation"))

_STATEMENT_KEYWORDS = {
    "if": Parser.parse_if,
    "while": Parser.parse_while,
    "for": Parser.parse_for,
    "break": Parser.parse_break_continue,
    "continue": Parser.parse_break_continue,
    "return": Parser.parse_return,
    "illuminance": Parser.parse_illuminance,
    "illuminate": Parser.parse_illuminate,
    "solar": Parser.parse_solar,
    "gather": Parser.parse_gather,
}


def parse(tokens: list[Token], text: str, reporter: Reporter) -> A.Program:
    """Parse a token list. One nesting level costs up to ~17 Python frames (a parenthesis
    passes through every precedence level), so MAX_DEPTH levels need more than CPython's
    default limit of 1000: the limit is raised by enough for MAX_DEPTH while parsing."""
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(old + _FRAMES_PER_LEVEL * MAX_DEPTH)
    try:
        program = Parser(tokens, text, reporter).parse_program()
    finally:
        sys.setrecursionlimit(old)
    # a tree is at most as deep as it has tokens, and one level for the program (the
    # argument of ``first_too_deep``'s pruning, with its margin): short ones are not walked
    if not reporter.has_errors and len(tokens) + 8 > MAX_TREE_DEPTH:
        too_deep = first_too_deep(program, MAX_TREE_DEPTH, pruned=True)
        if too_deep is not None:
            reporter.report("E2014", too_deep.span, limit=MAX_TREE_DEPTH)
    return program

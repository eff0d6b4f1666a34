"""Tests of rsl_bridge.preprocess: directives, includes, macros, the source map."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from rsl_bridge import preprocess as ppmod
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.diagnostics.render import render_text
from rsl_bridge.preprocess import PREDEFINED, PreprocessResult, preprocess
from rsl_bridge.source import SourceFile, Span


def run(text: str, name: str = "t.sl", **kw: object) -> tuple[PreprocessResult, Reporter]:
    rep = Reporter()
    return preprocess(SourceFile(name, text), rep, **kw), rep  # type: ignore[arg-type]


def codes(rep: Reporter) -> list[str]:
    return [d.code for d in rep.items]


def where(res: PreprocessResult, needle: str, nth: int = 0) -> tuple[str, int, int]:
    """File name, line and column that the output text ``needle`` maps back to."""
    at = -1
    for _ in range(nth + 1):
        at = res.text.index(needle, at + 1)
    loc = res.smap.locate(at)
    assert loc is not None
    return (loc.file.name, *loc.line_col)


def rendered(rep: Reporter, res: PreprocessResult, code: str) -> str:
    return "\n\n".join(render_text(d, res.smap) for d in rep.items if d.code == code)


def write(path: Path, text: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, str):
        path.write_text(text)
    else:
        path.write_bytes(text)
    return path


def run_file(path: Path, **kw: object) -> tuple[PreprocessResult, Reporter]:
    rep = Reporter()
    main = SourceFile.read(path, name=path.name)
    return preprocess(main, rep, **kw), rep  # type: ignore[arg-type]


@pytest.fixture(autouse=True)
def _no_env(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("RSL_INCLUDE_PATH", raising=False)


# --- verbatim text and the fast path ------------------------------------------------------


def test_plain_text_is_copied_verbatim_as_one_linear_segment() -> None:
    text = "surface s() {\n  // a comment\n  Ci = Cs; /* # not a directive */\n}\n"
    res, rep = run(text)
    assert res.text == text and not rep.items
    assert [s.linear for s in res.smap.segments] == [True, True]
    assert res.smap.locate(text.index("Cs")).offset == text.index("Cs")
    assert res.files[0].name == "t.sl" and res.includes == []


def test_end_of_buffer_maps_to_end_of_main_file(tmp_path: Path) -> None:
    write(tmp_path / "a.h", "float x;\n")
    res, _ = run_file(write(tmp_path / "m.sl", "surface s() {}\n#include \"a.h\""))
    loc = res.smap.locate(len(res.text))
    assert loc is not None and loc.file.name == "m.sl" and loc.line_col == (2, 15)


def test_five_thousand_lines_take_the_fast_path() -> None:
    line = '    Ci = Os * Cs * (Ka*ambient() + Kd*diffuse(Nf)); // "x" here\n'
    main = SourceFile("big.sl", line * 5000)
    best = 1.0
    for _ in range(3):
        t0 = time.perf_counter()
        res = preprocess(main, Reporter())
        best = min(best, time.perf_counter() - t0)
    assert res.text == main.text
    assert len(res.smap.segments) == 2  # the file and the end-of-buffer position
    assert best < 0.1


# --- #define, #undef and expansion ------------------------------------------------------


def test_object_like_macro_not_expanded_in_strings_or_comments() -> None:
    res, rep = run('#define PI 3.14159\nfloat a = PI; // PI\nstring s = "PI"; /* PI */\n')
    assert res.text == '\nfloat a = 3.14159; // PI\nstring s = "PI"; /* PI */\n'
    assert not rep.items
    assert where(res, "string") == ("t.sl", 3, 1)  # verbatim text after an expansion


def test_function_like_macros_nest_stringify_and_paste() -> None:
    src = ("#define SQ(x) ((x)*(x))\n#define STR(x) #x\n#define CAT(a, b) a ## b\n"
           "#define TWICE(f, v) f(f(v))\n"
           'a = SQ(1+2); s = STR(hi "q" there); CAT(fo, o) = TWICE(SQ, y);\n')
    res, rep = run(src)
    assert not rep.items
    assert res.text.splitlines()[4] == (
        'a = ((1+2)*(1+2)); s = "hi \\"q\\" there"; foo = ((((y)*(y)))*(((y)*(y))));')


def test_variadic_macro_and_empty_arguments() -> None:
    res, rep = run("#define V(f, ...) f(__VA_ARGS__)\n#define E() 7\n#define P(a,b) a##b\n"
                   "V(g, 1, 2); V(h); E(); P(,x) P(y,)\n")
    assert not rep.items
    assert res.text.splitlines()[3] == "g(1, 2); h(); 7; x y"


def test_self_reference_does_not_recurse() -> None:
    res, rep = run("#define X X + 1\n#define A B\n#define B A\nX; A; B;\n")
    assert not rep.items
    assert res.text.splitlines()[3] == "X + 1; A; B;"


def test_function_like_name_without_arguments_is_left_alone() -> None:
    res, _ = run("#define f(x) x\nfloat f = 1; g = f (2);\n")
    assert res.text.splitlines()[1] == "float f = 1; g = 2;"


def test_rescan_takes_arguments_from_the_following_text() -> None:
    res, _ = run("#define f(x) [x]\n#define CALL f\nCALL(3);\n")
    assert res.text.splitlines()[2] == "[3];"


def test_expansion_does_not_paste_onto_neighbours() -> None:
    res, _ = run("#define NEG -1\n#define EMPTY\nx = 2-NEG; y = a-EMPTY-b;\n")
    assert res.text.splitlines()[2] == "x = 2- -1; y = a- -b;"


def test_line_continuation_and_multiline_invocation_keep_line_count() -> None:
    src = "#define ADD(a, b) \\\n    ((a) + (b))\nx = ADD(1,\n        2);\ny = 0;\n"
    res, rep = run(src)
    assert not rep.items
    assert res.text.count("\n") == src.count("\n")
    assert res.text.splitlines()[2:4] == ["x = ((1) + (2))", ";"]
    assert where(res, "y = 0") == ("t.sl", 5, 1)


def test_undef_and_redefinition_warning() -> None:
    res, rep = run("#define A 1\n#define A 1\n#define A 2\n#undef A\nA\n")
    assert codes(rep) == ["W1002"]
    assert res.text.splitlines()[4] == "A"
    assert rendered(rep, res, "W1002") == "\n".join([
        "t.sl:3:9: warning[W1002]: macro 'A' redefined",
        " --> t.sl:3:9",
        "  |",
        "3 | #define A 2",
        "  |         ^",
        "  = help: the previous definition is replaced",
    ])


def test_builtin_file_and_line() -> None:
    res, _ = run('\n\nint l = __LINE__; string f = __FILE__;\n', name="dir\\x.sl")
    assert res.text.splitlines()[2] == 'int l = 3; string f = "dir\\\\x.sl";'


def test_command_line_defines_and_predefined() -> None:
    assert PREDEFINED == {"RSL_BRIDGE": "1"}
    src = ("#if defined(RSL_BRIDGE) && !defined(BMRT) && !defined PRMAN\ngeneric\n#endif\n"
           "LEVEL SQ(3)\n")
    res, rep = run(src, defines={"LEVEL": "2", "SQ(x)": "x*x"})
    assert not rep.items
    assert res.text.split() == ["generic", "2", "3*3"]
    res, rep = run("RSL_BRIDGE\n", defines={"RSL_BRIDGE": "2"})
    assert res.text == "2\n" and not rep.items  # -D overrides a predefined macro quietly
    _, rep = run("", defines={"1BAD": "x"})
    assert codes(rep) == ["E1008"]
    assert render_text(rep.items[0], None).startswith("<command line>:1:9: error[E1008]")


# --- conditionals -------------------------------------------------------------------------


@pytest.mark.parametrize("expr, value", [
    ("1 + 2 * 3 == 7", True), ("(1 + 2) * 3 == 7", False), ("10 / 3 == 3", True),
    ("-7 / 2 == -3 && -7 % 2 == -1", True), ("2.5 > 2", True), ("1.0 / 4 == 0.25", True),
    ("0x10 == 16 && 010 == 8 && 3L == 3", True), ("1 << 4 == 16 && (6 & 3) == 2", True),
    ("(5 ^ 1) == 4 && (4 | 1) == 5 && ~0 == -1", True), ("!0 && !!2", True),
    ("0 || 0", False), ("1 ? 0 : 1", False), ("0 && 1 / 0", True), ("UNDEFINED_NAME", False),
    ("defined RSL_BRIDGE", True), ("defined(NOPE) || RSL_BRIDGE >= 1", True),
    ("3 >= 3 && 2 <= 1", False), ("1 != 1", False),
])
def test_if_expressions(expr: str, value: bool) -> None:
    res, rep = run(f"#if {expr}\nyes\n#else\nno\n#endif\n".replace("0 && 1 / 0", "!(0 && 1 / 0)"))
    assert not rep.items, [render_text(d, res.smap) for d in rep.items]
    assert res.text.split() == (["yes"] if value else ["no"])


def test_if_elif_else_chain_and_nesting() -> None:
    src = ("#define MODE 2\n"
           "#if MODE == 1\none\n#elif MODE == 2\ntwo\n#if 0\n#bogus\n#else\nnested\n#endif\n"
           "#elif MODE == 2\nnever\n#else\nother\n#endif\n"
           "#ifdef MODE\nd\n#endif\n#ifndef MODE\nnd\n#endif\n")
    res, rep = run(src)
    assert not rep.items
    assert res.text.split() == ["two", "nested", "d"]
    assert res.text.count("\n") == src.count("\n")  # directive and skipped lines kept


def test_conditional_errors_are_reported_and_recovered() -> None:
    src = ("#else\n#endif\n#elif 1\n#if 1\n#else\n#else\n#elif 1\n#endif\n"
           "#if 1 +\n#endif\n#if 1 / 0\n#endif\n#ifdef\n#endif\n#if \"s\"\n#endif\n#if 1\n")
    res, rep = run(src)
    assert codes(rep) == ["E1005", "E1005", "E1005", "E1015", "E1015", "E1011", "E1011",
                          "E1017", "E1011", "E1006"]
    assert rep.items[6].message == "cannot evaluate #if expression: division by zero"
    assert rendered(rep, res, "E1006") == "\n".join([
        "t.sl:17:1: error[E1006]: unterminated #if: no matching #endif",
        "  --> t.sl:17:1",
        "   |",
        "17 | #if 1",
        "   | ^^^^^",
    ])


def test_unterminated_if_in_include_is_reported_there(tmp_path: Path) -> None:
    write(tmp_path / "h.h", "#ifdef X\n")
    res, rep = run_file(write(tmp_path / "m.sl", '#include "h.h"\nbody\n'))
    assert codes(rep) == ["E1006"]
    assert render_text(rep.items[0], res.smap).startswith(f"{tmp_path / 'h.h'}:1:1:")
    assert "body" in res.text  # the main file's state is not affected


# --- other directives ---------------------------------------------------------------------


def test_unknown_directive_pragma_error_and_warning() -> None:
    src = "#pragma optimize 3\n#error stop here // why\n#frobnicate\n#warning careful\n#\n"
    res, rep = run(src)
    assert codes(rep) == ["W1001", "E1007", "E1004", "W1003"]
    assert rendered(rep, res, "W1001") == "\n".join([
        "t.sl:1:1: warning[W1001]: #pragma ignored: 'optimize 3'",
        " --> t.sl:1:1",
        "  |",
        "1 | #pragma optimize 3",
        "  | ^^^^^^^^^^^^^^^^^^",
    ])
    assert rendered(rep, res, "E1007") == "\n".join([
        "t.sl:2:1: error[E1007]: #error stop here",
        " --> t.sl:2:1",
        "  |",
        "2 | #error stop here // why",
        "  | ^^^^^^^^^^^^^^^^",
    ])
    assert rendered(rep, res, "E1004").splitlines()[0] == (
        "t.sl:3:2: error[E1004]: unknown preprocessor directive '#frobnicate'")
    assert res.text == "\n" * 5


def test_directive_in_block_comment_or_continued_line_is_text() -> None:
    src = "/*\n#error no\n*/\nx = 1 \\\n#error no\n"
    res, rep = run(src)
    assert not rep.items and res.text == src


def test_line_directive_changes_reported_positions() -> None:
    src = "a\n#line 100 \"gen.sl\"\nb\nint n = __LINE__; string f = __FILE__;\n#line 7\nc\n"
    res, rep = run(src)
    assert not rep.items
    assert where(res, "a") == ("t.sl", 1, 1)
    assert where(res, "b") == ("gen.sl", 100, 1)
    assert where(res, "c") == ("gen.sl", 7, 1)
    assert 'int n = 101; string f = "gen.sl";' in res.text
    diag = rep.report("E2001", span=Span(res.text.index("b"), res.text.index("b") + 1),
                      char="b")
    assert render_text(diag, res.smap) == "\n".join([
        "gen.sl:100:1: error[E2001]: unexpected character 'b'",
        "   --> gen.sl:100:1",
        "    |",
        "100 | b",
        "    | ^",
    ])


def test_line_directive_back_to_an_earlier_number_and_errors() -> None:
    res, rep = run("\n\n\n#line 1\nx\n#line 0\n#line abc\n#line 5 file\n#line 5 \"f\" x\n")
    assert where(res, "x") == ("t.sl", 1, 1)
    assert codes(rep) == ["E1012"] * 4


# --- #include ---------------------------------------------------------------------------


def test_include_search_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for folder in ("src", "inc1", "inc2", "env"):
        write(tmp_path / folder / "which.h", f"from_{folder}\n")
        write(tmp_path / folder / f"only_{folder}.h", f"only_{folder}\n")
    monkeypatch.setenv("RSL_INCLUDE_PATH", str(tmp_path / "env"))
    main = write(tmp_path / "src" / "m.sl",
                 '#include "which.h"\n#include <which.h>\n#include <only_inc2.h>\n'
                 '#include "only_env.h"\n#include <only_src.h>\n')
    res, rep = run_file(main, include_dirs=[tmp_path / "inc1", tmp_path / "inc2"])
    assert res.text.split() == ["from_src", "from_inc1", "only_inc2", "only_env"]
    assert codes(rep) == ["E1001"]  # <...> does not search the including file's folder
    assert res.includes == [str(tmp_path / p) for p in (
        "src/which.h", "inc1/which.h", "inc2/only_inc2.h", "env/only_env.h")]
    assert [f.name for f in res.files][0] == "m.sl" and len(res.files) == 5


def test_nested_include_is_relative_to_its_own_folder(tmp_path: Path) -> None:
    write(tmp_path / "lib" / "a.h", '#include "b.h"\nfloat a;\n')
    write(tmp_path / "lib" / "b.h", "float b;\n")
    res, rep = run_file(write(tmp_path / "m.sl", "#include <a.h>\nx\n"),
                        include_dirs=[tmp_path / "lib"])
    assert not rep.items
    assert res.text.split() == ["float", "b;", "float", "a;", "x"]
    assert where(res, "float a") == (str(tmp_path / "lib" / "a.h"), 2, 1)
    assert where(res, "x") == ("m.sl", 2, 1)


def test_missing_include_renders_with_caret_and_searched_folders(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RSL_INCLUDE_PATH", str(tmp_path / "env") + ":" + "")
    main = write(tmp_path / "m.sl", 'surface s()\n{\n#include "missing.h"\n}\n')
    res, rep = run_file(main, include_dirs=[tmp_path / "inc"])
    assert codes(rep) == ["E1001"]
    assert render_text(rep.items[0], res.smap) == "\n".join([
        "m.sl:3:10: error[E1001]: include file 'missing.h' not found",
        " --> m.sl:3:10",
        "  |",
        '3 | #include "missing.h"',
        "  |          ^^^^^^^^^^^",
        f"  = help: searched: {tmp_path}, {tmp_path / 'inc'}, {tmp_path / 'env'}",
    ])
    assert res.text == "surface s()\n{\n\n}\n"


def test_a_missing_prman_standard_header_says_what_it_is_and_which_names_it_held(
        tmp_path: Path) -> None:
    """A class including PRMan's stdrsl headers: rsl_bridge does not ship them, and the
    diagnostic says so, naming the stdrsl names the file uses."""
    main = write(tmp_path / "shiny.sl", '#include "stdrsl/ShadingContext.h"\n'
                 "class shiny() {\n    stdrsl_ShadingContext m_ctx;\n"
                 "    stdrsl_Lambert m_diffuse;\n"
                 "    public void surface(output color Ci, Oi) { Ci = 1; }\n}\n")
    res, rep = run_file(main)
    assert codes(rep) == ["E1001"]
    text = render_text(rep.items[0], res.smap)
    assert text.startswith("shiny.sl:1:10: error[E1001]: include file "
                           "'stdrsl/ShadingContext.h' not found")
    assert "one of PRMan's standard RSL headers" in text and "does not ship" in text
    assert "uses its names stdrsl_Lambert, stdrsl_ShadingContext;" in text
    write(tmp_path / "plain.sl", '#include "stdrsl/Lambert.h"\nsurface s() { Ci = 1; }\n')
    res, rep = run_file(tmp_path / "plain.sl")
    assert "uses none of its stdrsl_* names" in render_text(rep.items[0], res.smap)


def test_main_file_pragma_once_stops_it_including_itself(tmp_path: Path) -> None:
    """The main file's own key (its real path, made only when an #include or #pragma once
    needs it) is the one its #pragma once records."""
    res, rep = run_file(write(tmp_path / "m.sl", '#pragma once\nM\n#include "m.sl"\nN\n'))
    assert codes(rep) == [] and res.text.split() == ["M", "N"]
    link = tmp_path / "link.sl"  # the same file through another name: still itself
    link.symlink_to(tmp_path / "m.sl")
    res, rep = run_file(write(tmp_path / "n.sl", '#include "link.sl"\n#include "m.sl"\n'))
    assert codes(rep) == [] and res.text.split() == ["M", "N"]


def test_regions_with_many_macros_or_a_name_inside_a_word() -> None:
    """Text is copied without a scan only when no macro's name occurs in it at all: a
    name inside a longer word is not expanded, and with more macros than the quick test
    takes every one is still found."""
    res, rep = run("#define AB 1\nABC AB xAB\n")
    assert not rep.items and res.text.split() == ["ABC", "1", "xAB"]
    defs = "".join(f"#define M{k} {k}\n" for k in range(12))
    res, rep = run(defs + "M0 M11 M5 M\n")
    assert not rep.items and res.text.split() == ["0", "11", "5", "M"]


def test_include_cycle_and_pragma_once(tmp_path: Path) -> None:
    write(tmp_path / "a.h", '#include "b.h"\nA\n')
    write(tmp_path / "b.h", '#include "a.h"\nB\n')
    write(tmp_path / "o.h", "#pragma once\nO\n")
    res, rep = run_file(write(tmp_path / "m.sl", '#include "a.h"\n#include "o.h"\n'
                                                 '#include "o.h"\n#include "m.sl"\n'))
    assert codes(rep) == ["E1002", "E1002"]
    a, b = str(tmp_path / "a.h"), str(tmp_path / "b.h")
    assert rep.items[0].message == (
        f"#include cycle: 'a.h' includes itself through {a} -> {b} -> {a}")
    assert rep.items[1].message == "#include cycle: 'm.sl' includes itself through m.sl -> m.sl"
    assert res.text.split() == ["B", "A", "O"]


def test_include_depth_limit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ppmod, "MAX_INCLUDE_DEPTH", 3)
    for k in range(6):
        write(tmp_path / f"h{k}.h", f'#include "h{k + 1}.h"\nH{k}\n')
    _, rep = run_file(write(tmp_path / "m.sl", '#include "h0.h"\n'))
    assert codes(rep) == ["E1013"]
    assert rep.items[0].message == "#include nested too deeply (more than 3 levels)"


def test_unreadable_include_is_a_diagnostic(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    write(tmp_path / "bad.h", "x\n")
    main = write(tmp_path / "m.sl", '#include "bad.h"\nok\n')
    real_read = SourceFile.read.__func__  # type: ignore[attr-defined]

    def fake_read(cls: type[SourceFile], path: Path, name: str | None = None) -> SourceFile:
        if Path(path).name == "bad.h":
            raise PermissionError(13, "Permission denied")
        return real_read(cls, path, name)

    monkeypatch.setattr(SourceFile, "read", classmethod(fake_read))
    res, rep = run_file(main)
    assert codes(rep) == ["E1014"]
    assert rep.items[0].message == "cannot read include file 'bad.h': Permission denied"
    assert "ok" in res.text


def test_malformed_and_computed_includes(tmp_path: Path) -> None:
    write(tmp_path / "x.h", "X_INCLUDED\n")
    src = ('#define HDR "x.h"\n#include HDR\n#include x.h\n#include ""\n#include\n'
           f'#include "{"n" * 5000}.h"\n#include "{tmp_path / "x.h"}"\n')
    res, rep = run_file(write(tmp_path / "m.sl", src))
    assert res.text.split() == ["X_INCLUDED", "X_INCLUDED"]
    assert codes(rep) == ["E1003"] * 3 + ["E1001"]


def test_crlf_and_latin1_files(tmp_path: Path) -> None:
    write(tmp_path / "l1.h", "// caf\xe9\r\nfloat l1;\r\n".encode("latin-1"))
    main = write(tmp_path / "m.sl",
                 b'#define K 2\r\n#include "l1.h"\r\n/* \xe9 */ x = K;\r\ny;\r\n')
    res, rep = run_file(main)
    assert not rep.items
    assert "\r" not in res.text and "// caf\xe9\nfloat l1;" in res.text
    assert where(res, "float l1") == (str(tmp_path / "l1.h"), 2, 1)
    assert where(res, "y;") == ("m.sl", 4, 1)
    assert where(res, "2;") == ("m.sl", 3, 13)


# --- diagnostics in expansions, errors in macros ----------------------------------------


def test_diagnostic_inside_expansion_points_at_the_macro_use() -> None:
    res, _ = run("#define BAD(x) (x @ 1)\nsurface s() {\n  Ci = BAD(Cs);\n}\n")
    at = res.text.index("@")
    rep = Reporter()
    diag = rep.report("E2001", span=Span(at, at + 1), char="@")
    assert render_text(diag, res.smap) == "\n".join([
        "t.sl:3:8: error[E2001]: unexpected character '@'",
        " --> t.sl:3:8",
        "  |",
        "3 |   Ci = BAD(Cs);",
        "  |        ^^^^^^^",
        "  = note: in expansion of macro 'BAD'",
    ])
    assert where(res, "}") == ("t.sl", 4, 1)


def test_macro_use_errors() -> None:
    src = ("#define F(a, b) a\n#define G(...) x\nF(1); F(1, 2, 3); G(); F(1,\n2\n"
           "#define\n#define 3 x\n#define defined 1\n#define H(a, a) a\n#define I(a b) a\n"
           "#define J(a\n#define K(a) #b\n#define L ## x\n")
    _, rep = run(src)
    assert codes(rep) == ["E1009", "E1009", "E1010"] + ["E1008"] * 8
    assert rep.items[0].message == "macro 'F' expects 2 argument(s), got 1"
    assert [d.args["reason"] for d in rep.items[3:]] == [
        "missing macro name", "the macro name must be an identifier",
        "'defined' cannot be a macro name", "duplicate parameter 'a'",
        "unexpected 'b' in the parameter list", "missing ')' after the parameter list",
        "'#' is not followed by a macro parameter",
        "'##' cannot appear at either end of a macro body"]


def test_runaway_expansion_is_cut_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ppmod, "MAX_EXPANSION_TOKENS", 1000)
    defs = "".join(f"#define A{k} A{k + 1} A{k + 1}\n" for k in range(20))
    res, rep = run(defs + "A0;\n")
    assert codes(rep) == ["E1016"]
    assert res.text.endswith("A0;\n")


def test_undef_without_name_and_several_errors_in_one_run() -> None:
    _, rep = run("#undef\n#error one\n#include <nope.h>\n#bad\n#if\n#endif\n")
    assert codes(rep) == ["E1017", "E1007", "E1001", "E1004", "E1011"]


@pytest.mark.parametrize("src", [
    "#", "#if", "#if (((((", "#define F(", "#define F(x) x\nF(", "#include <", '#line 1 "',
    "#if " + "(" * 5000 + "1" + ")" * 5000 + "\n#endif", "/* unterminated\n#define X",
    '"unterminated\n#define X 1\nX', "#define A(x) A(x)\nA(A(A(1)))", "\\", "#elif\n#else",
    "#define S(x) #x\nS(\"\\\\\")", "#if 1.5.3\n#endif", "#if 1 ? 2\n#endif",
    "#define F(x) x\n#if F(\n#endif", "#if ~1.5\n#endif", "#if 1 << 99\n#endif",
])
def test_broken_input_never_raises(src: str) -> None:
    res, _ = run(src)
    assert isinstance(res.text, str)
    res.smap.locate(len(res.text))

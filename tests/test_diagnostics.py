"""Diagnostics: the full caret text of semantic errors (docs/design.md: 'FILE:LINE:COL:
error[CODE]: message', the source line, a caret line), the JSON form, and the registry of
codes (rsl_bridge/diagnostics/codes.py): every code unique, well formed and triggered by
at least one test under tests/.
"""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

from rsl_bridge.diagnostics import codes as C
from rsl_bridge.diagnostics.render import render_all_text, render_json, to_dict
from rsl_bridge.pipeline import FrontEnd, front_end_text

TESTS = Path(__file__).parent
SEED = TESTS / "seed"


def front(text: str, name: str = "t.sl") -> FrontEnd:
    return front_end_text(text, name)


def text_of(text: str, name: str = "t.sl") -> str:
    fe = front(text, name)
    return render_all_text(fe.diagnostics, fe.smap)


# --------------------------------------------------------------------------- caret text


WARD_C1 = """\
ward_c1.sl:16:14: warning[W3001]: function 'LocIllumWardAnisotropic' reads the global 'P' \
without declaring it extern
  --> ward_c1.sl:16:14
   |
16 | illuminance (P, N, PI/2)
   |              ^
   = help: add `extern point P;` to the function body

ward_c1.sl:25:14: error[E3001]: use of undeclared identifier 'C1'
  --> ward_c1.sl:25:14
   |
25 |         C += C1 * ( cos_theta_i * rho);
   |              ^^
   = help: did you mean 'Cl'?

1 error, 1 warning generated."""


def test_seed_ward_C1_full_text() -> None:
    source = (SEED / "errors" / "ward_c1.sl").read_text()
    assert text_of(source, "ward_c1.sl") == WARD_C1


def test_unknown_space_full_text() -> None:
    src = 'surface s()\n{\n    color c = color "hsx" (0, 0, 0);\n}\n'
    assert text_of(src) == """\
t.sl:3:21: error[E3020]: unknown space 'hsx' for color
 --> t.sl:3:21
  |
3 |     color c = color "hsx" (0, 0, 0);
  |                     ^^^^^
  = help: known spaces: rgb, hsv, hsl, YIQ, xyz, XYZ, xyY

1 error generated."""


def test_uniform_under_varying_control_full_text() -> None:
    src = "surface s(float Kd = 1)\n{\n    if (s > 0.5)\n        Kd = 2;\n}\n"
    assert text_of(src) == """\
t.sl:4:9: error[E3009]: a varying value cannot be assigned to uniform 'Kd'
 --> t.sl:4:9
  |
4 |         Kd = 2;
  |         ^^
  = help: the assignment sits under varying control flow (a condition that differs \
between points); declare 'Kd' varying

1 error generated."""


def test_wrong_overload_full_text() -> None:
    src = 'surface s()\n{\n    float a = smoothstep("a", 1, 2);\n}\n'
    assert text_of(src) == """\
t.sl:3:15: error[E3004]: no overload of 'smoothstep' takes (string, float, float)
 --> t.sl:3:15
  |
3 |     float a = smoothstep("a", 1, 2);
  |               ^^^^^^^^^^
  = help: candidates: float smoothstep(float, float, float); color smoothstep(color, \
color, color)

1 error generated."""


def test_several_errors_in_order_full_text() -> None:
    src = ("surface s()\n{\n    float i;\n    break;\n"
           "    for (i = 0; i < 2; i += 1)\n        continue 2;\n"
           '    color c = P;\n}\n')
    assert text_of(src) == """\
t.sl:4:5: error[E3013]: 'break' used outside a loop
 --> t.sl:4:5
  |
4 |     break;
  |     ^^^^^^

t.sl:6:9: error[E3014]: break/continue level 2 exceeds the 1 enclosing loop(s)
 --> t.sl:6:9
  |
6 |         continue 2;
  |         ^^^^^^^^^^^

t.sl:7:15: error[E3005]: cannot convert point to color
 --> t.sl:7:15
  |
7 |     color c = P;
  |               ^

3 errors generated."""


def test_enclosing_variable_and_extern_type_full_text() -> None:
    src = ("float outer(float x)\n{\n    float k = 2;\n"
           "    float inner(float y) { return y * k; }\n"
           "    float again(float y) { extern color k; return y; }\n"
           "    return inner(x) + again(x);\n}\n")
    assert text_of(src) == """\
t.sl:4:39: error[E3001]: use of undeclared identifier 'k'
 --> t.sl:4:39
  |
4 |     float inner(float y) { return y * k; }
  |                                       ^
  = help: 'k' belongs to an enclosing scope; add `extern float k;` to the function body \
to use it

t.sl:5:41: error[E3025]: extern 'k' is declared color, but the variable is float
 --> t.sl:5:41
  |
5 |     float again(float y) { extern color k; return y; }
  |                                         ^
  = help: declare it `extern float k;`

2 errors generated."""


def test_error_inside_a_macro_expansion_full_text() -> None:
    src = ('#define SCALE(x) ((x) * "two")\n'
           "surface s()\n{\n    float a = SCALE(1);\n}\n")
    assert text_of(src) == """\
t.sl:4:15: error[E3006]: operator '*' cannot be applied to float and string
 --> t.sl:4:15
  |
4 |     float a = SCALE(1);
  |               ^^^^^^^^
  = note: in expansion of macro 'SCALE'

1 error generated."""


def test_undeclared_name_from_an_object_like_macro_full_text() -> None:
    src = "#define LIGHT C1\nsurface s()\n{\n    color c = LIGHT;\n}\n"
    assert text_of(src) == """\
t.sl:4:15: error[E3001]: use of undeclared identifier 'C1'
 --> t.sl:4:15
  |
4 |     color c = LIGHT;
  |               ^^^^^
  = note: in expansion of macro 'LIGHT'
  = help: did you mean 'Cl'?

1 error generated."""


def test_warning_only_full_text() -> None:
    src = "surface s()\n{\n    normalize(N);\n}\n"
    assert text_of(src) == """\
t.sl:3:5: warning[W3003]: the result of 'normalize' is not used
 --> t.sl:3:5
  |
3 |     normalize(N);
  |     ^^^^^^^^^^^^

1 warning generated."""
    assert front(src).ok


def test_clean_input_renders_nothing() -> None:
    assert text_of("surface s()\n{\n    Ci = Cs;\n}\n") == ""


# --------------------------------------------------------------------------- JSON


def test_json_fields_of_the_seed_ward_C1() -> None:
    fe = front((SEED / "errors" / "ward_c1.sl").read_text(), "ward_c1.sl")
    data = json.loads(render_json(fe.diagnostics, fe.smap))
    assert data == {"diagnostics": [
        {
            "code": "W3001",
            "severity": "warning",
            "message": "function 'LocIllumWardAnisotropic' reads the global 'P' without "
                       "declaring it extern",
            "help": "add `extern point P;` to the function body",
            "file": "ward_c1.sl",
            "line": 16,
            "column": 14,
            "length": 1,
            "macro": None,
            "notes": [],
        },
        {
            "code": "E3001",
            "severity": "error",
            "message": "use of undeclared identifier 'C1'",
            "help": "did you mean 'Cl'?",
            "file": "ward_c1.sl",
            "line": 25,
            "column": 14,
            "length": 2,
            "macro": None,
            "notes": [],
        },
    ]}


def test_json_names_the_macro_and_keeps_a_missing_help_null() -> None:
    src = ('#define SCALE(x) ((x) * "two")\n'
           "surface s()\n{\n    float a = SCALE(1);\n}\n")
    fe = front(src)
    (d,) = json.loads(render_json(fe.diagnostics, fe.smap))["diagnostics"]
    assert d == {
        "code": "E3006",
        "severity": "error",
        "message": "operator '*' cannot be applied to float and string",
        "help": None,
        "file": "t.sl",
        "line": 4,
        "column": 15,
        "length": 8,
        "macro": "SCALE",
        "notes": [],
    }
    assert to_dict(fe.diagnostics[0], fe.smap) == d


def test_json_of_no_diagnostics() -> None:
    fe = front("surface s()\n{\n    Ci = Cs;\n}\n")
    assert json.loads(render_json(fe.diagnostics, fe.smap)) == {"diagnostics": []}


# --------------------------------------------------------------------------- the registry

# Codes of other stages (driver E0xxx, back end E4xxx/W4xxx, reference E5xxx/W5xxx) that
# no test triggers yet: their owners have been told. Listed so that the coverage test
# below still fails on any NEW untested code; remove a code from here once a test under
# tests/ triggers it (the test warns about entries that have become stale).
# pending-codes: begin
PENDING_CODES: frozenset[str] = frozenset()
# pending-codes: end

CODE_RE = re.compile(r"\b[EW]\d{4}\b")
BANDS = {"0": "driver", "1": "preprocessor", "2": "syntax", "3": "semantic",
         "4": "back end", "5": "reference"}


def _codes_in_tests() -> dict[str, list[str]]:
    """Code -> the test files whose source names it (this file without its pending list)."""
    found: dict[str, list[str]] = {}
    for path in sorted(TESTS.rglob("*.py")):
        text = path.read_text(encoding="utf-8", errors="replace")
        if path.resolve() == Path(__file__).resolve():
            text = re.sub(r"# pending-codes: begin.*?# pending-codes: end", "", text,
                          flags=re.S)
        for code in set(CODE_RE.findall(text)):
            found.setdefault(code, []).append(str(path.relative_to(TESTS)))
    return found


def test_registry_codes_are_unique_and_well_formed() -> None:
    listed = [c.code for c in C._CODES]
    dupes = sorted({c for c in listed if listed.count(c) > 1})
    assert not dupes, f"duplicate codes: {dupes}"
    assert len(C.REGISTRY) == len(listed)
    for code, entry in C.REGISTRY.items():
        assert re.fullmatch(r"[EW][0-5]\d{3}", code), code
        assert entry.code == code
        assert entry.is_error == code.startswith("E")
        assert entry.template.strip(), code
        assert C.lookup(code) is entry


def test_every_code_is_triggered_by_a_test() -> None:
    found = _codes_in_tests()
    untested = sorted(c for c in C.REGISTRY if c not in found and c not in PENDING_CODES)
    assert not untested, (
        "codes no test under tests/ names: "
        + ", ".join(f"{c} ({BANDS[c[1]]}: {C.REGISTRY[c].template!r})" for c in untested)
    )
    unknown = sorted(PENDING_CODES - set(C.REGISTRY))
    assert not unknown, f"PENDING_CODES lists codes that are not registered: {unknown}"
    stale = sorted(c for c in PENDING_CODES if c in found)
    if stale:
        warnings.warn(f"PENDING_CODES entries now tested (remove them): {stale}",
                      stacklevel=1)


def test_semantic_band_has_no_pending_codes() -> None:
    # every E3xxx/W3xxx code is produced by the checker and tested in test_sema.py
    assert not {c for c in PENDING_CODES if c[1] == "3"}
    sema_tests = (TESTS / "test_sema.py").read_text()
    missing = sorted(c for c in C.REGISTRY if c[1] == "3" and c not in sema_tests)
    assert not missing, f"semantic codes without a test in test_sema.py: {missing}"


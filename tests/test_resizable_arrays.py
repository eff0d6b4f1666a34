"""RSL 2.0 resizable arrays (``T a[]``, resize, reserve, push, pop, arraylength) with the
stated bound of ``sema.types.RESIZABLE_BOUND`` (64) elements in both back ends: hand
values in the reference, the bound, what is refused, and Cycles against the reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import compile_osl, translate_text
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.reference.images import evaluate_scene
from rsl_bridge.reference.machine import EvalError
from rsl_bridge.scenes import get_scene, shade_scene
from rsl_bridge.sema.types import RESIZABLE_BOUND

STACK = """\
surface stack(float extra = 70)
{
    float a[] = {0.1, 0.2};
    push(a, 0.3);
    resize(a, 4);
    a[3] = s;
    float last = pop(a);
    float i, sum = 0;
    for (i = 0; i < arraylength(a); i += 1)
        sum += a[i];
    float big[];
    for (i = 0; i < extra; i += 1)
        push(big, i);
    string names[] = {"a"};
    push(names, "b");
    float e = pop(names) == "b" ? 1 : 0;
    float none[];
    float z = pop(none) + arraylength(none);
    Ci = color(sum + z, last, arraylength(a) / 10 + arraylength(big) / 1000 + e * 0.5);
    Oi = 1;
}
"""


def test_reference_values_by_hand() -> None:
    tr = translate_text(STACK, "stack.sl")
    assert tr.ok, [d.message for d in tr.diagnostics]
    rep = Reporter()
    img = evaluate_scene(tr, "plane", 16, reporter=rep)
    hit = img["hit"]
    s = shade_scene(get_scene("plane"), 16, 16)["s"][hit]  # the ray caster's s
    # {0.1, 0.2} + push 0.3, resize to 4 (a zero), a[3] = s, pop -> s: sum 0.6, length 3;
    # big holds 64 of the 70 pushes; "b" popped back; popping an empty array gives 0
    expected = np.stack([np.full_like(s, 0.6), s, np.full_like(s, 0.3 + 0.064 + 0.5)], -1)
    assert np.allclose(img["Ci"][hit], expected, atol=1e-12)
    assert np.ptp(s) > 0.5
    (w,) = [d for d in rep.items if d.code == "W5007"]
    assert "'big'" in w.message and str(RESIZABLE_BOUND) in w.message


def test_osl_holds_the_bound_and_a_length() -> None:
    tr = translate_text(STACK, "stack.sl")
    assert f"float a[{RESIZABLE_BOUND}] = {{0.1, 0.2}};" in tr.osl
    assert "int rsl_len_a = 2;" in tr.osl and "string names[64]" in tr.osl
    assert compile_osl(tr).ok


@pytest.mark.parametrize(("text", "code"), [
    ("float a[] = {1};\nfloat b[] = {2};\na = b;", "E4001"),  # whole-array assignment
    ("float a[] = {1};\nfloat b[] = a;", "E4001"),
])
def test_what_the_writer_refuses(text: str, code: str) -> None:
    tr = translate_text(f"surface r()\n{{\n{text}\nCi = 0;\n}}\n", "r.sl")
    assert [d.code for d in tr.diagnostics if d.is_error] == [code]


def test_resizing_in_a_narrower_varying_branch_is_refused_by_the_reference() -> None:
    text = ("surface r()\n{\n    float a[] = {1};\n    if (s > 0.5)\n        push(a, 2);\n"
            "    Ci = arraylength(a);\n}\n")
    tr = translate_text(text, "r.sl")
    assert tr.ok  # OSL runs each lane on its own
    with pytest.raises(EvalError) as info:
        evaluate_scene(tr, "plane", 8)
    (d,) = info.value.diagnostics
    assert d.code == "E5002" and "varying condition" in d.message and d.where[1] == 5
    # declared inside the same branch: every lane that holds it resizes it
    inner = ("surface r()\n{\n    float k = 0;\n    if (s > 0.5) {\n        float a[] = {1};\n"
             "        push(a, 2);\n        k = arraylength(a);\n    }\n    Ci = k;\n}\n")
    img = evaluate_scene(translate_text(inner, "r.sl"), "plane", 16)
    hit = img["hit"]
    assert set(np.unique(img["Ci"][hit][:, 0])) == {0.0, 2.0}


@pytest.mark.bpy
def test_cycles_matches_the_reference(tmp_path: Path) -> None:
    from rsl_bridge.compare import compare

    src = tmp_path / "stack.sl"
    src.write_text(STACK)
    cmp = compare(src, "plane", "exact", 1, 32, out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    assert np.ptp(cmp.cycles[..., 1]) > 0.3

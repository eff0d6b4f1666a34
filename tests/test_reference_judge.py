"""How compare judges (reference/judge.py): the relative form of the tolerance for large
values, edge pixels (a threshold that rounding decides), float32 overflow pixels, and
that a failed ``compare`` run leaves no earlier verdict behind."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rsl_bridge.reference import judge as J


def test_tolerance_is_relative_above_one() -> None:
    ref = np.full((10, 10, 3), 1e30)
    cyc = ref * (1 + 1e-7)  # agrees to float32 precision
    assert J.metrics(cyc, ref)["passes"]
    assert not J.metrics(ref * (1 + 0.02), ref)["passes"]
    small = np.full((10, 10, 3), 0.5)
    assert not J.metrics(small + 0.02, small)["passes"]  # absolute below 1


def test_large_values_are_not_edge_pixels_for_their_rounding() -> None:
    ref64 = np.full((4, 4, 3), 3e30)
    ref32 = ref64 * (1 + 6e-8)  # float32's rounding of the same value
    got = J.judge(ref32, ref64, [ref32, ref64])
    assert not got.edge.any() and J.metrics(ref32, ref64, diff=got.diff)["passes"]


def test_edge_pixels_are_judged_against_the_nearest_reference() -> None:
    ref64 = np.zeros((4, 4, 3))
    ref32 = ref64.copy()
    ref32[1, 2] = 1.0  # the float32 evaluation's threshold fell the other way
    cyc = ref32.copy()
    cyc[3, 3] = 0.5  # a real difference elsewhere
    got = J.judge(cyc, ref64, [ref32, ref64.copy()])
    assert got.edge.sum() == 1 and got.edge[1, 2] and not got.unmatched.any()
    assert got.diff[1, 2].max() == 0 and got.diff[3, 3].max() == 0.5
    rep = got.report()
    assert rep["edge_pixels"] == 1 and rep["edge_pixels_unmatched"] == 0
    cyc[1, 2] = 0.5  # neither reference: counted as unmatched
    assert J.judge(cyc, ref64, [ref32, ref64]).report()["edge_pixels_unmatched"] == 1


def test_overflow_pixels_are_named() -> None:
    ref64 = np.full((3, 5, 3), 0.7)
    ref32 = ref64.copy()
    ref32[2, 4] = 0.0  # float32 overflowed: black, as Cycles writes it
    bad = np.zeros((3, 5), bool)
    bad[2, 4] = True
    got = J.judge(ref32, ref64, [ref32, ref64], bad)
    rep = got.report()
    assert rep["float32_overflow_pixels"] == 1 and rep["float32_overflow_examples"] == [[2, 4]]
    assert rep["edge_pixels"] == 0 and J.metrics(ref32, ref64, diff=got.diff)["passes"]


def test_the_float32_machine_reports_overflow() -> None:
    from rsl_bridge.api import translate_text
    from rsl_bridge.reference.images import evaluate_image
    from rsl_bridge.scenes import shade_points

    tr = translate_text("surface o() { Ci = color(1e20 * s * 1e20 * s / 1e38, 0, 1); }",
                        "o.sl")
    pts = shade_points("plane", 16)
    hit = pts["hit"]
    f64 = evaluate_image(tr.shader, [], pts)
    f32 = evaluate_image(tr.shader, [], pts, dtype=np.float32)
    assert not f64["nonfinite"].any() and f64["Ci"][hit][:, 0].max() > 1
    # the overflowed channel becomes 0, the others stay: what Cycles writes (measured)
    assert f32["nonfinite"][hit].all() and f32["Ci"][hit][:, 0].max() == 0.0
    assert np.all(f32["Ci"][hit][:, 2] == 1.0)


def test_a_failed_compare_removes_the_old_report(tmp_path: Path, capsys) -> None:
    from rsl_bridge.commands import rsl_bridge_main

    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text('{"passes": true}\n')
    (out / "compare.png").write_bytes(b"old")
    bad = tmp_path / "bad.sl"
    bad.write_text("surface bad() { Ci = undeclared; }\n")
    assert rsl_bridge_main(["compare", str(bad), "-o", str(out)]) == 1
    assert "E3001" in capsys.readouterr().err
    assert not (out / "report.json").exists() and not (out / "compare.png").exists()


def test_compare_refuses_a_displacement_shader(tmp_path: Path, capsys) -> None:
    """A displacement shader has no picture of its own to compare (Cycles shades the
    displaced mesh grey): E5002 before anything renders."""
    from rsl_bridge.commands import rsl_bridge_main

    shader = Path(__file__).parent / "shaders" / "bumpy.sl"
    assert rsl_bridge_main(["compare", str(shader), "-o", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "error[E5002]" in err and "displacement" in err
    assert not (tmp_path / "render").exists()

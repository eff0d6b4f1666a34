"""Physical mode's fitted closures (osl/fits.py, written by scripts/fit_closures.py):
RSL specular() as a Beckmann lobe with a fitted roughness and weight times the view
factor N.V / G1(V), the seed's Oren-Nayar as Cycles' oren_nayar with a fitted sigma and
weight. Real Cycles renders (1 spp, pixel-centre filter: a point light on the convex
sphere is then sampled exactly, so what is left is the model's error) against the
reference evaluator; the mapping used before the fit fails the same bounds."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file
from rsl_bridge.compare import compare, metrics
from rsl_bridge.osl import physical
from rsl_bridge.osl.fits import FITS

SEED = Path(__file__).parent / "seed"
SIZE = 64


def test_the_fitted_tables_are_sound() -> None:
    for kind, table in FITS.items():
        rs = table["roughness"]
        assert rs == sorted(rs) and len(set(rs)) == len(rs), kind
        assert len(table["parameter"]) == len(rs) == len(table["weight"])
        assert all(0 <= p <= 1 and w > 0 for p, w in zip(table["parameter"], table["weight"],
                                                        strict=True)), kind
        # the fit never leaves more error than the mapping it replaced, on its pictures
        assert all(a <= b + 1e-9 for a, b in zip(table["rmse"], table["rmse_before"],
                                                 strict=True)), kind


def test_the_translation_uses_the_fitted_closures() -> None:
    tr = translate_file(SEED / "plastic.sl", Options(mode="physical"))
    assert tr.ok and tr.osl is not None
    assert 'microfacet("beckmann", Nf, rsl_fit_specular_beckmann_parameter(roughness)' in tr.osl
    assert "float rsl_fit_beckmann_view(float a, vector N, vector V)" in tr.osl
    on = translate_file(SEED / "orennayar.sl", Options(mode="physical"))
    assert on.ok and on.osl is not None and "oren_nayar(" in on.osl
    assert "rsl_fit_oren_nayar_parameter(" in on.osl


def _before_fit(osl: str) -> str:
    """The same shader with the closures the translation wrote before the fit: GGX with
    alpha = sqrt(2/(n+2)) and weight 4 alpha^2 (physical._microfacet), Cycles' Oren-Nayar
    with sigma = roughness and weight 1."""
    spec = re.compile(r'rsl_fit_specular_beckmann_weight\((\w+)\) \* rsl_fit_beckmann_view'
                      r'\(rsl_fit_specular_beckmann_parameter\(\w+\), (\w+), (\w+)\) \* '
                      r'microfacet\("beckmann", \w+, rsl_fit_specular_beckmann_parameter\(\w+\)'
                      r', 0\.0, 0\)')
    out = spec.sub(lambda m: physical._microfacet("specular", [m[2], m[3], m[1]]), osl)
    on = re.compile(r"rsl_fit_oren_nayar_weight\((\w+)\) \* oren_nayar\((\w+), "
                    r"rsl_fit_oren_nayar_parameter\(\w+\)\)")
    return on.sub(lambda m: f"oren_nayar({m[2]}, {m[1]})", out)


def _fitted_and_before(shader: Path, tmp: Path) -> tuple[float, float]:
    """Physical mode's RMSE against the reference: as translated, and with the
    closures of before the fit put back into the same OSL."""
    from rsl_bridge.blender.client import render_subprocess

    cmp = compare(shader, "sphere", "physical", 1, SIZE, out_dir=tmp / "fitted")
    tr = translate_file(shader, Options(mode="physical"))
    assert tr.osl is not None
    before = _before_fit(tr.osl)
    assert before != tr.osl, "the fitted closures were not found in the translation"
    got = render_subprocess(before, "sphere", tr.rig, resolution=SIZE, samples=1,
                            out_dir=tmp / "before", passes=False)
    old = metrics(np.asarray(got["combined"], np.float64)[..., :3], cmp.reference)["rmse"]
    return cmp.report["rmse"], old


@pytest.mark.bpy
def test_plastic_physical_error_is_well_under_the_old_mapping(tmp_path: Path) -> None:
    fitted, before = _fitted_and_before(SEED / "plastic.sl", tmp_path)
    # measured (64x64 sphere, default rig): before 0.0203, fitted 0.0046
    assert before > 0.015, before
    assert fitted < 0.008, fitted
    print(f"plastic physical RMSE: before {before:.4f}, fitted {fitted:.4f}")


@pytest.mark.bpy
def test_oren_nayar_physical_error_improves(tmp_path: Path) -> None:
    fitted, before = _fitted_and_before(SEED / "orennayar.sl", tmp_path)
    # measured: before 0.0751, fitted 0.0210
    assert before > 0.05, before
    assert fitted < 0.03, fitted
    print(f"orennayar physical RMSE: before {before:.4f}, fitted {fitted:.4f}")

"""rsl-bridge's commands beyond translation: exit codes, files, progress."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.commands import rsl_bridge_main

SEED = Path(__file__).parent / "seed"


def _png(path: Path) -> np.ndarray:
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    return np.asarray(buf.get_pixels(oiio.FLOAT))


@pytest.mark.bpy
def test_render_writes_a_picture(tmp_path: Path, capsys) -> None:
    out = tmp_path / "ramp.png"
    assert rsl_bridge_main(["render", str(SEED / "ramp.sl"), "--scene", "plane", "--size",
                            "48", "-o", str(out)]) == 0
    img = _png(out)
    assert img.shape == (48, 48, 3) and np.ptp(img) > 0.2
    assert img[..., 1].mean() > img[..., 0].mean()  # the ramp blends towards green


@pytest.mark.bpy
def test_batch_goes_on_past_a_broken_shader(tmp_path: Path, capsys) -> None:
    code = rsl_bridge_main(["batch", str(SEED / "plastic.sl"),
                            str(SEED / "errors" / "matrix_comment.sl"), str(SEED / "lines.sl"),
                            "--size", "32", "-o", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 1
    assert "[1/3]" in err and "[3/3]" in err and "error[E2005]" in err
    assert sorted(p.name for p in (tmp_path / "images").glob("*.png")) == ["lines.png",
                                                                          "plastic.png"]


def test_sizes_and_sample_counts_must_be_positive(tmp_path: Path, capsys) -> None:
    shader = str(SEED / "ramp.sl")
    for command in ("render", "batch"):
        out = str(tmp_path / ("x.png" if command == "render" else "dir"))
        for flag, value in (("--size", "0"), ("--size", "-4"), ("--spp", "-3"),
                            ("--spp", "0"), ("--size", "ten"), ("--timeout", "0")):
            assert rsl_bridge_main([command, shader, flag, value, "-o", out]) == 2
            assert "error[E0003]" in capsys.readouterr().err
    assert rsl_bridge_main(["batch", shader, "--jobs", "0", "-o", str(tmp_path)]) == 2
    assert rsl_bridge_main(["batch", shader, "--frames", "9-2", "-o", str(tmp_path)]) == 2
    assert "empty range" in capsys.readouterr().err
    assert not list(tmp_path.rglob("*.png"))


def test_usage_and_io_errors_exit_2(tmp_path: Path, capsys) -> None:
    assert rsl_bridge_main(["render", str(SEED / "ramp.sl"), "--scene", "moon", "-o",
                            str(tmp_path / "x.png")]) == 2
    assert "unknown scene 'moon'" in capsys.readouterr().err
    assert rsl_bridge_main(["render", str(SEED / "ramp.sl"), "-o", str(tmp_path / "x.jpg")]) == 2
    assert rsl_bridge_main(["compare", str(tmp_path / "none.sl"), "-o", str(tmp_path)]) == 2
    assert "error[E0001]" in capsys.readouterr().err
    assert rsl_bridge_main(["frobnicate"]) == 2
    assert rsl_bridge_main([]) == 2
    assert not list(tmp_path.glob("*.png"))


def test_translate_subcommand_is_rsl2osl(capsys) -> None:
    assert rsl_bridge_main(["translate", "-o", "-", str(SEED / "plastic.sl")]) == 0
    assert "shader plastic(" in capsys.readouterr().out


def test_reference_writes_an_image_without_blender(tmp_path: Path, capsys) -> None:
    out = tmp_path / "band.png"
    assert rsl_bridge_main(["reference", str(SEED / "band.sl"), "--scene", "sphere", "--size",
                            "40", "-o", str(out)]) == 0
    img = _png(out)
    assert img.shape == (40, 40, 3) and img[..., 0].max() > 0.3
    assert rsl_bridge_main(["reference", str(SEED / "errors" / "ward_c1.sl"), "--scene",
                            "sphere", "-o", str(tmp_path / "w.png")]) == 1
    assert not (tmp_path / "w.png").exists()


@pytest.mark.bpy
def test_compare_writes_report_and_picture(tmp_path: Path, capsys) -> None:
    assert rsl_bridge_main(["compare", str(SEED / "disk.sl"), "--scene", "plane", "--size",
                            "32", "-o", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "report.json").read_text())
    for key in ("rmse", "max_abs_error", "psnr", "fraction_over_tolerance",
                "render_seconds", "reference_seconds"):
        assert key in report
    assert report["passes"]
    assert (tmp_path / "compare.png").stat().st_size > 1000


@pytest.mark.bpy
def test_render_stops_at_its_timeout(tmp_path: Path, capsys) -> None:
    spin = tmp_path / "spin.sl"
    spin.write_text("surface spin() { float i = 0; while (1) { i += 1; } Ci = i; }\n")
    out = tmp_path / "spin.png"
    assert rsl_bridge_main(["render", str(spin), "--scene", "plane", "--size", "8",
                            "--timeout", "3", "-o", str(out)]) == 1
    assert "did not finish in 3 s" in capsys.readouterr().err
    assert not out.exists()


def test_compare_sizes_and_samples_must_be_positive(tmp_path: Path, capsys) -> None:
    for flag, value in (("--size", "0"), ("--size", "-4"), ("--spp", "-3")):
        assert rsl_bridge_main(["compare", str(SEED / "plastic.sl"), flag, value,
                                "-o", str(tmp_path)]) == 2
        assert "E0003" in capsys.readouterr().err

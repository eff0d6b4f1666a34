"""Each back end has ONE registry of how it does every built-in of the table
(``osl/builtins.py``, ``reference/builtins_np.py``); the table (``sema/builtins.py``)
holds only back-end-independent facts. These tests keep the three in step: a name in the
table and not in a registry, or in a registry and not in the table, fails here (and at
import), and so does a prelude helper no built-in or writer code uses (dead code)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from rsl_bridge.osl import builtins as OB
from rsl_bridge.osl import prelude
from rsl_bridge.osl.writer import WRITER_HELPERS
from rsl_bridge.reference import builtins_np as RB
from rsl_bridge.sema import builtins as B


def test_osl_registry_covers_exactly_the_table() -> None:
    assert set(OB.OSL) == set(B.all_names())
    OB.check(OB.OSL, B.all_names(), "OSL")


def test_reference_registry_covers_exactly_the_table() -> None:
    assert set(RB.REFERENCE) == set(B.all_names())
    for name, impl in RB.REFERENCE.items():
        assert (impl.kernel is None) == bool(impl.reason), name
        lowered = B.overloads(name)[0].lowered
        assert (impl is RB.LOWERED) == lowered, name


def test_a_mismatch_is_an_error_at_import() -> None:
    broken = dict(OB.OSL)
    del broken["sin"]
    broken["sine"] = OB.native("sin")
    with pytest.raises(OB.RegistryError, match=r"missing \['sin'\].*\['sine'\]"):
        OB.check(broken, B.all_names(), "OSL")
    wrong = dict(OB.OSL, diffuse=OB.native("diffuse"))
    with pytest.raises(OB.RegistryError, match="lowered"):
        OB.check(wrong, B.all_names(), "OSL")


def test_entries_are_well_formed() -> None:
    for name, impl in OB.OSL.items():
        if impl.how == "native":
            assert impl.osl.isidentifier(), name
        elif impl.how == "helper":
            assert impl.helpers == (impl.osl,), name
        elif impl.how == "emit":
            assert callable(impl.emit), name
        elif impl.how == "unsupported":
            assert impl.reason, name


def test_every_prelude_helper_is_used_and_every_named_one_exists() -> None:
    named = OB.helpers_named() | set(WRITER_HELPERS)
    available = prelude.available()
    assert named <= available, sorted(named - available)
    reached = set(prelude.default_prelude().closure(named))
    assert reached == available, f"never emitted: {sorted(available - reached)}"


def test_physical_closures_come_from_the_registry() -> None:
    from rsl_bridge.osl import physical

    lowered = {n for n, i in OB.OSL.items() if i.how == "lowered"}
    assert lowered == {n for n in B.all_names() if B.overloads(n)[0].lowered}
    assert {OB.OSL[n].closure for n in lowered} <= set(physical.CLOSURES)


def test_the_reference_does_not_import_the_back_end() -> None:
    """The judge must not share code with what it judges."""
    code = ("import sys; import rsl_bridge.reference.images, rsl_bridge.reference.machine; "
            "import rsl_bridge.reference.cli; "
            "print(sorted(m for m in sys.modules if m.startswith('rsl_bridge.osl')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_translation_imports_neither_bpy_nor_openimageio_nor_the_reference() -> None:
    code = ("import sys; from rsl_bridge.api import translate_file; "
            "translate_file('tests/seed/plastic.sl'); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('bpy', 'OpenImageIO')"
            " or m.startswith('rsl_bridge.reference')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"

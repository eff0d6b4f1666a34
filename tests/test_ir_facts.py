"""What the analyses of one translation share instead of walking each body again
(rsl_bridge/ir/walk.py ``facts``, kept on a body's Block until a pass changes it), and the
compiled copier of the RISpec definitions' templates (rsl_bridge/ir/stencil.py).

A kept fact must be what a fresh walk reads: the tests translate every shader of the
test corpus and compare each body's kept facts with a walk now, and change bodies the
ways the passes do (message calls answered, "lightsource" mapped in a light) to see the
facts follow. A stencil's copy must be what ``walk.copy_tree`` makes.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rsl_bridge.api import Options, translate_file, translate_text
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.ir import nodes as N
from rsl_bridge.ir import stdcache
from rsl_bridge.ir.coordsys import function_uses_named, named_spaces, space_name
from rsl_bridge.ir.lower import line_finder
from rsl_bridge.ir.passing import MESSAGES, answer_messages
from rsl_bridge.ir.stencil import stencil
from rsl_bridge.ir.walk import (
    copy_tree,
    copy_var,
    expressions,
    facts,
    plain_body,
    plain_params,
    read_facts,
    walk_stmts,
)
from rsl_bridge.pipeline import definitions, front_end_text, lower_front
from rsl_bridge.sema.lenient import SPACE_CALLS
from rsl_bridge.source import SourceFile, SourceMap

TESTS = Path(__file__).resolve().parent
CORPUS = sorted(TESTS.rglob("*.sl"))


def _bodies(sh: N.Shader) -> list[N.Block]:
    return [sh.body, *(fn.body for fn in sh.functions)]


def _spaces_walked(sh: N.Shader) -> list[str]:
    """named_spaces as it was before the facts: every expression walked now."""
    out: dict[str, None] = {}
    roots = [p.default for p in sh.params if p.default is not None]
    nodes = [x for r in roots for x in expressions(N.Block(0, "", [N.Eval(0, "", r)]))]
    nodes += [x for b in _bodies(sh) for x in expressions(b)]
    for x in nodes:
        if isinstance(x, N.SpaceTo):
            found = [x.space]
        elif isinstance(x, N.Call) and x.name in ("transform", "vtransform", "ntransform"):
            found = [a for a in x.args if a.ty.base == "string"]
        else:
            continue
        for e in found:
            name = space_name(e)
            if name is not None:
                out.setdefault(name, None)
    return list(out)


@pytest.mark.parametrize("mode", ["exact", "physical"])
def test_kept_facts_are_a_fresh_walks_on_every_corpus_shader(mode: str) -> None:
    checked = 0
    for path in CORPUS:
        tr = translate_file(path, Options(mode=mode))
        for sh in [*tr.shaders, *([tr.shader] if tr.shader is not None else [])]:
            for body in _bodies(sh):
                if body is not None and body.facts is not None:
                    assert body.facts == read_facts(body), f"{path.name}: {sh.name}"
                    checked += 1
            assert named_spaces(sh) == _spaces_walked(sh), path.name
            assert sh.builtins >= set().union(*(read_facts(fn.body).calls
                                                for fn in sh.functions)), path.name
    assert checked > 100  # (the corpus has bodies the analyses asked about)


def test_a_copied_definition_keeps_its_templates_facts() -> None:
    tr = translate_text("surface s() { Ci = diffuse(normalize(N)); }")
    (fn,) = [f for f in tr.shader.functions if f.stdlib]
    assert fn.body.facts is not None and fn.body.facts == read_facts(fn.body)
    t = next(t for t in stdcache._TEMPLATES.values() if t.fn.name == fn.name)
    assert fn.body.facts is t.fn.body.facts  # not walked again for this shader


MESSAGE = """
surface asks(float h = 0)
{
    float got = 0;
    if (displacement("height", got) == 1)
        Ci = color(got);
}
"""


def test_answering_messages_forgets_the_bodys_facts() -> None:
    fe = front_end_text(MESSAGE)
    (sh,) = lower_front(fe)
    assert "displacement" in facts(sh.body).calls  # kept now
    answer_messages(sh, {}, Reporter())  # no displacement shader: the call becomes 0
    assert "displacement" not in facts(sh.body).calls
    assert facts(sh.body) == read_facts(sh.body)
    for st in walk_stmts(sh.body):
        if isinstance(st, N.Block):
            assert st.facts is None or st.facts == read_facts(st)


LIGHTSOURCE = """
float along() { return xcomp(transform("lightsource", P)); }
light own(float intensity = 1)
{
    illuminate(point "shader" (0, 0, 0)) { Cl = intensity * along(); }
}
"""


def test_mapping_lightsource_forgets_the_facts_read_before() -> None:
    fe = front_end_text(LIGHTSOURCE)
    (sh,) = lower_front(fe)  # close_globals read the function's facts, then the mapping
    (fn,) = [f for f in sh.functions if f.name == "along"]
    assert facts(fn.body) == read_facts(fn.body)
    assert "lightsource" not in facts(fn.body).spaces
    assert named_spaces(sh) == [] and not function_uses_named(fn)


def test_named_spaces_keep_first_use_order_over_bodies_and_defaults() -> None:
    text = """
    float far() { return xcomp(transform("beta", P)) + xcomp(transform("alpha", P)); }
    surface s(point origin = point "gamma" (0, 0, 0))
    {
        point q = transform("alpha", P) + origin;
        Ci = color(far() + xcomp(q) + xcomp(vtransform("delta", I)));
    }
    """
    tr = translate_text(text)
    assert tr.shader is not None
    assert named_spaces(tr.shader) == _spaces_walked(tr.shader)
    assert named_spaces(tr.shader)[0] == "gamma"  # the parameter default first
    assert set(named_spaces(tr.shader)) == {"alpha", "beta", "gamma", "delta"}


def _same_tree(a: object, b: object, vars_: dict[int, N.Var]) -> None:
    """``b`` a copy of ``a``: new nodes, lists and tuples, Vars as ``vars_`` maps them,
    everything else the same object."""
    if isinstance(a, N.Expr | N.Stmt):
        assert type(a) is type(b) and a is not b
        assert list(a.__dict__) == list(b.__dict__)
        for name, value in a.__dict__.items():
            _same_tree(value, b.__dict__[name], vars_)
    elif isinstance(a, N.Var):
        assert vars_[id(a)] is b
    elif isinstance(a, list | tuple):
        assert type(a) is type(b) and len(a) == len(b) and (a is not b or not a)
        for x, y in zip(a, b, strict=True):
            _same_tree(x, y, vars_)
    else:
        assert a is b


def test_a_stencils_copy_is_copy_trees() -> None:
    translate_text("surface s() { Ci = diffuse(normalize(N)) + specular(N, -I, 0.2) "
                   "+ phong(N, -I, 8); }")
    templates = [t for t in stdcache._TEMPLATES.values() if t.usable]
    assert {"diffuse", "specular", "phong"} <= {t.fn.name for t in templates}
    for t in templates:
        given = frozenset(id(v) for v in t.globals.values())
        s = stencil(t.fn.body, t.fn.params, given)
        assert s.vars[:len(t.fn.params)] == t.fn.params
        assert s.given and {id(v) for v in s.given} <= given
        assert {id(v) for v in s.vars} - given  # (locals, made new)
        supplied = [N.Var(v.name, v.ty, v.kind, v.varying, v.output, v.uid) for v in s.given]
        built, used = s.build(supplied)
        assert len(used) == len(s.vars)
        for v, u in zip(s.vars, used, strict=True):
            if id(v) in given:
                assert u is supplied[s.given.index(v)]
            else:  # walk.copy_var's copy
                assert u is not v and type(u) is N.Var
                assert vars(u) == vars(copy_var(v, {}))
        copies = {id(v): u for v, u in zip(s.vars, used, strict=True)}
        _same_tree(t.fn.body, built, copies)
        _same_tree(t.fn.body, copy_tree(t.fn.body, dict(copies)), copies)
        again, used2 = s.build(supplied)  # each build is new
        assert again is not built and again.stmts[0] is not built.stmts[0]
        assert all(a is not b for a, b, v in zip(used, used2, s.vars, strict=True)
                   if id(v) not in given)


def test_a_stencil_refuses_a_user_call_as_copy_tree_does() -> None:
    fn = N.Function("f", N.Var("x", None, "local").ty)
    call = N.Eval(1, "", N.CallUser(None, True, fn, []))
    with pytest.raises(TypeError):
        copy_tree(call, {})
    with pytest.raises(TypeError):
        stencil(call)


def test_a_plain_body_names_no_space_and_asks_no_message_on_every_corpus_shader() -> None:
    plain = 0
    for path in CORPUS:
        fe = front_end_text(path.read_text(encoding="utf-8"), str(path))
        if not fe.ok:
            continue
        for sh in lower_front(fe):
            got = read_facts(sh.body)
            if plain_body(sh):
                plain += 1
                assert got.spaces == () and not got.calls & {*MESSAGES, *SPACE_CALLS}, \
                    f"{path.name}: {sh.name}"
            if plain_params(sh):
                alone = N.Shader(sh.kind, sh.name, params=sh.params, body=N.Block(0, ""))
                assert _spaces_walked(alone) == [], f"{path.name}: {sh.name}"
    assert plain > 50


@pytest.mark.parametrize(("text", "plain"), [
    ("surface s() { Ci = Cs * diffuse(normalize(N)); }", True),
    (MESSAGE, False),
    ('surface s() { Ci = color(xcomp(point "world" (0, 0, 0))); }', False),
    ('surface s() { Ci = color(xcomp(transform("world", P))); }', False),
    ('surface s(point o = point "world" (0, 0, 0)) { Ci = color(xcomp(o)); }', False),
])
def test_lowering_vouches_only_for_bodies_without_spaces_or_messages(text: str,
                                                                     plain: bool) -> None:
    (sh,) = lower_front(front_end_text(text))
    assert plain_body(sh) is plain and plain_params(sh) is plain
    sh.body = N.Block(0, "", list(sh.body.stmts))  # another body: no longer vouched for
    sh.params = [*sh.params]  # (as with_interior adds the interior's parameters)
    assert not plain_body(sh) and not plain_params(sh)


def test_lowering_makes_every_call_and_space_node_of_a_body() -> None:
    """plain_body holds because ir/lower.py is where IR Calls and SpaceTos are made (a
    pass that made them in a body would have to take the body out of plain_body)."""
    package = TESTS.parent / "rsl_bridge"
    made = re.compile(r"\b(?:N\.|nodes\.)?(Call|SpaceTo)\(")
    ir_users = [p for p in package.rglob("*.py")  # the modules that import the IR nodes
                if re.search(r"import nodes\b|ir\.nodes import|^from \.nodes import",
                             p.read_text(encoding="utf-8"), re.M)]
    assert len(ir_users) > 20
    found = {p.relative_to(package).as_posix()
             for p in ir_users
             for line in p.read_text(encoding="utf-8").splitlines()
             if made.search(line) and "class " not in line
             and "isinstance" not in line and "import" not in line}
    assert found == {"ir/lower.py"}, found


def test_the_line_finder_answers_as_the_source_map_at_every_offset() -> None:
    maps = [definitions().smap]
    for path in CORPUS:
        fe = front_end_text(path.read_text(encoding="utf-8"), str(path))
        if fe.smap is not None:
            maps.append(fe.smap)
    one_segment = 0
    for smap in maps:
        find = line_finder(smap)
        end = max((s.out_end for s in smap.segments), default=0)
        if find != smap.line_of:
            one_segment += 1
        for offset in range(-2, end + 3):
            assert find(offset) == smap.line_of(offset), (smap.segments[0].file.name, offset)
    assert one_segment > 50  # (most files need no segment of their own)
    shifted = SourceFile("shifted.sl", "a\nbb\n\nccc", line_shift=7)
    find = line_finder(SourceMap.identity(shifted))
    assert [find(k) for k in (0, 2, 5, 9, 40)] == [(8, "shifted.sl"), (9, "shifted.sl"),
                                                    (10, "shifted.sl"), (11, "shifted.sl"),
                                                    (11, "shifted.sl")]


def test_bound_lights_kept_facts_equal_a_fresh_reading(tmp_path: Path) -> None:
    """``ir.lights.bind`` keeps a standard light's folded defaults and kinds (ambient,
    solar): a rig of every standard light binds to the same values and kinds with the
    kept facts as with none, the rig's own values still win, and a light shader that is
    not the process's standard one (a user's file naming one, or no ``standard`` given)
    is read afresh and never kept."""
    from rsl_bridge.ir import lights as IL
    from rsl_bridge.pipeline import light_shaders, standard_lights
    from rsl_bridge.rig import Light, Rig

    std = standard_lights()
    rig = Rig([Light(f"l{i}", name, {"intensity": 7} if i % 2 else {})
               for i, name in enumerate(sorted(std))])

    def bound() -> list[tuple]:
        return [(u.light.name, u.shader.name, u.values, u.ambient, u.solar)
                for u in light_shaders(rig, Reporter())]

    IL._KEPT.clear()
    fresh = bound()
    assert set(IL._KEPT) == {id(sh) for sh in std.values()}
    assert bound() == fresh
    assert [vals["intensity"] for _, _, vals, _, _ in fresh][1::2] == [7.0] * (len(std) // 2)
    assert any(amb for *_, amb, _ in fresh) and any(sol for *_, sol in fresh)
    user = tmp_path / "pointlight.sl"
    user.write_text("light pointlight(float intensity = 3) { solar() { Cl = intensity; } }\n")
    mine = Rig([Light("u", str(user), {})])
    for _ in range(2):  # (the standard pointlight's facts kept: never given for this one)
        (u,) = light_shaders(mine, Reporter())
        assert u.values == {"intensity": 3.0} and u.ambient is False and u.solar is True
    assert set(IL._KEPT) == {id(sh) for sh in std.values()}
    IL._KEPT.clear()
    u_std = IL.bind(rig, Reporter(), lambda light: std.get(light.shader))
    assert [(u.values, u.ambient, u.solar) for u in u_std] == [f[2:] for f in fresh]
    assert IL._KEPT == {}

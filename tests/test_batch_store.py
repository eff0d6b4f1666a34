"""The batch's commit protocol, resume rules and translation cache (no bpy)."""

from __future__ import annotations

from pathlib import Path

from rsl_bridge.batch import store
from rsl_bridge.batch.cache import translate_cached
from rsl_bridge.batch.job import make_job, tasks
from rsl_bridge.batch.run import kept_record, record_path

SEED = Path(__file__).parent / "seed"


def test_commit_renames_the_image_last_and_finished_needs_both(tmp_path: Path) -> None:
    image = tmp_path / "images" / "a.png"
    image.parent.mkdir()
    tmp = store.temporary_beside(image)
    tmp.write_bytes(b"png")
    rec_path = tmp_path / "records" / "x.json"
    events = tmp_path / "events.jsonl"
    assert not store.finished(store.read_record(rec_path), image)
    store.commit({"id": "x", "status": "done"}, rec_path, {str(tmp): str(image)}, events)
    assert image.read_bytes() == b"png" and not tmp.exists()
    assert store.finished(store.read_record(rec_path), image)
    assert [e["id"] for e in store.read_events(events)] == ["x"]
    image.unlink()  # a record without its image is not finished
    assert not store.finished(store.read_record(rec_path), image)
    with events.open("a") as fh:  # a torn last line from a kill is skipped
        fh.write('{"event": "do')
    assert len(store.read_events(events)) == 1


def test_sweep_removes_only_temporaries(tmp_path: Path) -> None:
    keep = tmp_path / "images" / "a.png"
    keep.parent.mkdir()
    keep.write_bytes(b"x")
    for name in (".a.123.tmp.png", ".a.123.tmp.png.exr"):
        (keep.parent / name).write_bytes(b"half")
    assert store.sweep_temporaries(tmp_path) == 2
    assert [p.name for p in keep.parent.iterdir()] == ["a.png"]


def test_the_cache_follows_the_shader_and_its_includes(tmp_path: Path) -> None:
    inc = tmp_path / "inc"
    inc.mkdir()
    (inc / "k.h").write_text("#define K 0.5\n")
    shader = tmp_path / "s.sl"
    shader.write_text('#include "k.h"\nsurface s() { Ci = K; }\n')
    cache = tmp_path / "cache"
    first = translate_cached(shader, "exact", {}, [inc], None, cache)
    again = translate_cached(shader, "exact", {}, [inc], None, cache)
    assert first.ok and not first.cached and again.cached and again.osl == first.osl
    (inc / "k.h").write_text("#define K 0.25\n")  # an include changed: a miss
    changed = translate_cached(shader, "exact", {}, [inc], None, cache)
    assert not changed.cached and "0.25" in changed.osl
    assert not translate_cached(shader, "physical", {}, [inc], None, cache).cached
    bad = tmp_path / "bad.sl"
    bad.write_text("surface b() { Ci = ; }\n")
    broken = translate_cached(bad, "exact", {}, [], None, cache)
    assert not broken.ok and "error[E2" in broken.diagnostics
    assert translate_cached(bad, "exact", {}, [], None, cache).cached


def test_resume_keeps_a_task_only_while_its_shader_is_unchanged(tmp_path: Path) -> None:
    shader = tmp_path / "s.sl"
    shader.write_text("surface s() { Ci = 1; }\n")
    job = make_job({"shaders": [str(shader)], "output": str(tmp_path / "out"),
                    "root": tmp_path})
    (task,) = tasks(job)
    tr = translate_cached(shader, "exact", {}, [], None, None)
    image = job.output / task.image
    image.parent.mkdir(parents=True)
    image.write_bytes(b"png")
    store.write_json_atomically(record_path(job.output, task),
                                {"id": task.id, "status": "done", "translation_key": tr.key})
    assert kept_record(job.output, task, tr) is not None
    shader.write_text("surface s() { Ci = 0.5; }\n")
    changed = translate_cached(shader, "exact", {}, [], None, None)
    assert kept_record(job.output, task, changed) is None

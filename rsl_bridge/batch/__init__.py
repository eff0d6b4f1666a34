"""Batch rendering: ``rsl-bridge batch`` (docs/batch.md).

job.py (the job and its tasks), cache.py (translations by content), frametime.py (RSL
time per frame), store.py (the output folder and the commit protocol), run.py (the local
engine, progress, resume), dask_engine.py (Dask distributed), report.py (results and the
contact sheet), reference_check.py (the optional comparison). No module here imports bpy;
rendering goes through rsl_bridge.blender (client.Worker, serve).
"""

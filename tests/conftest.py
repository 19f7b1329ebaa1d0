"""Shared pytest configuration."""

import os

# `--backend auto` compiles in the foreground under pytest: no background build (a process
# of its own, runtime/build.py) outlives the test that started it.
os.environ.setdefault("ACSFLOW_BACKGROUND_BUILD", "0")
# Under pytest-xdist every worker is one compile process already: a composed build starts no
# helper processes of its own (runtime/compose_build.py build_jobs; its tests set their own).
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("ACSFLOW_BUILD_JOBS", "1")


# Under pytest-xdist (`make test`: `-n auto --dist loadfile --no-loadscope-reorder`) each
# worker takes a whole file at a time, in collection order. The files below cost the most
# CPU on a cold machine (numba compiles of the big diagrams; measured 2026-12-18, empty
# caches: 240, 128, 64, 31, 30, 28, 27, 20, 17, 15, 15, 12 s); they go first, costliest
# first, so that no worker is left with one of them at the end while the other idles.
# Files not listed keep their order, after these. test_demo.py is not among them: it
# reuses test_fdi_run.py's build of F1 (it would wait for that compile beside it).
SLOW_FIRST = (
    "fdi/test_envelope_campaign.py",
    "fdi/test_fdi_run.py",
    "fdi/test_campaign_cli.py",
    "fdi/test_envelope_cusum.py",
    "runtime/test_compiled.py",
    "fdi/test_models.py",
    "runtime/test_checkpoint.py",
    "fdi/test_atdnn_envelope.py",
    "fdi/test_atdnn_train.py",
    "runtime/test_fuzz.py",
    "blocks/test_continuous.py",
    "runtime/test_executors.py",
)


def pytest_collection_modifyitems(config, items):
    if not hasattr(config, "workerinput"):  # not an xdist worker: the usual order
        return
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    tests = os.path.dirname(os.path.abspath(__file__))

    def key(pair):
        index, item = pair
        rel = os.path.relpath(str(item.path), tests).replace(os.sep, "/")
        return (rank.get(rel, len(rank)), index)

    items[:] = [item for _, item in sorted(enumerate(items), key=key)]

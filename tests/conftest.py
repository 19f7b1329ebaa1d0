"""Shared pytest configuration."""

import os

# `--backend auto` compiles in the foreground under pytest: no background build (a process
# of its own, runtime/build.py) outlives the test that started it.
os.environ.setdefault("ACSFLOW_BACKGROUND_BUILD", "0")


# Under pytest-xdist (`make test`: `-n auto --dist loadfile --no-loadscope-reorder`) each
# worker takes a whole file at a time, in collection order. The files below are the longest
# on a cold machine (numba compiles of the big diagrams, training); they go first, longest
# first, so that neither worker is left with one of them at the end while the other idles.
# (Measured CPU s, empty caches, one process: --durations or the numbers in
# docs/performance.md.) Files not listed keep their order, after these.
SLOW_FIRST = (
    "fdi/test_envelope_campaign.py",
    "fdi/test_fdi_run.py",
    "test_demo.py",
    "fdi/test_gru.py",
    "fdi/test_campaign_cli.py",
    "runtime/test_fuzz.py",
    "runtime/test_checkpoint.py",
    "fdi/test_models.py",
    "fdi/test_envelope_cusum.py",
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

"""`make bench` rewrites docs/performance.md from "## Machine" on and keeps the sessions'
hand-written sections before it (benchmarks/run.py); the first-result section renders the
engine, `--log`, `--out` and own-block rows it measured (benchmarks/first_result.py)."""

from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "benchmarks"))

import first_result  # noqa: E402
import run  # noqa: E402


def test_the_hand_written_sections_are_kept(tmp_path):
    doc = tmp_path / "performance.md"
    doc.write_text("# Performance\n\n## Session 10\n\nmeasured by hand\n\n## Machine\n\n"
                   "- CPU: old\n\n## Targets\n\nold table\n", encoding="utf-8")
    assert run.kept_part(str(doc)) == "# Performance\n\n## Session 10\n\nmeasured by hand\n\n"
    assert run.kept_part(str(tmp_path / "none.md")) == "# Performance\n\n"
    with open(os.path.join(ROOT, "docs", "performance.md"), encoding="utf-8") as fh:
        text = fh.read()
    assert "## Session 10" in run.kept_part(fh.name) and run.GENERATED in text


def test_first_result_rows_render():
    row = dict(diagram="patterns/F1.yaml", variant="as is", duration_s=180000.0,
               cold_wall_s=20.0, cold_cpu_s=30.0, cold_choice="composed (no cached build)",
               cold_engine="composed, compile 12.00 s, structure 2719971e8da8",
               background_s=90.0, warm_wall_s=8.0, warm_cpu_s=8.0,
               warm_choice="compiled (cached build)",
               warm_engine="compiled, compile 1.00 s, structure 7eb1e882f0e9",
               log="acs/wheel_roll/*.*", log_wall_s=31.0, log_cpu_s=30.0,
               log_engine="composed, compile 0.40 s, structure 2719971e8da8",
               compiled_cold_wall_s=110.0, compiled_cold_cpu_s=111.0)
    out = dict(short_s=6000.0, long_s=60000.0, cpu_short_s=1.8, cpu_long_s=2.3,
               file_bytes=144e6, ns_per_step=92.6, numba_ns_per_step=55.0, ratio=1.68)
    own = dict(cold_choice="tiered (no cached build)",
               cold_engine="python, then compiled from t = 317 s", warm_engine="compiled",
               span_s=20000.0, own_ns=65.0, library_ns=65.1, ratio=0.998)
    text = "\n".join(first_result.render(dict(rows=[row], out=out, own=own)))
    assert "| patterns/F1.yaml | 180000 s | as is | 20.0 s | 30.0 s | composed |" in text
    assert "`acs/wheel_roll/*.*` | 31.0 s / 30.0 s, composed, compile 0.40 s" in text
    assert "| 93 | 55 | 1.68x |" in text
    assert "own block 65 ns/step, library block 65: **1.00x**" in text
    done = ("done: axis, 21 samples x 1 scenario(s), 7.40 s wall (python (the fused loop goes "
            "on compiling for the next run), compile 0.04 s, structure d9c44466e619)")
    assert first_result._engine(done) == ("python (the fused loop goes on compiling for the "
                                          "next run), compile 0.04 s, structure d9c44466e619")

"""Diagram parsing speed: a generated diagram just under the 2 MB cap, parsed and checked.

    .venv/bin/python benchmarks/yaml_parse.py [--mb 1.8] [--pure]

Writes a chain of Gain blocks (with wires and logged signals) of about ``--mb`` MB into a
temporary folder, then times ``load_yaml`` (the parse) and ``acsflow check`` (parse, flatten,
resolve). ``--pure`` feeds the same builder from PyYAML's pure-Python parser instead of libyaml.
Prints CPU and wall seconds. Measured on 2 shared cores (CPU s, 1.74-1.99 MB): the old
loader (PyYAML's pure-Python parser and composer) 7.3-14 s, runtime/yamlfile.py 0.4-1.0 s
(14-18x; a float table, a Gain chain, block-style mappings, acs.yaml's commented blocks).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time


def write_diagram(path: str, mb: float) -> int:
    """A Gain chain ``g0 -> g1 -> ...`` of about ``mb`` MB; returns the number of blocks."""
    head = "schema: 1\ndiagram: big\nparameters: {k: 1.0}\nblocks:\n  src: {type: Constant}\n"
    block = "  g{i}: {{type: Gain, params: {{k: $k}}}}   # a comment to pad the line out\n"
    wire = "  - {a}.y -> g{i}.u\n"
    per = len(block.format(i=99999)) + len(wire.format(a="g99998", i=99999)) + 16
    n = int(mb * 1e6 / per)
    parts = [head] + [block.format(i=i) for i in range(n)] + ["connections:\n"]
    parts += [wire.format(a="src" if i == 0 else f"g{i - 1}", i=i) for i in range(n)]
    parts.append("simulation: {dt: 0.01, duration: 1.0}\nlog:\n  signals:\n")
    parts += [f"    - g{i}.y\n" for i in range(0, n, 1)]
    with open(path, "w") as fh:
        fh.write("".join(parts))
    return n


def timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c0, time.perf_counter() - w0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=1.8)
    ap.add_argument("--pure", action="store_true", help="PyYAML's pure-Python parser")
    args = ap.parse_args()
    import yaml

    from acsflow.runtime import yamlfile

    if args.pure:  # libyaml's parser swapped for PyYAML's pure-Python one
        class Pure(yaml.SafeLoader):
            pass

        Pure.yaml_implicit_resolvers = yamlfile._Loader.yaml_implicit_resolvers
        yamlfile._Loader = Pure
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "big.yaml")
        n = write_diagram(path, args.mb)
        size = os.path.getsize(path)
        _, cpu, wall = timed(lambda: yamlfile.load_yaml(path))
        print(f"{size / 1e6:.2f} MB, {n} blocks: parse {cpu:.2f} s CPU, {wall:.2f} s wall"
              + (" (pure-Python parser)" if args.pure else " (libyaml)"))
        from acsflow.fdi.registry import REGISTRY
        from acsflow.runtime.graph import resolve
        from acsflow.runtime.loader import load_diagram

        _, cpu, wall = timed(lambda: resolve(load_diagram(path, REGISTRY)))
        print(f"check (parse + flatten + resolve): {cpu:.2f} s CPU, {wall:.2f} s wall")


if __name__ == "__main__":
    main()

"""Files know what they are: the detector and axis of trained files and threshold curves.

A model file's manifest records its ``axis`` (roll, pitch, yaw; "" for one serving every
axis) and its ``detector`` (atdnn, atdnn_envelope, gru, physics); a threshold file's
records the ``detector`` and ``axis`` its curves were designed for and the sha256 of the
model they were designed with (``model_sha256``; "" for a detector without a trained
file). :func:`slot_problems` checks, once a diagram is loaded, every detector slot: the
curves must belong to the slot's model (its hash), to its detector and to its axis, and
a slot named ``..._roll`` / ``_pitch`` / ``_yaw`` [R] (``detect_yaw`` in
diagrams/fdi/acs.yaml) to that axis; a mismatch is one line naming the file, the slot and
what each file is for. A file without these fields (written before they existed) is not
checked.

The committed files are stamped from their names (models/README.md) without touching
their arrays: ``python -m acsflow.fdi.observers.identity models/`` (re-run it after
``make models``; it verifies every array is unchanged).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import sys
import zipfile

import numpy as np

from acsflow.fdi.plant import AXES

MANIFEST_KEYS = ("manifest", "_manifest")  # model files (uint8 JSON), the others (str)
STEMS = {"": "atdnn", "_envelope": "atdnn_envelope", "_gru": "gru",
         "_linear": "linear", "_baseline": "baseline"}
"""File-name part after ``AXIS`` -> detector (models/AXIS{part}.npz and
AXIS{part}_thresholds.npz)."""
SHARED = {"physics": ("physics", "physics.npz"), "physics_cusum": ("physics", "physics.npz")}
"""Files serving every axis: threshold stem -> (detector, its model file)."""


def sha256(path: str) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def _read_manifest(path: str) -> tuple[str | None, dict]:
    """(the manifest's key, its JSON) of an .npz, without loading the other arrays."""
    if not zipfile.is_zipfile(path):
        return None, {}
    try:
        with np.load(path, allow_pickle=False) as z:
            for key in MANIFEST_KEYS:
                if key in z.files:
                    raw = z[key]
                    text = bytes(raw).decode("utf-8") if raw.dtype == np.uint8 else str(raw)
                    got = json.loads(text)
                    return key, got if isinstance(got, dict) else {}
    except (OSError, ValueError, KeyError, UnicodeDecodeError, zipfile.BadZipFile):
        pass
    return None, {}


def identity(path: str) -> dict:
    """``{"detector", "axis", "model_sha256"}`` as far as the file records them."""
    _, man = _read_manifest(path)
    return {k: man[k] for k in ("detector", "axis", "model_sha256")
            if isinstance(man.get(k), str)}


def from_name(path: str) -> dict | None:
    """What a committed file is, by its name (None: a name of no known pattern)."""
    stem = os.path.basename(path).removesuffix(".npz")
    curves = stem.endswith("_thresholds")
    stem = stem.removesuffix("_thresholds")
    folder = os.path.dirname(path)
    if stem in SHARED or stem == "physics":
        detector, model = SHARED.get(stem, ("physics", "physics.npz"))
        out = {"detector": detector, "axis": ""}
        if curves:
            out["model"] = os.path.join(folder, model)
        return out
    m = re.fullmatch(rf"({'|'.join(AXES)})(.*)", stem)
    if m is None or m.group(2) not in STEMS:
        return None
    axis, detector = m.group(1), STEMS[m.group(2)]
    out = {"detector": detector, "axis": axis}
    if curves:
        model = os.path.join(folder, f"{axis}{m.group(2)}.npz")
        out["model"] = model if os.path.isfile(model) else None
    return out


def stamp(path: str, fields: dict) -> bool:
    """Add ``fields`` to the manifest of ``path`` (arrays unchanged, verified); True if
    the file changed."""
    from acsflow.runtime.results import atomic_write

    key, man = _read_manifest(path)
    if key is None:
        raise ValueError(f"{path}: no manifest to stamp")
    if all(man.get(k) == v for k, v in fields.items()):
        return False
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    man.update(fields)
    if key == "manifest":
        text = json.dumps(man, sort_keys=True)
        arrays[key] = np.frombuffer(text.encode("utf-8"), np.uint8)
    else:
        arrays[key] = np.array(json.dumps(man))
    before = {k: v for k, v in arrays.items() if k != key}
    atomic_write(path, lambda fh: np.savez(fh, **arrays))
    with np.load(path, allow_pickle=False) as z:
        after = {k: z[k] for k in z.files if k != key}
    if before.keys() != after.keys() or not all(
            np.array_equal(before[k], after[k]) and before[k].dtype == after[k].dtype
            for k in before):
        raise RuntimeError(f"{path}: arrays changed while stamping")
    return True


def stamp_folder(folder: str) -> list[str]:
    """Stamp every model and threshold file of ``folder`` by its name (models first, so
    the curves record the hash of the stamped model); the lines to print."""
    names = sorted(f for f in os.listdir(folder) if f.endswith(".npz"))
    lines = []
    for name in sorted(names, key=lambda n: n.endswith("_thresholds.npz")):
        path = os.path.join(folder, name)
        what = from_name(path)
        if what is None:
            lines.append(f"skipped {path}: no known name pattern")
            continue
        model = what.pop("model", None)
        if name.endswith("_thresholds.npz"):
            what["model_sha256"] = sha256(model) if model and os.path.isfile(model) else ""
        changed = stamp(path, what)
        lines.append(f"{'stamped' if changed else 'already'} {path}: "
                     + ", ".join(f"{k}={v[:12] if k == 'model_sha256' else v!s}"
                                 for k, v in what.items()))
    return lines


# ----- the check at load ------------------------------------------------------------------
def _slot_axis(path: str) -> str | None:
    for part in path.split("/"):
        m = re.search(rf"_({'|'.join(AXES)})$", part)
        if m:
            return m.group(1)
    return None


def _slot_model(models, path: str) -> str | None:
    """The model read in the subsystem holding ``path``'s block (its observer's folder is
    a prefix of ``path``; the innermost such), or None."""
    best, depth = None, -1
    for where, model, _ in models:
        parent = where.rpartition("/")[0]
        if (not parent or path.startswith(parent + "/")) and parent.count("/") > depth:
            best, depth = model, parent.count("/") if parent else 0
    return best


def _slot_detector(diagram, path: str) -> str | None:
    """The detector of the slot holding ``path``: the name of the innermost
    ``detectors/NAME.yaml`` file (fdi/observers/detectors.py) declaring a block whose
    folder is a prefix of ``path``; None outside a detector file."""
    best, depth = None, -1
    for leaf, node in getattr(diagram, "nodes", {}).items():
        parent = leaf.rpartition("/")[0]
        file = getattr(getattr(node, "where", None), "file", "") or ""
        if os.path.basename(os.path.dirname(file)) != "detectors":
            continue
        if (not parent or path.startswith(parent + "/")) and parent.count("/") > depth:
            best = os.path.splitext(os.path.basename(file))[0]
            depth = parent.count("/") if parent else 0
    return best if best in set(STEMS.values()) | {"physics"} else None


def slot_problems(diagram) -> list:
    """(Where, message) per mismatched file in the detector slots of a loaded diagram
    (runtime/loader.py FlatDiagram: ``file_reads``)."""
    reads = getattr(diagram, "file_reads", {}) or {}
    models = [(p, f, w) for p, rs in reads.items() for name, f, w in rs if name == "model"]
    problems, seen = [], set()
    for path, rs in reads.items():
        for name, curves, where in rs:
            if name != "curves":
                continue
            c = identity(curves)
            if not c:
                continue
            model = _slot_model(models, path)
            key = (curves, model, _slot_axis(path))
            if key in seen:
                continue
            seen.add(key)
            problem = _mismatch(curves, c, model, _slot_axis(path), path,
                                _slot_detector(diagram, path))
            if problem:
                problems.append((where, problem))
    for path, model, where in models:  # a model alone on the wrong axis
        axis, m = _slot_axis(path), identity(model)
        if axis and m.get("axis") and m["axis"] != axis and (model, axis) not in seen:
            seen.add((model, axis))
            problems.append((where, f"{model} is a model for the {m['axis']} axis, but the "
                                    f"slot {path.split('/')[0]} is on {axis}"))
    return problems


def _mismatch(curves: str, c: dict, model: str | None, axis: str | None,
              path: str, detector: str | None) -> str | None:
    made = f"{curves} holds curves for the {c.get('detector', '?')} detector on " \
           f"{c.get('axis') or 'every'} axis"
    m = identity(model) if model else {}
    if detector and c.get("detector") and c["detector"] != detector:
        return f"{made}, but this slot's detector is {detector}"
    if model is not None:
        if not c.get("model_sha256"):
            return (f"{made} (no trained model), but this slot's detector reads the model "
                    f"{model}")
        if c["model_sha256"] != sha256(model):
            what = f" ({m.get('detector')}, {m.get('axis') or 'every'} axis)" if m else ""
            return (f"{made}, made with another model than this slot's {model}{what}")
    if axis and c.get("axis") and c["axis"] != axis:
        return f"{made}, but the slot {path.split('/')[0]} is on {axis}"
    return None


def main(argv: list[str]) -> int:
    """``python -m acsflow.fdi.observers.identity FOLDER``: stamp its files."""
    if len(argv) != 1 or not os.path.isdir(argv[0]):
        print("usage: python -m acsflow.fdi.observers.identity MODELS_FOLDER", file=sys.stderr)
        return 2
    for line in stamp_folder(argv[0]):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

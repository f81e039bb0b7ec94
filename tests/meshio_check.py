#!/usr/bin/env python3
"""Reads czfem VTU files back with meshio and compares them with what the writer was given.

Usage: python3 meshio_check.py CASE.json [CASE.json ...]

Each CASE.json (written by tests/mesh_vtu.rs) holds
  "files":    VTU files that must all contain the same data (one per encoding),
  "points":   [[x, y, z], ...],
  "cells":    {"triangle": [[...], ...], "quad": [[...], ...]} (a block with no cells is absent from the file),
  "field_data": {name: {"dtype": "float64" | "int32", "values": [[v], ...]}} (optional),
  "point_data": {name: {"dtype": "float64" | "int32", "values": [[...], ...]}},
  "cell_data":  {name: {"dtype": ..., "triangle": [[...], ...], "quad": [[...], ...]}}.
NaN is written as null. Every comparison is exact (NaN equal to NaN): the writer must round-trip the values.

Exit status: 0 all equal, 1 a mismatch (described on stderr), 3 meshio or numpy cannot be imported.
"""
import json
import sys

try:
    import meshio
    import numpy as np
except ImportError as e:  # the Rust test turns this into a failure that says what to install
    print(f"meshio_check: cannot import meshio/numpy ({e}); install them with `pip install meshio`",
          file=sys.stderr)
    sys.exit(3)


def as_array(values, dtype):
    if dtype == "float64":
        return np.array([[np.nan if v is None else v for v in row] for row in values], dtype=np.float64)
    return np.array(values, dtype=np.int32)


def same(got, want):
    got = np.asarray(got)
    if got.size != want.size:
        return f"{got.size} values, expected {want.size}"
    got = got.reshape(want.shape)
    if got.shape != want.shape:
        return f"shape {got.shape} != expected {want.shape}"
    if want.dtype == np.float64:
        if got.dtype != np.float64:
            return f"dtype {got.dtype} != float64"
        if not np.array_equal(got, want, equal_nan=True):
            bad = np.flatnonzero(~((got == want) | (np.isnan(got) & np.isnan(want))))
            i = np.unravel_index(bad[0], want.shape)
            return f"{len(bad)} values differ, first at {i}: {got[i]!r} != {want[i]!r}"
    else:
        if got.dtype != want.dtype:
            return f"dtype {got.dtype} != {want.dtype}"
        if not np.array_equal(got, want):
            return "values differ"
    return None


def check_file(path, case):
    errors = []
    m = meshio.read(path)
    want_points = np.array(case["points"], dtype=np.float64)
    e = same(m.points, want_points)
    if e:
        errors.append(f"points: {e}")
    want_blocks = [(t, np.array(case["cells"][t], dtype=np.int64).reshape(-1, n))
                   for t, n in (("triangle", 3), ("quad", 4)) if len(case["cells"].get(t, [])) > 0]
    got_blocks = [(b.type, b.data) for b in m.cells]
    if [t for t, _ in got_blocks] != [t for t, _ in want_blocks]:
        errors.append(f"cell blocks {[t for t, _ in got_blocks]} != {[t for t, _ in want_blocks]}")
    else:
        for (t, got), (_, want) in zip(got_blocks, want_blocks):
            if got.shape != want.shape or not np.array_equal(got, want):
                errors.append(f"{t} connectivity differs")
    want_fields = case.get("field_data", {})
    if set(m.field_data) != set(want_fields):
        errors.append(f"field data {sorted(m.field_data)} != {sorted(want_fields)}")
    for name, spec in want_fields.items():
        if name in m.field_data:
            want = as_array(spec["values"], spec["dtype"])
            e = same(m.field_data[name], want)
            if e:
                errors.append(f"field data {name}: {e}")
    if set(m.point_data) != set(case["point_data"]):
        errors.append(f"point data {sorted(m.point_data)} != {sorted(case['point_data'])}")
    for name, spec in case["point_data"].items():
        if name in m.point_data:
            want = as_array(spec["values"], spec["dtype"])
            e = same(m.point_data[name], want)
            if e:
                errors.append(f"point data {name}: {e}")
    if set(m.cell_data) != set(case["cell_data"]):
        errors.append(f"cell data {sorted(m.cell_data)} != {sorted(case['cell_data'])}")
    for name, spec in case["cell_data"].items():
        if name not in m.cell_data:
            continue
        blocks = m.cell_data[name]
        if len(blocks) != len(want_blocks):
            errors.append(f"cell data {name}: {len(blocks)} blocks, expected {len(want_blocks)}")
            continue
        for got, (t, _) in zip(blocks, want_blocks):
            want = as_array(spec[t], spec["dtype"])
            e = same(got, want)
            if e:
                errors.append(f"cell data {name} on {t}: {e}")
    return errors


def main(cases):
    failed = False
    for case_path in cases:
        with open(case_path) as f:
            case = json.load(f)
        for path in case["files"]:
            errors = check_file(path, case)
            if errors:
                failed = True
                for e in errors:
                    print(f"{path}: {e}", file=sys.stderr)
            else:
                print(f"{path}: ok ({len(case['points'])} points, "
                      f"{', '.join(f'{len(c)} {t}' for t, c in case['cells'].items())})")
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1:]))

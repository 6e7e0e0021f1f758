"""variants.parquet read by pyarrow (an independent reader) against variants.csv.

    python check.py DIR

Every column name, every cell (numbers equal as doubles, empty CSV cells null), and the
units in the field metadata and in the file's `dicycle.units`, against study.json.
"""
import csv
import json
import math
import sys
from pathlib import Path

import pyarrow.parquet as pq

d = Path(sys.argv[1])
table = pq.read_table(d / "variants.parquet")
with open(d / "variants.csv", newline="") as f:
    rows = list(csv.reader(f))
header, rows = rows[0], rows[1:]
assert table.column_names == header, (table.column_names, header)
assert table.num_rows == len(rows), (table.num_rows, len(rows))
units = json.loads((d / "study.json").read_text())["units"]
meta = json.loads(table.schema.metadata[b"dicycle.units"])
assert meta == units, (meta, units)
for field in table.schema:
    unit = (field.metadata or {}).get(b"unit")
    assert (None if unit is None else unit.decode()) == units.get(field.name), field
cols = [table.column(i).to_pylist() for i in range(table.num_columns)]
for r, row in enumerate(rows):
    for c, cell in enumerate(row):
        v = cols[c][r]
        if isinstance(v, bool):
            ok = cell == ("true" if v else "false")
        elif isinstance(v, float):
            ok = float(cell) == v or (math.isnan(v) and cell.lower() == "nan")
        elif v is None:
            ok = cell == ""
        else:
            ok = cell == v
        assert ok, f"row {r}, {header[c]}: parquet {v!r}, csv {cell!r}"
print(f"{d}: {table.num_rows} rows × {table.num_columns} columns match variants.csv (pyarrow {pq.__name__})")

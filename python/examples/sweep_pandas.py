"""A sweep into pandas: seed Table 5's grid on the nonlinear model, the feasible
variants that travel furthest, and the distance at the fall as a pivot table.

    python python/examples/sweep_pandas.py [OUT_DIR]  # writes OUT_DIR/table5.csv
"""

import sys
from pathlib import Path

import dicycle

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/python")
out.mkdir(parents=True, exist_ok=True)

study = Path(__file__).resolve().parents[2] / "studies" / "table5-iteration1.toml"
s = dicycle.sweep(study, model="nonlinear")
df = s.variants  # a pandas DataFrame, one row per variant, columns as in variants.csv
print(s)
print(df[df["feasible"]].nlargest(5, "end.x")[["initial.theta", "input.force", "end.x", "max_speed.v"]])
pivot = df.pivot_table(index="initial.theta", columns="input.force", values="end.x")
print(pivot.iloc[:5, :5])
df.to_csv(out / "table5.csv", index=False)
print(f"best: {s.best}")
print(f"wrote {out / 'table5.csv'}")

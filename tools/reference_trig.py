"""Correctly rounded sin and cos for src/model/trig.rs's tests, from mpmath at 60 digits.

Writes tests/data/reference_trig.json: points spread over [-3pi/4, 3pi/4] (the inlined
range), the range's edges, the band around +-pi/2 where the reduction falls back, and
tiny arguments. Each value is the double nearest the exact result, written as its 64-bit
pattern in hex so that no decimal conversion can blur it.

    python3 tools/reference_trig.py
"""
import json
import random
import struct
from pathlib import Path

import mpmath
from mpmath.libmp import to_float

mpmath.mp.dps = 60


def bits(x: float) -> str:
    return struct.pack(">d", x).hex()


def nearest(v) -> float:
    # Round to nearest explicitly: float() would use the context's rounding mode.
    return to_float(mpmath.mpf(v)._mpf_, rnd="n")


def main() -> None:
    rng = random.Random(20261213)
    pio4 = float(mpmath.pi / 4)
    pio2 = float(mpmath.pi / 2)
    xs = [rng.uniform(-3 * pio4, 3 * pio4) for _ in range(4000)]
    xs += [rng.uniform(-1e-3, 1e-3) for _ in range(200)]
    xs += [rng.uniform(pio2 - 1e-5, pio2 + 1e-5) for _ in range(200)]
    xs += [-x for x in xs[-200:]]
    xs += [rng.uniform(-20.0, 20.0) for _ in range(300)]
    edges = [0.0, 1e-300, 5e-324, 1e-8, pio4, 3 * pio4, pio2, 1.0, 2.0, 2.356, 0.785]
    for e in edges:
        for k in range(-3, 4):
            xs.append(e + k * 2.0 ** -52 * max(abs(e), 1.0))
    xs += [-x for x in edges]
    cases = []
    for x in xs:
        m = mpmath.mpf(x)
        cases.append([bits(x), bits(nearest(mpmath.sin(m))), bits(nearest(mpmath.cos(m)))])
    out = Path(__file__).resolve().parent.parent / "tests" / "data" / "reference_trig.json"
    out.write_text(json.dumps({
        "generator": "tools/reference_trig.py",
        "mpmath": mpmath.__version__,
        "dps": mpmath.mp.dps,
        "format": "[x, sin x, cos x] as big-endian IEEE-754 hex, each the double nearest the exact value",
        "cases": cases,
    }, indent=0) + "\n")
    print(f"{len(cases)} cases -> {out}")


if __name__ == "__main__":
    main()

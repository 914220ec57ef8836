"""User problems for the bit-identity harness (module:function and cmd: problems)."""

import json
import math
import sys


def sim(x):
    """2 inputs, 2 outputs; fails with status 'error' in a corner, NaN (diverged) in another."""
    a, b = x["a"], x["b"]
    if a > 0.5 and b > 0.3:
        return {"status": "error", "reason": "corner", "y": 0.0, "z": 0.0}
    if a < -0.9:
        return {"y": math.nan, "z": 1.0}
    return {
        "y": (a - 0.2) ** 2 + 3.0 * (b + 0.1) ** 2 + 0.1 * math.sin(7 * a),
        "z": a * b + 0.5 * b,
    }


def rosen(x):
    a, b = x["a"], x["b"]
    return {"f": (1 - a) ** 2 + 100 * (b - a * a) ** 2}


if __name__ == "__main__":  # cmd: protocol: JSON object of inputs on stdin, JSON outputs on stdout
    x = json.loads(sys.stdin.read())
    print(json.dumps(sim(x)))

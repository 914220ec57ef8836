"""An external simulation for CommandProblem tests.

Reads ``{"a": .., "b": ..}`` from stdin (or the file given as last argument) and prints outputs
as JSON. ``--mode`` selects a misbehaviour: ok, list, fail, badjson, hang, status, logs, signal.
"""

import json
import os
import signal
import sys
import time

args = sys.argv[1:]
mode = "ok"
if "--mode" in args:
    mode = args[args.index("--mode") + 1]
    del args[args.index("--mode") : args.index("--mode") + 2]
x = json.load(open(args[-1])) if args else json.load(sys.stdin)
f, g = (x["a"] - 0.25) ** 2 + x["b"] ** 2, x["a"] * x["b"]
if mode == "fail":
    print("solver: matrix singular at step 17", file=sys.stderr)
    sys.exit(4)
if mode == "badjson":
    print("{not json")
    sys.exit(0)
if mode == "hang":
    time.sleep(600)
if mode == "signal":
    os.kill(os.getpid(), signal.SIGKILL)
if mode == "status":
    print(json.dumps({"status": "no_touchdown", "reason": "floated past the runway"}))
    sys.exit(0)
if mode == "logs":
    print("step 1\nstep 2")
if mode == "list":
    print(json.dumps([f, g]))
else:
    print(json.dumps({"f": f, "g": g}))

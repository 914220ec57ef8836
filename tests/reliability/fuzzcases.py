"""Hypothesis strategies for bad input to the three command lines.

Every strategy draws a :class:`Case`: an argv (with ``{dir}`` standing for a scratch directory),
files to write there first, and ``needles``: at least one of them must appear in the error
message (the name of what is wrong). Each case carries exactly one guaranteed defect on top of
otherwise valid input, so the only correct answer is exit code 2 with that message.
"""

from __future__ import annotations

import json
import math
import string
from dataclasses import dataclass, field

from hypothesis import strategies as st

from alip import ILoads

NAMES = ILoads.names()
BOUNDS = ILoads.bounds()
AERO_KEYS = ("drag", "lift", "pitch_moment")


@dataclass(frozen=True)
class Case:
    """One command line with one defect."""

    argv: tuple[str, ...]
    needles: tuple[str, ...]
    files: dict[str, bytes] = field(default_factory=dict)
    outputs: tuple[str, ...] = ()  # files (relative to {dir}) that must not be created

    def resolve(self, directory: str) -> list[str]:
        return [a.replace("{dir}", directory) for a in self.argv]


# ------------------------------------------------------------------------------ i-load files


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is JSON-compatible for printable text
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def dump(data: dict, fmt: str) -> str:
    if fmt == "json":
        return json.dumps(data)
    return "".join(f"{k} = {_toml_value(v)}\n" for k, v in data.items())


@st.composite
def valid_iloads(draw) -> dict:
    names = draw(st.lists(st.sampled_from(NAMES), unique=True, max_size=len(NAMES)))
    return {
        n: draw(st.floats(BOUNDS[n][0], BOUNDS[n][1], allow_nan=False, allow_infinity=False))
        for n in names
    }


_wrong_type = st.one_of(
    st.text(alphabet=string.ascii_letters + string.digits + " .-", max_size=6),
    st.booleans(),
    st.lists(st.integers(-5, 5), max_size=2),
    st.dictionaries(st.sampled_from("abc"), st.integers(0, 3), max_size=1),
)


def _out_of_range(name: str) -> st.SearchStrategy[float]:
    lo, hi = BOUNDS[name]
    span = hi - lo
    return st.one_of(
        st.floats(hi + 1e-3 * span, hi + 1e7, allow_nan=False),
        st.floats(lo - 1e7, lo - 1e-3 * span, allow_nan=False),
    )


_identifier = st.from_regex(r"[a-z][a-z0-9_]{0,14}", fullmatch=True).filter(
    lambda s: s not in NAMES
)


@st.composite
def bad_iloads_file(draw) -> tuple[str, bytes, tuple[str, ...]]:
    """``(suffix, content, needles)`` of an i-load file with exactly one defect."""
    fmt = draw(st.sampled_from(["json", "toml"]))
    data = draw(valid_iloads())
    kind = draw(st.sampled_from(["type", "range", "nonfinite", "extra", "syntax", "toplevel"]))
    name = draw(st.sampled_from(NAMES))
    if kind == "type":
        value = draw(_wrong_type if fmt == "toml" else st.one_of(_wrong_type, st.none()))
        data[name] = value
        needles = (name,)
    elif kind == "range":
        data[name] = draw(_out_of_range(name))
        needles = (name,)
    elif kind == "nonfinite":
        data[name] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        needles = (name,)
    elif kind == "extra":
        extra = draw(_identifier)
        data[extra] = draw(st.floats(-10, 10))
        needles = (extra,)
    if kind == "toplevel" and fmt == "json":
        text = json.dumps(
            draw(st.one_of(st.lists(st.integers(), max_size=3), st.integers(), st.text(max_size=5)))
        )
        return ".json", text.encode(), ("table", "object", "mapping", "dict", "must be")
    if kind in ("syntax", "toplevel"):
        data.setdefault(name, sum(BOUNDS[name]) / 2)
        text = dump(data, fmt)
        cut = draw(st.integers(0, len(text)))
        broken = text[:cut] + draw(st.sampled_from(["{", "= =", "\x00", '"', "[[", "}{"]))
        return f".{fmt}", broken.encode(), ("JSON" if fmt == "json" else "TOML", "UTF-8", "valid")
    return f".{fmt}", dump(data, fmt).encode(), needles


@st.composite
def alip_case(draw) -> Case:
    suffix, content, needles = draw(bad_iloads_file())
    argv = ["--iloads", "{dir}/il" + suffix]
    argv += draw(st.sampled_from([[], ["--json"]]))
    argv += ["--plot", "{dir}/ref.png"]
    return Case(tuple(argv), needles, {"il" + suffix: content}, ("ref.png", "ref.csv"))


# ------------------------------------------------------------------------------ --aero strings


@st.composite
def bad_aero(draw) -> tuple[str, tuple[str, ...]]:
    """An --aero value with one bad item among good ones."""
    good = [
        f"{k}={draw(st.floats(0.8, 1.2)):.3f}"
        for k in draw(st.lists(st.sampled_from(AERO_KEYS), unique=True, max_size=2))
    ]
    used = {g.split("=")[0] for g in good}
    free = [k for k in AERO_KEYS if k not in used]
    key = draw(st.sampled_from(free))
    kind = draw(
        st.sampled_from(
            ["unknown", "nonumber", "nonfinite", "noequals", "nonpositive", "outofrange", "twice"]
        )
    )
    if kind == "unknown":
        bad_key = draw(_identifier.filter(lambda s: s not in AERO_KEYS))
        item, needles = f"{bad_key}=1.0", (bad_key,)
    elif kind == "nonumber":
        value = draw(st.sampled_from(["abc", "1.1.1", "one", "1,2", "--", "0x"]))
        value = value.replace(",", ";")
        item, needles = f"{key}={value}", (key,)
    elif kind == "nonfinite":
        item, needles = f"{key}={draw(st.sampled_from(['nan', 'inf', '-inf', 'NaN']))}", (key,)
    elif kind == "noequals":
        item, needles = f"{key}{draw(st.sampled_from(['', '1.1', ':1.1']))}", (key,)
    elif kind == "nonpositive":
        item, needles = f"{key}={draw(st.sampled_from(['0', '-1', '-0.5', '0.0']))}", (key,)
    elif kind == "outofrange":  # the twin accepts scales in [0.5, 1.5]
        item, needles = f"{key}={draw(st.sampled_from(['3', '0.1', '1.6', '0.49', '100']))}", (key,)
    else:  # the same key twice is ambiguous
        item, needles = f"{key}=1.0,{key}=1.1", (key,)
    pos = draw(st.integers(0, len(good)))
    return ",".join(good[:pos] + [item] + good[pos:]), needles


# ----------------------------------------------------------------------------------- twin


_TWIN_FLAGS = {
    "--weight": (["x", "-5", "0", "nan", "inf"], "weight"),
    "--wind": (["x", "nan", "inf", "-inf"], "wind"),
    "--crosswind": (["nan", "inf", "abc"], "crosswind"),
    "--turbulence": (["storm", "", "LIGHT"], "turbulence"),
    "--seed": (["x", "1.5"], "seed"),
    "--iloads": (["{dir}/missing.json", "{dir}"], "iloads"),
    "--log": (["/proc/sbo-nope/log.csv"], "log"),
    "--plot": (["/proc/sbo-nope/plot.png"], "plot"),
}


@st.composite
def twin_case(draw) -> Case:
    base = ["--no-flex", "--no-slosh"] if draw(st.booleans()) else []
    base += ["--log", "{dir}/flight.csv", "--plot", "{dir}/flight.png"]
    kind = draw(st.sampled_from(["iloads", "aero", "flag", "unknown"]))
    files: dict[str, bytes] = {}
    if kind == "iloads":
        suffix, content, needles = draw(bad_iloads_file())
        files["il" + suffix] = content
        argv = ["--iloads", "{dir}/il" + suffix]
    elif kind == "aero":
        aero, needles = draw(bad_aero())
        argv = ["--aero", aero]
    elif kind == "flag":
        flag = draw(st.sampled_from(sorted(_TWIN_FLAGS)))
        values, name = _TWIN_FLAGS[flag]
        argv, needles = [flag, draw(st.sampled_from(values))], (name,)
        if flag in ("--log", "--plot"):
            base = [b for b in base if b not in ("--log", "--plot") and "{dir}" not in b]
    else:  # an unknown flag, or a flag missing its value at the end
        bad = draw(st.sampled_from(["--bogus", "--no-wind", "-x", "--seed"]))
        needles = ("unrecognized", "expected one argument", bad)
        return Case(tuple([*base, "--json", bad]), needles, files, ("flight.csv", "flight.png"))
    # a guard after the defect: if the defect is wrongly accepted the run still stops at --log
    return Case(tuple(base + argv + ["--json"]), needles, files, ("flight.csv", "flight.png"))


# -------------------------------------------------------------------------------- sbo.optimize

FAST = ("--problem", "quadratic", "--initial", "4", "--iterations", "1", "--trials", "0")
FAST += ("--starts", "4", "--steps", "5", "--quiet", "--out", "{dir}/out")

_OPT_FLAGS = {
    "--initial": ["-1", "x", "1.5", ""],
    "--iterations": ["-2", "ten"],
    "--workers": ["0", "-2", "two", "1.5"],
    "--timeout": ["nan", "-1", "inf", "abc"],
    "--seed": ["-1", "x"],
    "--starts": ["x", "-3"],
    "--steps": ["-1", "many"],
    "--trials": ["x", "-1"],
    "--problem": ["no-such-problem", "no_such_module_xyz:f", ""],
    "--config": ["{dir}/missing.toml"],
    "--store": ["/proc/sbo-nope/s.sqlite"],
    "--run-id": [""],
}


def _needle(flag: str, value: str) -> tuple[str, ...]:
    name = flag.lstrip("-")
    extra = (value,) if value and flag == "--problem" else ()
    return (name, name.replace("-", "_"), *extra)


@st.composite
def optimize_flag_case(draw) -> Case:
    kind = draw(st.sampled_from(["flag", "unknown", "exclusive", "aero", "missing_value"]))
    argv = list(FAST)
    if kind == "flag":
        flag = draw(st.sampled_from(sorted(_OPT_FLAGS)))
        value = draw(st.sampled_from(_OPT_FLAGS[flag]))
        argv += [flag, value]
        needles = _needle(flag, value)
        if flag == "--problem" and value == "":
            needles = ("problem",)
    elif kind == "unknown":
        bad = draw(st.sampled_from(["--bogus", "--iteration-count", "-z", "--resume=yes"]))
        argv.append(bad)
        needles = ("unrecognized", bad.split("=")[0], "ignored explicit argument")
    elif kind == "exclusive":
        argv += ["--resume", "--overwrite"]
        needles = ("overwrite",)
    elif kind == "aero":
        aero, needles = draw(bad_aero())
        problem = draw(st.sampled_from(["landing", "quadratic"]))
        argv = [a for a in argv if a != "quadratic"]
        argv[argv.index("--problem") + 1 : argv.index("--problem") + 1] = [problem]
        argv += ["--aero", aero, "--store", "/proc/sbo-nope/guard.sqlite"]
        if problem == "quadratic":
            needles = (*needles, "landing")
    else:
        argv.append(draw(st.sampled_from(["--initial", "--workers", "--out", "--aero"])))
        needles = ("expected one argument",)
    return Case(tuple(argv), needles, {}, ("out/results.json", "out/report.md"))


#: (section, key, raw TOML value, needles): set in an otherwise valid config
_CONFIG_KEY_DEFECTS = [
    ("bogus", "x", "1", ("bogus",)),
    ("loop", "bogus_key", "1", ("bogus_key",)),
    ("loop", "n_initial", '"ten"', ("n_initial",)),
    ("loop", "n_initial", "1.5", ("n_initial",)),
    ("loop", "n_initial", "true", ("n_initial",)),
    ("loop", "n_initial", "-3", ("n_initial",)),
    ("loop", "max_iterations", "-1", ("max_iterations",)),
    ("loop", "failure_policy", '"ignore"', ("failure_policy",)),
    ("run", "workers", "0", ("workers",)),
    ("run", "workers", '"2"', ("workers",)),
    ("run", "timeout_s", "-1.0", ("timeout",)),
    ("run", "timeout_s", "nan", ("timeout",)),
    ("run", "seed", "-1", ("seed",)),
    ("run", "problem", '""', ("problem",)),
    ("run", "problem", '"no-such-problem"', ("no-such-problem",)),
    ("search", "steps", '"x"', ("steps",)),
    ("search", "steps", "-5", ("steps",)),
    ("train", "max_epochs", "0", ("max_epochs",)),
    ("objective", "targets", "{ nope = 1.0 }", ("nope",)),
    ("objective", "alpha", "nan", ("alpha",)),
]

#: raw text appended to a valid config
_CONFIG_TEXT_DEFECTS = [
    ("run = 3\n", ("run",)),
    ("[loop\nn_initial = 4\n", ("TOML",)),
    ("[stop]\npatience = \n", ("TOML",)),
    ("[stop]\npatience = 1\npatience = 2\n", ("TOML",)),
    ("\x00\x01garbage", ("TOML", "UTF-8")),
]

_BASE_CONFIG = {
    "run": {"problem": '"quadratic"'},
    "loop": {"n_initial": "4", "max_iterations": "1"},
    "tuning": {"n_trials": "0"},
    "search": {"starts": "4", "steps": "5"},
}


def render_config(sections: dict[str, dict[str, str]]) -> str:
    return "".join(
        f"[{name}]\n" + "".join(f"{k} = {v}\n" for k, v in table.items())
        for name, table in sections.items()
    )


@st.composite
def optimize_config_case(draw) -> Case:
    sections = {k: dict(v) for k, v in _BASE_CONFIG.items()}
    if draw(st.booleans()):
        sections["train"] = {"max_epochs": "50"}
    if draw(st.integers(0, len(_CONFIG_KEY_DEFECTS) + len(_CONFIG_TEXT_DEFECTS) - 1)) < len(
        _CONFIG_KEY_DEFECTS
    ):
        section, key, value, needles = draw(st.sampled_from(_CONFIG_KEY_DEFECTS))
        sections.setdefault(section, {})[key] = value
        text = render_config(sections)
    else:
        extra, needles = draw(st.sampled_from(_CONFIG_TEXT_DEFECTS))
        text = render_config(sections) + extra
    return Case(
        ("--config", "{dir}/c.toml", "--out", "{dir}/out", "--quiet"),
        needles,
        {"c.toml": text.encode()},
        ("out/results.json", "out/report.md"),
    )

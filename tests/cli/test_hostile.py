"""The CLI contract under hostile input (the CLI-contract issue).

Every case builds its own input in ``tmp_path`` (FIFOs, symlinks, read-only directories and
crafted files it creates; never a real device node) and runs the CLI in-process over an
existing artefact: it must exit with the expected code, print exactly one stderr line starting
``fts: error:`` and no traceback, leave the old artefact byte-identical and create no file.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from ..conftest import FTS_PLANT, IFF_PLANT, one_line_error, run_fts

Build = Callable[[Path], list[str]]
CASES: list[tuple[str, Build, int]] = []
EXPECT: dict[str, str] = {}  # a case-name prefix -> what its error line must contain
OLD = b"old artefact\n"


def case(name: str, code: int = 2) -> Callable[[Build], Build]:
    def register(fn: Build) -> Build:
        CASES.append((name, fn, code))
        return fn
    return register


def many(prefix: str, argsets: list[list[str]], build: Callable[[Path, list[str]], list[str]],
         code: int = 2) -> None:
    for extra in argsets:
        CASES.append((f"{prefix} {' '.join(extra)}"[:90],
                      lambda d, e=extra: build(d, e), code))


# --- inputs every case may use --------------------------------------------------------------

# the paper's LP on the continuous loop: the cheapest design, for cases about outputs
LP = ["--method", "lp", "--loop", "continuous"]

def plant(d: Path, data: object = None) -> str:
    p = d / "plant.json"
    p.write_text(json.dumps(FTS_PLANT if data is None else data))
    return str(p)


def raw(d: Path, name: str, content: bytes | str) -> str:
    p = d / name
    p.write_bytes(content.encode() if isinstance(content, str) else content)
    return str(p)


def fifo(d: Path, name: str = "fifo") -> str:
    p = d / name
    os.mkfifo(p)
    return str(p)


CONTROLLER = {"schema": "fts.controller/3", "strategy": "custom",
              "feedback": {"num": [1.0e6, 1.0e9], "den": [1.0, 0.0]}}


def controller(d: Path, data: object = None) -> str:
    p = d / "controller.json"
    p.write_text(json.dumps(CONTROLLER if data is None else data))
    return str(p)


def sweep(d: Path, rows: int = 400, name: str = "sweep.csv", header: str = "t,u,y") -> str:
    t = np.arange(rows) / 1e4
    u = np.sin(2 * np.pi * 300 * t) + 0.3 * np.sin(2 * np.pi * 1300 * t)
    y = 1e-6 * u
    p = d / name
    np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header=header, comments="")
    return str(p)


def frf(d: Path, name: str = "frf.csv", coherence: float | None = None) -> str:
    f = np.geomspace(100, 10000, 60)
    w0 = 2 * np.pi * 3215
    s = 2j * np.pi * f
    h = 1.1e-6 * w0**2 / ((1 + 1.5e-4 * s) * (s**2 + 2 * 0.008 * w0 * s + w0**2))
    cols, head = [f, h.real, h.imag], "freq_hz,re,im"
    if coherence is not None:
        cols.append(np.full(f.size, coherence))
        head += ",coherence"
    p = d / name
    np.savetxt(p, np.column_stack(cols), delimiter=",", header=head, comments="")
    return str(p)


def out(d: Path) -> str:
    return str(d / "out.json")


# --- fts tune: options ----------------------------------------------------------------------

many("tune", [["--gain-margin", v] for v in ("abc", "0.5", "1", "-1", "nan", "inf")]
     + [["--phase-margin", v] for v in ("0", "95", "-10", "nan", "inf")]
     + [["--crossover-hz", v] for v in ("0", "-5", "inf", "nan", "1e9", "abc")]
     + [["--derivative-pole-rad-s", v] for v in ("0", "-1", "nan", "inf")]
     + [["--dob-cutoff-hz", v] for v in ("0", "nan", "-1", "inf")]
     + [["--ff-cutoff-hz", v] for v in ("-1", "0", "nan")]
     + [["--sample-rate-hz", v] for v in ("inf", "0", "-1", "nan", "1e-9")]
     + [["--grid-points", v] for v in ("1e8", "10", "0", "-1", "300000", "x")]
     + [["--discretization", "foh"], ["--strategy", "lqr"], ["--foo"], ["--use-frf"]],
     lambda d, e: ["tune", plant(d), "-o", out(d), *e])
many("tune iff", [["--damping", v] for v in ("1.2", "0", "nan", "-0.5")]
     + [["--beta", v] for v in ("1e7", "-1e9", "nan")]
     + [["--gain-margin-db", v] for v in ("-1", "nan", "0")]
     + [["--phase-margin", "95"], ["--sample-rate-hz", "0"], ["--classical", "--damping", "2"]],
     lambda d, e: ["tune", plant(d, IFF_PLANT), "--strategy", "iff", "-o", out(d), *e])


# --- fts tune: the plant file ---------------------------------------------------------------

def _mut(update: Callable[[dict], None]) -> dict:
    data = json.loads(json.dumps(FTS_PLANT))
    update(data)
    return data


BAD_PLANTS: dict[str, object] = {
    "array": [1, 2],
    "string": "plant",
    "no schema": {"units": {"input": "V", "output": "m"}},
    "unknown kind": {"schema": "fts.gizmo/1"},
    "future version": {**FTS_PLANT, "schema": "fts.plant/9"},
    "controller as plant": CONTROLLER,
    "extra field": {**FTS_PLANT, "colour": "red"},
    "gain true": _mut(lambda d: d["model"]["params"].update(gain=True)),
    "gain string": _mut(lambda d: d["model"]["params"].update(gain="1e-6")),
    "f0 negative": _mut(lambda d: d["model"]["params"].update(f0_hz=-1.0)),
    "zeta null": _mut(lambda d: d["model"]["params"].update(zeta=None)),
    "unit parsec": _mut(lambda d: d["units"].update(output="parsec")),
    "unit um": _mut(lambda d: d["units"].update(output="um")),
    "no model": {"schema": "fts.plant/1"},
    "improper": {"schema": "fts.plant/1", "model": {"num": [1, 0, 0], "den": [1, 1]}},
    "zero den": {"schema": "fts.plant/1", "model": {"num": [1.0], "den": [0.0, 0.0]}},
    "empty den": {"schema": "fts.plant/1", "model": {"num": [1.0], "den": []}},
    "unstable": {"schema": "fts.plant/1", "model": {"num": [1.0], "den": [1.0, -10.0, 1e6]}},
    "zero num": {"schema": "fts.plant/1", "model": {"num": [0.0], "den": [1.0, 10.0, 1e6]}},
    "overflow": {"schema": "fts.plant/1", "model": {"num": [1e308], "den": [1e-308, 1.0]}},
    "negative delay": _mut(lambda d: d["model"].update(delay_s=-1e-3)),
    "frf too short": {"schema": "fts.plant/1", "frf": {"freq_hz": [1.0], "re": [1.0],
                                                       "im": [0.0]}},
    "frf coherence 1.5": {"schema": "fts.plant/1", "frf": {
        "freq_hz": [1.0, 2.0], "re": [1.0, 1.0], "im": [0.0, 0.0], "coherence": [1.5, 1.0]}},
}
for _name, _data in BAD_PLANTS.items():
    CASES.append((f"tune plant {_name}",
                  lambda d, data=_data: ["tune", plant(d, data), "-o", out(d)], 2))


@case("tune plant missing")
def _(d: Path) -> list[str]:
    return ["tune", str(d / "none.json"), "-o", out(d)]


@case("tune plant is a directory")
def _(d: Path) -> list[str]:
    (d / "dir.json").mkdir()
    return ["tune", str(d / "dir.json"), "-o", out(d)]


@case("tune plant is a FIFO with no writer")
def _(d: Path) -> list[str]:
    return ["tune", fifo(d), "-o", out(d)]


@case("tune plant empty")
def _(d: Path) -> list[str]:
    return ["tune", raw(d, "e.json", ""), "-o", out(d)]


@case("tune plant not JSON")
def _(d: Path) -> list[str]:
    return ["tune", raw(d, "g.json", "{not json"), "-o", out(d)]


@case("tune plant NaN")
def _(d: Path) -> list[str]:
    return ["tune", raw(d, "n.json", json.dumps(FTS_PLANT).replace("0.008", "NaN")), "-o",
            out(d)]


@case("tune plant nested 100000 deep")
def _(d: Path) -> list[str]:
    return ["tune", raw(d, "deep.json", "[" * 100000 + "]" * 100000), "-o", out(d)]


@case("tune plant UTF-16")
def _(d: Path) -> list[str]:
    return ["tune", raw(d, "u16.json", json.dumps(FTS_PLANT).encode("utf-16")), "-o", out(d)]


@case("tune plant binary")
def _(d: Path) -> list[str]:
    return ["tune", raw(d, "bin.json", bytes(range(256)) * 4), "-o", out(d)]


@case("tune plant symlink loop")
def _(d: Path) -> list[str]:
    os.symlink(d / "loop2.json", d / "loop1.json")
    os.symlink(d / "loop1.json", d / "loop2.json")
    return ["tune", str(d / "loop1.json"), "-o", out(d)]


@case("tune mechanism artefact broken")
def _(d: Path) -> list[str]:
    return ["tune", raw(d, "m.json", json.dumps({"schema": "fts.mechanism/1"})), "-o", out(d)]


@case("tune infeasible specs", code=1)
def _(d: Path) -> list[str]:
    return ["tune", plant(d), "--crossover-hz", "3000", "--phase-margin", "80", "-o", out(d)]


@case("tune iff on a plant without force channel")
def _(d: Path) -> list[str]:
    return ["tune", plant(d), "--strategy", "iff", "-o", out(d)]


# --- fts tune: outputs ----------------------------------------------------------------------

@case("tune -o a directory")
def _(d: Path) -> list[str]:
    (d / "odir").mkdir()
    return ["tune", plant(d), *LP, "-o", str(d / "odir")]


@case("tune -o in a missing directory")
def _(d: Path) -> list[str]:
    return ["tune", plant(d), *LP, "-o", str(d / "nodir" / "c.json"), "--no-dob"]


@case("tune -o 300-character name")
def _(d: Path) -> list[str]:
    return ["tune", plant(d), *LP, "-o", str(d / ("x" * 300 + ".json"))]


@case("tune --export-c in a missing directory")
def _(d: Path) -> list[str]:
    return ["tune", plant(d), *LP, "-o", out(d), "--export-c", str(d / "nodir" / "c.h")]


@case("tune --plot in a missing directory")
def _(d: Path) -> list[str]:
    return ["tune", plant(d), *LP, "-o", out(d), "--plot", str(d / "nodir" / "n.png")]


@case("tune --plot is a directory")
def _(d: Path) -> list[str]:
    (d / "pdir").mkdir()
    return ["tune", plant(d), *LP, "-o", out(d), "--plot", str(d / "pdir")]


@case("tune --export-c same file as -o")
def _(d: Path) -> list[str]:
    return ["tune", plant(d), *LP, "-o", out(d), "--export-c", out(d)]


@case("tune -o a FIFO with no reader")
def _(d: Path) -> list[str]:
    return ["tune", plant(d), *LP, "--no-dob", "--no-ff", "-o", fifo(d, "ofifo"), "--plot",
            str(d / "out.json")]


# --- fts verify -----------------------------------------------------------------------------

def _verify(d: Path, *extra: str, c: object = None, p: object = None) -> list[str]:
    return ["verify", plant(d, p), controller(d, c), "-o", out(d), "--hysteresis", "0", *extra]


many("verify", [["--frequency-hz", v] for v in ("0", "-1", "nan", "inf", "30000", "abc")]
     + [["--amplitude", v] for v in ("abc", "-1um", "0", "5 V", "nan")]
     + [["--duration-s", v] for v in ("0", "1e6", "nan", "-1")]
     + [["--hysteresis", v] for v in ("nan", "-0.1", "0.6")]
     + [["--saturation", v] for v in ("-1", "nan")]
     + [["--noise", v] for v in ("-1nm", "abc", "1 V")]
     + [["--monte-carlo", v] for v in ("-1", "1e8", "100000")]
     + [["--seed", "-1"], ["--scenario", "zigzag"], ["--plot-format", "gif"],
        ["--open-loop-unstable-poles", "-1"], ["--tracking-error-max", "abc"],
        ["--gain-margin-min", "x"], ["--use-frf"]]
     + [["--sample-rate-hz", v] for v in ("0", "-1", "nan", "inf", "abc", "1e12")]
     + [["--computation-delay-samples", v] for v in ("-1", "1000", "x", "1.5")]
     + [["--hold-delay-s", v] for v in ("-1", "nan", "inf", "1e-3")]
     + [["--gain-margin-min", v] for v in ("nan", "-1", "inf")]
     + [["--overshoot-max-pct", v] for v in ("nan", "-1", "0")]
     + [["--settling-band-pct", v] for v in ("0", "100", "nan")]
     + [["--steady-state-error-max", v] for v in ("abc", "-1nm", "1 V")]
     + [["--settling-time-max-s", "inf"], ["--dob-phase-margin-min-deg", "nan"]],
     lambda d, e: _verify(d, *e))

BAD_CONTROLLERS: dict[str, object] = {
    "empty blocks": {**CONTROLLER, "discrete": {"sample_rate_hz": 5e4, "method": "tustin",
                                                "blocks": {}}},
    "sos rows of 3": {**CONTROLLER, "discrete": {"sample_rate_hz": 5e4, "method": "tustin",
                                                 "blocks": {"feedback": {
                                                     "num": [1.0], "den": [1.0],
                                                     "sos": [[1.0, 0.0, 0.0]]}}}},
    "sample rate 1e-9": {**CONTROLLER, "discrete": {"sample_rate_hz": 1e-9, "method": "tustin",
                                                    "blocks": {"feedback": {
                                                        "num": [1.0], "den": [1.0],
                                                        "sos": [[1, 0, 0, 1, 0, 0]]}}}},
    "unknown strategy": {**CONTROLLER, "strategy": "lqg"},
    "schema v9": {**CONTROLLER, "schema": "fts.controller/9"},
    "units mismatch": {**CONTROLLER, "plant_units": {"input": "V", "output": "rad"}},
    "feedback improper": {**CONTROLLER, "feedback": {"num": [1, 0, 0], "den": [1, 0]}},
    "iff without iff block": {**CONTROLLER, "strategy": "iff"},
}
for _name, _data in BAD_CONTROLLERS.items():
    CASES.append((f"verify controller {_name}", lambda d, data=_data: _verify(d, c=data), 2))


_DISCRETE = {**CONTROLLER, "discrete": {"sample_rate_hz": 5e4, "method": "tustin", "blocks": {
    "feedback": {"num": [1.0], "den": [1.0], "sos": [[1, 0, 0, 1, 0, 0]]}}}}


@case("verify --sample-rate-hz other than the controller's blocks")
def _(d: Path) -> list[str]:
    return _verify(d, "--sample-rate-hz", "40e3", c=_DISCRETE)


@case("verify only one file")
def _(d: Path) -> list[str]:
    return ["verify", controller(d), "-o", out(d)]


@case("verify a plant that is a controller")
def _(d: Path) -> list[str]:
    return ["verify", controller(d), controller(d), "-o", out(d)]


@case("verify second plant invalid")
def _(d: Path) -> list[str]:
    bad = d / "bad.json"
    bad.write_text(json.dumps({**FTS_PLANT, "model": {"num": [1.0], "den": [0.0, 1.0]}}))
    return ["verify", plant(d), str(bad), controller(d), "-o", out(d)]


@case("verify spec inner_loop_margins not a boolean")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements]\ninner_loop_margins = 1\n"))


@case("verify spec step key under the sine scenario")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements.scenarios.sine]\n"
                                                 "overshoot_max_pct = 10\n"))


@case("verify spec settling band 0")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements]\nsettling_band_pct = 0\n"))


@case("verify plant FRF-only without --use-frf")
def _(d: Path) -> list[str]:
    f = [100.0, 200.0, 400.0]
    return _verify(d, p={"schema": "fts.plant/1", "frf": {"freq_hz": f, "re": [1.0] * 3,
                                                          "im": [0.0] * 3}})


@case("verify controller missing")
def _(d: Path) -> list[str]:
    return ["verify", plant(d), str(d / "none.json"), "-o", out(d)]


@case("verify controller FIFO")
def _(d: Path) -> list[str]:
    return ["verify", plant(d), fifo(d), "-o", out(d)]


@case("verify spec missing")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", str(d / "none.toml"))


@case("verify spec FIFO")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", fifo(d))


@case("verify spec invalid TOML")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements\nx ="))


@case("verify spec unknown key")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements]\nphase_margin = 50\n"))


@case("verify spec string value")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements]\nphase_margin_min_deg = 'a'\n"))


@case("verify spec UTF-16")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements]\n".encode("utf-16")))


@case("verify spec non-UTF-8")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", b"[requirements]\n# \xff\xfe\n"))


@case("verify spec unknown scenario")
def _(d: Path) -> list[str]:
    return _verify(d, "--spec", raw(d, "r.toml", "[requirements.scenarios.zigzag]\n"
                                                 "tracking_error_max_m = 1e-6\n"))


@case("verify --plots is a file")
def _(d: Path) -> list[str]:
    return _verify(d, "--plots", raw(d, "p", "file"))


@case("verify --plots in a missing parent")
def _(d: Path) -> list[str]:
    return _verify(d, "--plots", str(d / "a" / "b"))


@case("verify --junit in a missing directory")
def _(d: Path) -> list[str]:
    return _verify(d, "--junit", str(d / "nodir" / "j.xml"))


@case("verify --junit same as -o")
def _(d: Path) -> list[str]:
    return _verify(d, "--junit", out(d))


# --- fts identify ---------------------------------------------------------------------------

def _ident(d: Path, data: str, *extra: str) -> list[str]:
    return ["identify", data, "-o", out(d), *extra]


many("identify", [["--fs", v] for v in ("inf", "0", "-1", "nan", "1e12")]
     + [["--fmin", "4000", "--fmax", "100"], ["--fmin", "-1"], ["--fmin", "nan"],
        ["--fmin", "9000"], ["--fmax", "0"]]
     + [["--period-samples", v] for v in ("0", "-7", "1", "100000")]
     + [["--skip-periods", v] for v in ("-1", "10000")]
     + [["--model", "foo"], ["--model", "rational"], ["--model", "rational", "--poles", "0"],
        ["--model", "rational", "--poles", "-1"], ["--model", "rational", "--poles", "1000"],
        ["--model", "rational", "--poles", "2", "--zeros", "5"],
        ["--model", "rational", "--zeros", "-1", "--poles", "2"], ["--order", "manual"],
        ["--input-unit", "parsec"], ["--output-unit", "V"], ["--time-col", "missing"],
        ["--input-col", "nope"]],
     lambda d, e: _ident(d, sweep(d), *e))

BAD_CSV: dict[str, str | bytes] = {
    "empty": "",
    "header only": "t,u,y\n",
    "no header": "0,1,2\n1,2,3\n",
    "bad number": "t,u,y\n0,1,x\n1,2,3\n",
    "NaN value": "t,u,y\n" + "".join(f"{i},{i % 3},nan\n" for i in range(40)),
    "missing column": "t,u\n" + "".join(f"{i},{i % 3}\n" for i in range(40)),
    "ragged rows": "t,u,y\n0,1,2\n1,2\n",
    "non-uniform time": "t,u,y\n" + "".join(f"{i * i},{i % 3},{i}\n" for i in range(40)),
    "decreasing time": "t,u,y\n" + "".join(f"{40 - i},{i % 3},{i}\n" for i in range(40)),
    "constant input": "t,u,y\n" + "".join(f"{i},1,{i}\n" for i in range(40)),
    "short record": "t,u,y\n0,1,2\n1,2,3\n2,0,1\n",
    "non-UTF-8": b"t,u,y\n0,1,\xff\n",
    "UTF-16": "t,u,y\n0,1,2\n".encode("utf-16"),
    "one endless line": b"t,u,y\n" + b"1," * 60000,
    "unit conflict": "t,u,y_um\n" + "".join(f"{i},{i % 3},{i}\n" for i in range(40)),
    "time unit volts": "t_V,u,y\n" + "".join(f"{i},{i % 3},{i}\n" for i in range(40)),
    "ambiguous column": "t,u,y_um,y_nm\n" + "".join(f"{i},{i % 3},{i},{i}\n" for i in range(40)),
    "FRF coherence 1.5": "freq_hz,re,im,coherence\n" + "".join(
        f"{10 + i},1,0,1.5\n" for i in range(20)),
    "FRF decreasing": "freq_hz,re,im\n" + "".join(f"{100 - i},1,0\n" for i in range(20)),
    "FRF negative sigma": "freq_hz,re,im,sigma\n" + "".join(f"{10 + i},1,0,-1\n"
                                                             for i in range(20)),
    "FRF no re/im": "freq_hz,gain\n" + "".join(f"{10 + i},1\n" for i in range(20)),
    "FRF zero response": "freq_hz,re,im\n" + "".join(f"{10 + i},0,0\n" for i in range(20)),
    # values no measurement has: their squares leave the floating-point range (the first
    # had been an internal LinAlgError, the others blamed the band or the order)
    "FRF at 1e308 Hz": "freq_hz,re,im\n" + "".join(f"{10 + i},1,0.1\n" for i in range(19))
    + "1e308,1,0.1\n",
    "FRF response 1e300": "freq_hz,re,im\n" + "".join(
        f"{10 + i},{1e300 / (1 + i)},1e299\n" for i in range(20)),
    "FRF response 1e-300": "freq_hz,re,im\n" + "".join(
        f"{10 + i},{1e-300 / (1 + i)},1e-301\n" for i in range(20)),
    "series 1e307": "t,u,y\n" + "".join(f"{i * 1e-4},{np.sin(i / 3) * 1e307},{np.cos(i / 3)}\n"
                                       for i in range(400)),
    "series 1e-310": "t,u,y\n" + "".join(f"{i * 1e-4},{np.sin(i / 3)},{np.cos(i / 3) * 1e-310}\n"
                                        for i in range(400)),
    "series FRF 1e-200": "t,u,y\n" + "".join(
        f"{i * 1e-4},{np.sin(i / 3) * 1e100},{np.cos(i / 3) * 1e-100}\n" for i in range(400)),
    "UTF-16 without BOM": "t,u,y\n0,1,2\n".encode("utf-16-le"),
}
for _name, _content in BAD_CSV.items():
    extra = ["--output-unit", "m"] if _name == "unit conflict" else []
    CASES.append((f"identify csv {_name}",
                  lambda d, c=_content, e=extra: _ident(d, raw(d, "d.csv", c), *e), 2))


@case("identify data missing")
def _(d: Path) -> list[str]:
    return _ident(d, str(d / "none.csv"))


@case("identify data FIFO")
def _(d: Path) -> list[str]:
    return _ident(d, fifo(d, "data.csv"))


@case("identify data directory")
def _(d: Path) -> list[str]:
    (d / "dd.csv").mkdir()
    return _ident(d, str(d / "dd.csv"))


def _npz(d: Path, **arrays: object) -> str:
    p = d / "d.npz"
    np.savez(p, **arrays)  # type: ignore[arg-type]
    return str(p)


_U = np.sin(np.arange(200) / 3.0)
BAD_NPZ: dict[str, dict[str, object]] = {
    "string fs": {"u": _U, "y": _U, "fs": np.array("fast")},
    "empty fs": {"u": _U, "y": _U, "fs": np.array([])},
    "negative fs": {"u": _U, "y": _U, "fs": np.array(-1000.0)},
    "complex u": {"u": _U + 1j, "y": _U, "fs": np.array(1e3)},
    "bool y": {"u": _U, "y": _U > 0, "fs": np.array(1e3)},
    "missing y": {"u": _U, "fs": np.array(1e3)},
    "no time or fs": {"u": _U, "y": _U},
    "lengths differ": {"u": _U, "y": _U[:50], "fs": np.array(1e3)},
    "two fs": {"u": _U, "y": _U, "fs": np.array([1e3, 2e3])},
}
for _name, _arrays in BAD_NPZ.items():
    CASES.append((f"identify npz {_name}", lambda d, a=_arrays: _ident(d, _npz(d, **a)), 2))


@case("identify npz corrupt")
def _(d: Path) -> list[str]:
    return _ident(d, raw(d, "c.npz", b"PK\x03\x04garbage"))


@case("identify npz pickled object")
def _(d: Path) -> list[str]:
    p = d / "o.npz"
    np.savez(p, u=np.array([{"a": 1}], dtype=object), y=_U, fs=np.array(1e3))
    return _ident(d, str(p))


@case("identify mat cell and struct")
def _(d: Path) -> list[str]:
    from scipy.io import savemat

    p = d / "c.mat"
    savemat(p, {"u": np.array([["a", "b"]], dtype=object), "y": {"field": 1.0},
                "fs": 1e3})
    return _ident(d, str(p))


@case("identify mat corrupt")
def _(d: Path) -> list[str]:
    return _ident(d, raw(d, "c.mat", b"MATLAB 5.0 MAT-file garbage" + bytes(200)))


# --- fts excite / simulate ------------------------------------------------------------------

many("excite", [["--kind", "noise"], ["--f-start", "-1"], ["--f-stop", "40000"],
                ["--f-start", "500", "--f-stop", "100"], ["--duration", "0"],
                ["--duration", "-1"], ["--duration", "nan"], ["--duration", "1e6"],
                ["--fs", "0"], ["--fs", "inf"], ["--amplitude", "0"], ["--amplitude", "nan"],
                ["--kind", "multisine", "--periods", "0"],
                ["--kind", "multisine", "--periods", "-1"],
                ["--kind", "multisine", "--seed", "-1"], ["--duration", "1e-5"]],
     lambda d, e: ["excite", "-o", out(d), *e])

many("simulate", [["--noise", v] for v in ("-1", "abc", "nan%", "-5%")]
     + [["--hysteresis", v] for v in ("0.7", "nan", "-0.1")] + [["--seed", "-1"]],
     lambda d, e: ["simulate", plant(d), raw(d, "exc.csv", "t,u\n" + "".join(
         f"{i / 1e4},{np.sin(i / 5.0)}\n" for i in range(100))), "-o", out(d), *e])


@case("simulate FRF-only plant")
def _(d: Path) -> list[str]:
    p = plant(d, {"schema": "fts.plant/1", "frf": {"freq_hz": [1.0, 2.0], "re": [1.0, 1.0],
                                                   "im": [0.0, 0.0]}})
    return ["simulate", p, sweep(d), "-o", out(d)]


@case("simulate excitation without u")
def _(d: Path) -> list[str]:
    return ["simulate", plant(d), raw(d, "e.csv", "t,v\n0,1\n1,2\n"), "-o", out(d)]


# --- fts optimize ---------------------------------------------------------------------------

def _opt(d: Path, toml: str | None, *extra: str) -> list[str]:
    args = ["optimize", "--evaluate", "-o", out(d), *extra]
    if toml is not None:
        args.insert(1, raw(d, "c.toml", toml))
    return args


BAD_CONFIGS = {
    "invalid TOML": "[design\n",
    "unknown table": "[colours]\nred = 1\n",
    "unknown key": "[targets]\nstroke = 1\n",
    "negative E": "[material]\nE = -206e9\n",
    "zero rho": "[material]\nrho = 0\n",
    "nu 0.7": "[material]\nnu = 0.7\n",
    "E string": "[material]\nE = 'steel'\n",
    "bounds reversed": "[bounds]\nR = [2e-3, 1e-3]\n",
    "bounds not pair": "[bounds]\nR = [1e-3]\n",
    "template traversal": "[template]\nname = '../x'\n",
    "template absolute": "[template]\nname = '/etc/passwd'\n",
    "template number": "[template]\nname = 3\n",
    "template unknown parameter": "[template]\nwidth = 1e-2\n",
    "thin hinge": "[design]\nt_c = 0.1e-3\n",
    "negative length": "[design]\nl_p = -1e-3\n",
    "alpha 1": "[design]\nalpha = 1.2\n",
    "negative weight": "[weights]\nstroke = -1\n",
    "zero target": "[targets]\nf_hz = 0\n",
    "nan": "[design]\nR = nan\n",
    "inf": "[targets]\nstroke_m = inf\n",
}
for _name, _toml in BAD_CONFIGS.items():
    CASES.append((f"optimize config {_name}", lambda d, t=_toml: _opt(d, t), 2))

many("optimize", [["--maxiter", "0"], ["--maxiter", "1e5"], ["--popsize", "1"],
                  ["--popsize", "1000000"], ["--workers", "0"], ["--workers", "-1"],
                  ["--workers", "1000"], ["--seed", "-1"], ["--tolerance", "abc"],
                  ["--tolerance", "-1um"], ["--tolerance", "1"], ["--pareto", "-1"],
                  ["--pareto", "1000000000"], ["--fe-plane", "foo"],
                  ["--plot", "conv.png"]],
     lambda d, e: _opt(d, None, *e))


@case("optimize config FIFO")
def _(d: Path) -> list[str]:
    return ["optimize", fifo(d, "c.toml"), "--evaluate", "-o", out(d)]


@case("optimize --plot-fe is a file")
def _(d: Path) -> list[str]:
    return _opt(d, None, "--plot-fe", raw(d, "f", "x"))


# --- fts demo, schema, and the shell --------------------------------------------------------

@case("demo --out is a file")
def _(d: Path) -> list[str]:
    return ["demo", "--out", raw(d, "demo-out", "a file")]


@case("demo --out in a missing parent")
def _(d: Path) -> list[str]:
    return ["demo", "--out", str(d / "a" / "b"), "--json"]


@case("schema unknown kind")
def _(d: Path) -> list[str]:
    return ["schema", "gizmo"]


@case("unknown command")
def _(d: Path) -> list[str]:
    return ["launch"]


@case("tune without its argument")
def _(d: Path) -> list[str]:
    return ["tune"]


# --- the second hostile sweep (2026-12-15): each was exit 0 or an internal error -----------

many("tune (sweep 2)", [["--notch-hz", "30000"], ["--notch-hz", "0"], ["--lowpass-hz", "1e9"],
                        ["--controller-gain-above-hz", "-5"], ["--sample-rate-hz", "1e15"],
                        ["--plot", "x.bmp"], ["--plot", "sweep.csv"]],
     lambda d, e: ["tune", plant(d), *LP, "-o", out(d), *[str(d / x) if x.endswith(
         (".bmp", ".csv")) else x for x in e]])
many("tune iff (sweep 2)", [["--integral-gain", v] for v in ("0", "-1", "nan")],
     lambda d, e: ["tune", plant(d, IFF_PLANT), "--strategy", "iff", "-o", out(d), *e])
many("verify (sweep 2)", [["--phase-margin-min-deg", "400"], ["--gain-margin-min", "0.5"],
                          ["--amplitude", "1e300m"], ["--noise", "2m"],
                          ["--tracking-error-max", "0.5parsec"], ["--amplitude", "5kHz"]],
     lambda d, e: _verify(d, *e))
for _key, _val in (("phase_margin_min_deg", "-50"), ("crossover_min_hz", "0"),
                   ("gain_margin_min", "0.1"), ("tracking_error_max_m", "-1"),
                   ("phase_margin_min_deg", "1000"), ("monte_carlo_stable_fraction_min", "2")):
    CASES.append((f"verify spec {_key} = {_val}", lambda d, k=_key, v=_val: _verify(
        d, "--spec", raw(d, "s.toml", f"[requirements]\n{k} = {v}\n")), 2))
many("identify (sweep 2)", [["--fmax", "1e9"], ["--fmin", "6000"], ["--output-unit", "Hz"],
                            ["--input-unit", "bogus"], ["--plot", "bode.xyz"]],
     lambda d, e: _ident(d, sweep(d), *[str(d / x) if x.endswith(".xyz") else x for x in e]))


def _sim(d: Path, model: dict) -> list[str]:
    p = plant(d, {"schema": "fts.plant/2", "units": {"input": "V", "output": "m"},
                  "model": model})
    return ["simulate", p, _excitation(d), "-o", out(d)]


many("tune option with no effect", [
    ["--notch-width", "0.3"], ["--dob-cutoff-hz", "800", "--no-dob"],
    ["--ff-cutoff-hz", "2000", "--no-ff"], ["--damping", "0.5"],
    ["--open-loop-unstable-poles", "1"], ["--open-loop-integrators", "1"]],
    lambda d, e: ["tune", plant(d), *LP, "-o", out(d), *e])
many("tune iff option with no effect", [["--gain-margin", "3"], ["--crossover-hz", "100"],
                                        ["--classical", "--beta", "-0.1"]],
     lambda d, e: ["tune", plant(d, IFF_PLANT), "--strategy", "iff", "-o", out(d), *e])
many("excite chirp option with no effect", [["--seed", "3"], ["--periods", "2"]],
     lambda d, e: ["excite", "-o", out(d), *e])
many("identify fts3 option with no effect", [["--poles", "3"], ["--order", "auto"],
                                             ["--max-order", "10"]],
     lambda d, e: _ident(d, sweep(d), *e))

CASES += [
    ("identify a ragged CSV row", lambda d: _ident(d, raw(d, "rag.csv", "t,u,y\n" + "".join(
        f"{i / 1e4},{np.sin(i / 5)},{np.sin(i / 5) * 1e-6}\n" for i in range(300))
        + "0.03,1,2,3\n")), 2),
    ("tune a plant with a duplicate key", lambda d: ["tune", raw(d, "dup.json", json.dumps(
        FTS_PLANT)[:-1] + ', "schema": "fts.plant/2"}'), "-o", out(d)], 2),
    ("simulate --noise 5%%", lambda d: ["simulate", plant(d), _excitation(d), "--noise", "5%%",
                                        "-o", out(d)], 2),
    ("tune --computation-delay-samples 2 --loop continuous", lambda d: [
        "tune", plant(d), "--loop", "continuous", "--computation-delay-samples", "2",
        "-o", out(d)], 2),
    ("simulate an unstable plant", lambda d: _sim(d, {"num": [1.0], "den": [1.0, -1000.0]}), 2),
    ("simulate a delay longer than the record",
     lambda d: _sim(d, {"num": [1.0], "den": [1e-3, 1.0], "delay_s": 100.0}), 2),
    ("simulate an 81-pole plant", lambda d: _sim(
        d, {"num": [1.0], "den": [float(x) for x in np.poly(-np.arange(1.0, 82.0))]}), 2),
    ("demo --out ''", lambda d: ["demo", "--out", "", "-q"], 2),
    ("optimize a 1 km hinge radius", lambda d: _opt(d, "[design]\nR = 1e3\n"), 2),
]


# --- the third hostile sweep (issue 25) ------------------------------------------------------

def _lp(d: Path, *extra: str) -> list[str]:
    """The cheapest tune, for cases about its outputs."""
    return ["tune", plant(d), *LP, "-q", *extra]


def _ghost(d: Path, rel: str) -> str:
    """``rel`` under ``d`` as the user typed it (kept as a string: a Path would normalise
    a trailing '/' or '/.' away, which is what these cases are about)."""
    return f"{d}/{rel}"


# paths the OS reads otherwise than their normalised form
many("tune -o (sweep 3)", [["out.json/"], ["out.json/."], ["out.json/.."], ["newdir/"],
                           ["nosuchdir/../c.json"], ["plant.json/"], ["plant.json/x.json"]],
     lambda d, e: _lp(d, "-o", _ghost(d, e[0])))
many("tune outputs (sweep 3)", [["--plot", "n.png/"], ["--export-c", "c.h/."],
                                ["--plot", "nosuchdir/../n.png"]],
     lambda d, e: _lp(d, "-o", out(d), e[0], _ghost(d, e[1])))
CASES += [
    ("tune -o ''", lambda d: _lp(d, "-o", ""), 2),
    ("tune --output=", lambda d: _lp(d, "--output="), 2),
    ("tune --export-c ''", lambda d: _lp(d, "-o", out(d), "--export-c", ""), 2),
    ("tune its plant as plant.json/", lambda d: ["tune", plant(d) + "/", *LP, "-o", out(d)], 2),
    ("verify --junit j.xml/", lambda d: _verify(d, "--junit", _ghost(d, "j.xml/")), 2),
    ("identify -o p.json/.", lambda d: ["identify", sweep(d), "-o", _ghost(d, "p.json/.")], 2),
    ("optimize --plant-out p.json/", lambda d: _opt(d, None, "--plant-out",
                                                    _ghost(d, "p.json/")), 2),
]


@case("verify --plots a symlink loop")
def _(d: Path) -> list[str]:
    (d / "loop").symlink_to(d / "loop")
    return _verify(d, "--plots", str(d / "loop"))


@case("optimize --plot-fe a symlink loop")
def _(d: Path) -> list[str]:
    (d / "loop").symlink_to(d / "loop")
    return _opt(d, None, "--plot-fe", str(d / "loop"))


@case("tune -o a dangling symlink into a missing directory")
def _(d: Path) -> list[str]:
    (d / "link.json").symlink_to(d / "missing" / "c.json")
    return _lp(d, "-o", str(d / "link.json"))


# outputs the --plots directory would overwrite (it may exist already or be made)
def _plots_clash(d: Path, plots: str, *extra: str, made: bool = True) -> list[str]:
    if made:
        (d / plots).mkdir()
    return _verify(d, "--plots", str(d / plots), *[
        str(d / x) if x.split("/")[0] == plots else x for x in extra])


many("verify into its --plots (sweep 3)", [
    ["-o", "pl/report.md"], ["--junit", "pl/report.html"], ["--junit", "pl/loop_bode.png"],
    ["--plot-format", "svg", "--junit", "pl/nyquist.svg"], ["-o", "pl/anything.png"]],
    lambda d, e: _plots_clash(d, "pl", *e))
CASES += [
    ("verify --plots and -o the same new name",
     lambda d: _plots_clash(d, "pl", "-o", "pl", made=False), 2),
    ("optimize -o inside --plot-fe", lambda d: (d / "fe").mkdir() or _opt(
        d, None, "--plot-fe", str(d / "fe"), "--plot-mode", str(d / "fe" / "mesh.png")), 2),
]

# one standard output per run
many("tune two outputs to stdout", [["-o", "-", "--export-c", "-"], ["-o", "-", "--plot", "-"],
                                    ["--json", "--plot", "-"], ["--json", "--export-c", "-"]],
     lambda d, e: _lp(d, *e))
many("verify two outputs to stdout", [["-o", "-", "--junit", "-"], ["--json", "--junit", "-"]],
     lambda d, e: _verify(d, *e))
CASES += [
    ("identify -o - --plot -", lambda d: ["identify", sweep(d), "-o", "-", "--plot", "-"], 2),
    ("optimize -o - --plant-out -", lambda d: _opt(d, None, "-o", "-", "--plant-out", "-"), 2),
]


# a FIFO without a reader beside standard output: nothing reaches stdout
@case("tune -o - --export-c a FIFO without a reader")
def _(d: Path) -> list[str]:
    return _lp(d, "-o", "-", "--export-c", fifo(d))


@case("verify --json --junit a FIFO without a reader")
def _(d: Path) -> list[str]:
    return _verify(d, "--json", "--junit", fifo(d))


# CSV lines beyond the 64 KiB bound, wherever they are
def _long_line_csv(d: Path, where: str) -> str:
    rows = [f"{i / 1e4},{np.sin(i / 5)},{np.sin(i / 5) * 1e-6}" for i in range(400)]
    if where == "header":
        text = "t,u,y," + ",".join(f"c{i}" for i in range(12000)) + "\n" + "\n".join(
            r + ",0" * 12000 for r in rows) + "\n"
    else:  # one long data line in the middle, well inside the first block
        rows[200] = f"0.02,1,{'0' * 100 * 1024}"
        text = "t,u,y\n" + "\n".join(rows) + ("\n" if where == "data" else "")
    return raw(d, "long.csv", text)


many("identify a CSV with a long line", [["header"], ["data"], ["last data, no newline"]],
     lambda d, e: ["identify", _long_line_csv(d, e[0]), "-o", out(d)])

# what the third sweep's errors must say (the cases' names begin with these)
EXPECT.update({
    "tune -o (sweep 3) out.json/": "found a directory path",
    "tune -o (sweep 3) newdir/": "found a directory path",
    "tune -o (sweep 3) nosuchdir/../c.json": "directory does not exist",
    "tune -o (sweep 3) plant.json/x.json": "not a directory",
    "tune outputs (sweep 3) --plot n.png/": "found a directory path",
    "tune outputs (sweep 3) --export-c c.h/.": "found a directory path",
    "tune outputs (sweep 3) --plot nosuchdir": "directory does not exist",
    "tune -o ''": "-o: expected a value, found an empty string",
    "tune --output=": "--output: expected a value, found an empty string",
    "tune --export-c ''": "--export-c: expected a value, found an empty string",
    "tune its plant as plant.json/": "found a directory path",
    "verify --junit j.xml/": "found a directory path",
    "identify -o p.json/.": "found a directory path",
    "optimize --plant-out p.json/": "found a directory path",
    "verify --plots a symlink loop": "symbolic links",
    "optimize --plot-fe a symlink loop": "symbolic links",
    "tune -o a dangling symlink": "directory does not exist",
    "verify into its --plots": "a file the plots directory receives",
    "verify --plots and -o the same new name": "the plots directory is also the artefact",
    "optimize -o inside --plot-fe": "a file the FE plots directory receives",
    "tune two outputs to stdout": "standard output is already the",
    "verify two outputs to stdout": "standard output is already the",
    "identify -o - --plot -": "standard output is already the",
    "optimize -o - --plant-out -": "standard output is already the",
    "tune -o - --export-c a FIFO": "a FIFO with no reader",
    "verify --json --junit a FIFO": "a FIFO with no reader",
    "identify a CSV with a long line": "at most 65536 bytes",
    "identify csv FRF at 1e308 Hz": "expected frequencies of at most 1e+09 Hz",
    "identify csv FRF response 1e300": "expected magnitudes of at most 1e+150",
    "identify csv FRF response 1e-300": "expected magnitudes of at least 1e-150",
    "identify csv series 1e307": "column 'u': expected magnitudes of at most 1e+150",
    "identify csv series 1e-310": "column 'y': expected magnitudes of at least 1e-150",
    "identify csv series FRF 1e-200": "expected an FRF of magnitude 1e-150 to 1e+150 m/V",
    "identify csv UTF-16": "expected UTF-8 text, found UTF-16 or UTF-32 text",
})


@pytest.mark.parametrize("cmd", [["schema", "controller"], ["excite", "-o", "-", "-q"]])
def test_closed_stdout_is_one_line(cmd, tmp_path: Path):
    """Started with standard output closed (``>&-``): one line, exit 2 (was an internal
    AttributeError)."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "fts_tool", *cmd], cwd=tmp_path, text=True,
                       capture_output=False, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       close_fds=True, preexec_fn=lambda: os.close(1), timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("fts: error: stdout:") and "closed" in r.stderr


@pytest.mark.parametrize("cmd", [["schema", "plant"], ["excite", "-o", "-", "-q"]])
def test_broken_pipe_is_one_line(cmd, tmp_path: Path):
    """Standard output is a pipe whose reader has already gone (``| true`` that won the
    race): one line, exit 2, no second 'Exception ignored' line from the final flush."""
    import subprocess
    import sys

    read_end, write_end = os.pipe()
    os.close(read_end)  # every write to the pipe now fails with EPIPE
    try:
        r = subprocess.run([sys.executable, "-m", "fts_tool", *cmd], cwd=tmp_path,
                           stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write_end)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("fts: error: stdout:") and "Broken pipe" in r.stderr


@pytest.mark.parametrize("name, build, code", CASES, ids=[c[0] for c in CASES])
def test_hostile_input(name: str, build: Build, code: int, tmp_path: Path):
    """One run per case: the old artefact at out.json must survive byte-identical and no other
    file may appear (a new output, a temporary file, a half-written plot)."""
    target = tmp_path / "out.json"
    args = build(tmp_path)
    if not target.exists():
        target.write_bytes(OLD)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = run_fts(*args)
    assert r.code == code, (args, r.code, r.stderr)
    assert one_line_error(r), r.stderr
    assert r.stdout == ""  # a failed run gives standard output nothing
    for prefix, text in EXPECT.items():
        if name.startswith(prefix):
            assert text in r.stderr, r.stderr
    assert target.read_bytes() == OLD
    after = sorted(p.name for p in tmp_path.iterdir())
    assert after == before, set(after) ^ set(before)


def test_case_count():
    assert len(CASES) >= 150


def test_failed_verification_writes_its_report(tmp_path: Path):
    """Exit 1 is a result, not an error: the report is written (it says what failed)."""
    from fts_tool.artefacts import dumps_artefact, parse_artefact
    from fts_tool.tuning.pid import tune_pid

    p = plant(tmp_path)
    c = tmp_path / "c.json"
    c.write_text(dumps_artefact(tune_pid(parse_artefact(FTS_PLANT, "plant"), dob_cutoff_hz=None,
                                         ff_cutoff_hz=None).artefact))
    target = tmp_path / "out.json"
    target.write_bytes(OLD)
    r = run_fts("verify", p, str(c), "-o", str(target), "-q", "--phase-margin-min-deg", "89")
    assert r.code == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith("FAILED phase_margin_deg")
    rep = json.loads(target.read_text())
    assert not rep["passed"] and [ch["name"] for ch in rep["checks"] if not ch["passed"]] == [
        "phase_margin_deg"]


def _same_file(d: Path, src: str, how: str) -> str:
    """``src`` again: by path, through ``..``, a symlink or a hard link."""
    s = Path(src)
    if how == "path":
        return src
    if how == "dotdot":
        (d / "sub").mkdir(exist_ok=True)
        return str(d / "sub" / ".." / s.name)
    link = d / f"{how}-{s.name}"
    if how == "symlink":
        link.symlink_to(s)
    else:
        os.link(s, link)
    return str(link)


def _excitation(d: Path) -> str:
    t = np.arange(400) / 1e4
    p = d / "exc.csv"
    np.savetxt(p, np.column_stack([t, np.sin(2 * np.pi * 300 * t)]), delimiter=",",
               header="t,u", comments="")
    return str(p)


INPUT_AS_OUTPUT: list[tuple[str, Callable[[Path], tuple[list[str], str]]]] = [
    ("simulate -o its excitation", lambda d: (
        ["simulate", plant(d), (e := _excitation(d)), "-o"], e)),
    ("simulate -o its plant", lambda d: (
        ["simulate", (p := plant(d)), _excitation(d), "-o"], p)),
    ("identify -o its data", lambda d: (["identify", (s := sweep(d)), "-q", "-o"], s)),
    ("tune -o its plant", lambda d: (["tune", (p := plant(d)), *LP, "-q", "-o"], p)),
    ("tune --export-c its plant", lambda d: (
        ["tune", (p := plant(d)), *LP, "-q", "-o", str(d / "c.json"), "--export-c"], p)),
    ("verify -o its controller", lambda d: (
        ["verify", plant(d), (c := controller(d)), "-q", "-o"], c)),
    ("verify --junit its plant", lambda d: (
        ["verify", (p := plant(d)), controller(d), "-q", "-o", str(d / "v.json"), "--junit"],
        p)),
]


@pytest.mark.parametrize("how", ["path", "dotdot", "symlink", "hardlink"])
@pytest.mark.parametrize("name, build", INPUT_AS_OUTPUT, ids=[c[0] for c in INPUT_AS_OUTPUT])
def test_an_output_that_is_an_input_is_refused(name, build, how, tmp_path: Path):
    """An output naming a file the run reads (by any path to it) would replace the input:
    exit 2, one line naming both, the input unchanged and nothing else written."""
    args, src = build(tmp_path)
    before_bytes = Path(src).read_bytes()
    target = _same_file(tmp_path, src, how)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = run_fts(*args, target)
    assert r.code == 2 and one_line_error(r), r.stderr
    assert "is the input" in r.stderr and Path(src).name in r.stderr
    assert Path(src).read_bytes() == before_bytes
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_library_calls_may_rewrite_what_they_read(tmp_path: Path):
    """Outside a CLI run nothing is guarded: a script may update a plant file in place."""
    from fts_tool.artefacts import load_artefact, save_artefact

    p = Path(plant(tmp_path))
    art = load_artefact(p, "plant")
    save_artefact(art, p)
    assert load_artefact(p, "plant") == art

"""snakephase for Python against the `snakephase` command line: the same
arguments give the same numbers, to the last bit, and the same messages."""

import csv
import inspect
import json
import re
import signal
import struct
import threading
import time

import numpy as np
import pytest

import snakephase as sp

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

KIN_GAITS = ["a1=0.3*cos(t)+0.4", "a2=0.3*cos(t+pi/6)-0.4"]
ORBIT_GAITS = ["a1=0.4+0.3*cos(t)", "a2=-0.4+0.3*cos(t+2*pi/3)"]


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def without(d, *keys):
    return {k: v for k, v in d.items() if k not in keys}


def same_bits(a, b):
    """Equal arrays, bit for bit (NaN where both are NaN)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    assert a.shape == b.shape
    return np.array_equal(a.view(np.uint64), b.view(np.uint64))


# --- field -------------------------------------------------------------


@pytest.mark.parametrize("engine", ["cpu", "gpu"])
def test_field_matches_the_cli_npy(cli, engine):
    flags = ["--links", "4", "--commanded", "1,3", "--res", "33x17", "--range", "-2:2.5,-1.5:1"]
    flags += ["--set", "a2=0.2", "--component", "dA_x,A_y,det"]
    if engine == "cpu":
        flags.append("--cpu")
    cli("field", *flags, "--npy", "f.npy")
    got = sp.field(
        links=4,
        commanded=(1, 3),
        res=(33, 17),
        range=((-2.0, 2.5), (-1.5, 1.0)),
        set={"a2": 0.2},
        component=["dA_x", "A_y", "det"],
        cpu=engine == "cpu",
    )
    assert list(got) == ["dA_x", "A_y", "det"]
    for name, f in got.items():
        stored = np.load(cli.cwd / f"f_{name}.npy")
        mask = np.load(cli.cwd / f"f_{name}_mask.npy").astype(bool)
        sidecar = json.loads((cli.cwd / f"f_{name}.json").read_text())
        assert f.values.dtype == np.float64
        assert np.array_equal(f.mask, mask)
        expect = stored.astype(np.float64)
        expect[~mask] = np.nan
        assert same_bits(f.values, expect), name
        assert without(f.meta, "values", "mask", "command_line") == without(
            sidecar, "values", "mask", "command_line"
        )
        assert f.meta["values"] is None
        x = sidecar["x"]
        assert same_bits(f.x, x["lo"] + np.arange(x["n"]) * ((x["hi"] - x["lo"]) / (x["n"] - 1)))
        assert f.x[0] == -2.0 and f.y[-1] == 1.0
    assert got["A_y"].values.shape == (17, 33, 2)
    assert got["dA_x"].values.shape == (17, 33)


def test_one_component_gives_one_field():
    f = sp.field(res=16, cpu=True)
    assert isinstance(f, sp.Field)
    assert f.component == "dA_x" and f.values.shape == (16, 16)
    assert np.isnan(f.values[~f.mask]).all() and np.isfinite(f.values[f.mask]).all()


# --- simulations -------------------------------------------------------


def test_simulate_kinematic_matches_the_cli(cli):
    cli(
        "simulate", "kinematic", "--links", "5", "--commanded", "1,2",
        "--gait", KIN_GAITS[0], "--gait", KIN_GAITS[1], "--init", "a3=0.4",
        "--init", "a4=-0.4", "--t-end", "12", "--dt-out", "0.05", "--rates",
        "--frame", "com", "--csv", "run.csv", "--summary", "run.json",
    )
    run = sp.simulate_kinematic(
        links=5, commanded=(1, 2), gait=KIN_GAITS, init={"a3": 0.4, 4: -0.4},
        t_end=12, dt_out=0.05, rates=True, frame="com",
    )
    header, rows = read_csv(cli.cwd / "run.csv")
    assert run.columns == header
    assert same_bits(run.data, np.array(rows, dtype=np.float64))
    assert same_bits(run.t, run.column("t"))
    summary = json.loads((cli.cwd / "run.json").read_text())
    assert without(run.summary, "command_line", "provenance") == without(
        summary, "command_line", "provenance"
    )
    assert run.ending == summary["ending"] == {"kind": "completed"}


def test_simulate_dynamic_matches_the_cli(cli):
    cli(
        "simulate", "dynamic", "--links", "4", "--gait", "a1=0.5*sin(2*t)",
        "--spring", "0.3", "--t-end", "6", "--dt-out", "0.02",
        "--csv", "run.csv", "--summary", "run.json",
    )
    run = sp.simulate_dynamic(links=4, gait="a1=0.5*sin(2*t)", spring=0.3, t_end=6, dt_out=0.02)
    header, rows = read_csv(cli.cwd / "run.csv")
    assert run.columns == header and "da1" in header
    assert same_bits(run.data, np.array(rows, dtype=np.float64))
    summary = json.loads((cli.cwd / "run.json").read_text())
    assert without(run.summary, "command_line", "provenance") == without(
        summary, "command_line", "provenance"
    )
    assert run.ending == summary["ending"]


def test_a_run_shows_as_its_figure(cli):
    run = sp.simulate_kinematic(gait=KIN_GAITS, t_end=7, dt_out=0.05)
    png = run._repr_png_()
    assert png.startswith(PNG_SIGNATURE)
    width, height = struct.unpack(">II", png[16:24])
    assert width > 100 and height > 100
    cli(
        "simulate", "kinematic", "--gait", KIN_GAITS[0], "--gait", KIN_GAITS[1],
        "--t-end", "7", "--dt-out", "0.05", "--png", "run.png",
    )
    (cli.cwd / "py.png").write_bytes(png)
    c = sp.compare(cli.cwd / "run.png", cli.cwd / "py.png")
    assert c["within"] and c["mean"] == 0.0, c


# --- orbits ------------------------------------------------------------


def test_orbit_kinematic_matches_the_cli(cli):
    cli(
        "orbit", "kinematic", "--links", "4", "--gait", ORBIT_GAITS[0],
        "--gait", ORBIT_GAITS[1], "--starts", "3", "--json", "o.json",
    )
    orbits = sp.orbit_kinematic(links=4, gait=ORBIT_GAITS, starts=3)
    expect = json.loads((cli.cwd / "o.json").read_text())["orbits"]
    assert orbits == expect
    assert len(orbits) >= 1


def test_orbit_dynamic_matches_the_cli(cli):
    flags = ["--links", "3", "--amplitude", "0.6", "--omega", "2", "--spring", "0.5"]
    cli("orbit", "dynamic", *flags, "--json", "o.json")
    orbits = sp.orbit_dynamic(links=3, amplitude=0.6, omega=2, spring=0.5)
    expect = json.loads((cli.cwd / "o.json").read_text())["orbits"]
    assert orbits == expect
    assert len(orbits) >= 1


# --- optimisation ------------------------------------------------------


def test_optimize_kinematic_matches_the_cli(cli):
    tomllib = pytest.importorskip("tomllib")
    cli(
        "optimize", "kinematic", "--links", "4", "--commanded", "1,2", "--harmonics", "1",
        "--amplitude-max", "0.7", "--budget", "152", "--out", "best.toml", "--log", "log.csv",
    )
    best, log = sp.optimize_kinematic(
        links=4, commanded=(1, 2), harmonics=1, amplitude_max=0.7, budget=152
    )
    assert best == tomllib.loads((cli.cwd / "best.toml").read_text())
    header, rows = read_csv(cli.cwd / "log.csv")
    assert list(log.dtype.names) == header
    assert len(log) == len(rows)
    for got, row in zip(log, rows):
        assert [str(got["iteration"]), str(got["evaluations"])] == row[:2]
        assert got["best"] == float(row[2]) and got["mean"] == float(row[3])
        assert [str(got["feasible"]), got["stage"]] == row[4:]


def test_optimize_dynamic_matches_the_cli(cli):
    tomllib = pytest.importorskip("tomllib")
    flags = ["--links", "3", "--omega", "2", "--harmonics", "1", "--amplitude-max", "0.6"]
    p = cli("optimize", "dynamic", *flags, "--budget", "40", "--out", "best.toml", check=False)
    if p.returncode != 0:
        # The search's own minimum budget, as the command line words it.
        need = int(re.search(r"the (\d+) the search needs", p.stderr).group(1))
        cli("optimize", "dynamic", *flags, "--budget", str(need), "--out", "best.toml")
    else:
        need = 40
    best, log = sp.optimize_dynamic(links=3, omega=2, harmonics=1, amplitude_max=0.6, budget=need)
    assert best == tomllib.loads((cli.cwd / "best.toml").read_text())
    assert log["evaluations"][-1] <= need


# --- figures and compare -----------------------------------------------


def test_figure_matches_the_cli(cli):
    assert "fig04" in sp.figure_ids() and "supp-fig1" in sp.figure_ids()
    png = sp.figure("supp-fig1", quick=True)
    assert png.startswith(PNG_SIGNATURE)
    cli("figures", "supp-fig1", "--quick", "--out-dir", "figs")
    (cli.cwd / "py.png").write_bytes(png)
    c = sp.compare(cli.cwd / "figs" / "supp-fig1.png", cli.cwd / "py.png")
    assert c["mean"] == 0.0 and c["p999"] == 0.0 and c["within"], c


def test_compare_matches_the_cli(cli, tmp_path):
    a = sp.figure("supp-fig1", quick=True)
    b = sp.figure("supp-fig1", quick=True, scale=1.0, width_in=6.5)
    (tmp_path / "a.png").write_bytes(a)
    (tmp_path / "b.png").write_bytes(b)
    same = sp.compare(tmp_path / "a.png", tmp_path / "a.png")
    assert same["mean"] == 0.0 and same["within"]
    assert same["limits"] == {"mean": pytest.approx(0.001), "p999": pytest.approx(0.05)}
    p = cli("compare", "a.png", "a.png", "--mean", "0.5")
    assert "within" in p.stdout
    # Different sizes: the command line's message.
    if struct.unpack(">II", a[16:24]) != struct.unpack(">II", b[16:24]):
        p = cli("compare", "a.png", "b.png", check=False)
        assert p.returncode == 2
        with pytest.raises(ValueError) as e:
            sp.compare(tmp_path / "a.png", tmp_path / "b.png")
        assert str(e.value) == cli_message(p)


# --- errors ------------------------------------------------------------


def cli_message(p):
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), p.stderr
    return line[len("error: "):]


@pytest.mark.parametrize(
    "call, argv",
    [
        (lambda: sp.field(links=1, cpu=True), ["field", "--links", "1", "--cpu"]),
        (lambda: sp.field(res="12q", cpu=True), ["field", "--res", "12q", "--cpu"]),
        (lambda: sp.field(component="dA_q", cpu=True), ["field", "--component", "dA_q", "--cpu"]),
        (lambda: sp.field(bogus=3), ["field", "--bogus", "3"]),
        (
            lambda: sp.simulate_kinematic(gait=KIN_GAITS),
            ["simulate", "kinematic", "--gait", KIN_GAITS[0], "--gait", KIN_GAITS[1]],
        ),
        (
            lambda: sp.simulate_kinematic(gait=["a1=signum(t)", "a2=t"], t_end=1),
            ["simulate", "kinematic", "--gait", "a1=signum(t)", "--gait", "a2=t", "--t-end", "1"],
        ),
        (
            lambda: sp.orbit_kinematic(gait=ORBIT_GAITS, starts=0),
            ["orbit", "kinematic", "--gait", ORBIT_GAITS[0], "--gait", ORBIT_GAITS[1], "--starts", "0"],
        ),
        (
            lambda: sp.optimize_kinematic(4, (1, 2), 0, 0.7),
            ["optimize", "kinematic", "--links", "4", "--commanded", "1,2", "--harmonics", "0",
             "--amplitude-max", "0.7", "--out", "best.toml"],
        ),
        (lambda: sp.figure("fig99"), ["figures", "fig99"]),
    ],
)
def test_bad_arguments_raise_value_error_with_the_cli_message(cli, call, argv):
    p = cli(*argv, check=False)
    assert p.returncode == 2, p.stderr
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == cli_message(p)


def test_file_outputs_are_refused():
    with pytest.raises(ValueError, match="--npy"):
        sp.field(npy="x.npy", cpu=True)
    with pytest.raises(ValueError, match="--csv"):
        sp.simulate_kinematic(gait=KIN_GAITS, t_end=1, csv="x.csv")


def test_a_failure_while_working_raises_runtime_error(cli):
    # Every candidate infeasible: the command line exits with 1.
    flags = ["--links", "4", "--commanded", "1,2", "--harmonics", "1", "--amplitude-max", "0.7"]
    p = cli("optimize", "kinematic", *flags, "--det-min", "0.9", "--budget", "152",
            "--out", "b.toml", check=False)
    assert p.returncode == 1, p.stderr
    with pytest.raises(RuntimeError) as e:
        sp.optimize_kinematic(4, (1, 2), 1, 0.7, det_min=0.9, budget=152)
    assert str(e.value) == cli_message(p)


def test_ctrl_c_interrupts_a_long_call():
    # Python's own Ctrl-C handler, whatever this process inherited: a shell
    # starts background jobs with SIGINT ignored, and Python then installs
    # none.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    # 216 lattice starts: about 11 s uninterrupted on an idle 2-core machine,
    # so the signal at 0.5 s lands mid-call however loaded the machine is.
    timer = threading.Timer(0.5, signal.raise_signal, [signal.SIGINT])
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sp.orbit_kinematic(links=6, gait=ORBIT_GAITS, starts=6, period=6.283185307179586)
        assert time.monotonic() - t0 < 5.0
    finally:
        timer.join()
        signal.signal(signal.SIGINT, previous)


# --- the signatures' defaults are the command line's -------------------


def help_defaults(cli, *words):
    text = cli(*words, "--help").stdout
    out = {}
    for m in re.finditer(r"--([a-z0-9-]+)[^\n]*\n((?:(?!\n\s*--)[\s\S])*?)\[default: ([^\]]+)\]", text):
        out[m.group(1).replace("-", "_")] = m.group(3)
    return out


@pytest.mark.parametrize(
    "fn, words",
    [
        (sp.field, ["field"]),
        (sp.orbit_kinematic, ["orbit", "kinematic"]),
        (sp.optimize_kinematic, ["optimize", "kinematic"]),
        (sp.optimize_dynamic, ["optimize", "dynamic"]),
        (sp.simulate_kinematic, ["simulate", "kinematic"]),
    ],
)
def test_defaults_are_the_cli_defaults(cli, fn, words):
    defaults = help_defaults(cli, *words)
    checked = 0
    for name, p in inspect.signature(fn).parameters.items():
        if p.default is inspect.Parameter.empty or p.default is None or p.default is False:
            continue
        if p.kind is inspect.Parameter.VAR_KEYWORD or name not in defaults:
            continue
        flag = sp._argv(**{name: p.default})[0].split("=", 1)[1]
        assert flag == defaults[name] or float(flag) == float(defaults[name]), (name, flag)
        checked += 1
    if words == ["field"]:
        assert checked >= 6


# --- the design study --------------------------------------------------


def load_design_study(monkeypatch):
    """The example as a module importable by name (in the pool's workers too)."""
    import importlib
    import pathlib

    monkeypatch.syspath_prepend(str(pathlib.Path(__file__).resolve().parents[1] / "examples"))
    return importlib.import_module("design_study")


def test_design_study_on_two_robots_through_a_process_pool(monkeypatch):
    import concurrent.futures
    import multiprocessing

    ds = load_design_study(monkeypatch)
    todo = [t for t in ds.tasks([4, 5], budget=152) if t[1] == (1, 2)]
    assert [t[0] for t in todo] == [4, 5]
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx) as ex:
        rows = ds.study(ex, todo)
    serial = [ds.best_gait(t) for t in todo]
    for got, want in zip(rows, serial):
        assert without(got, "seconds") == without(want, "seconds")
        assert got["displacement"] > 0
    text = ds.table(rows)
    assert len(text.splitlines()) == 3 and "1,2" in text


def test_the_stubs_match_the_functions():
    import ast
    import pathlib

    stub = ast.parse((pathlib.Path(sp.__file__).parent / "__init__.pyi").read_text())
    stubbed = {n.name: n for n in stub.body if isinstance(n, ast.FunctionDef)}
    assert set(stubbed) == {n for n in sp.__all__ if callable(getattr(sp, n)) and not isinstance(getattr(sp, n), type)}
    for name, node in stubbed.items():
        params = inspect.signature(getattr(sp, name)).parameters
        args = node.args
        names = [a.arg for a in args.args + args.kwonlyargs]
        if args.kwarg:
            names.append(args.kwarg.arg)
        assert names == list(params), name
        defaults = [ast.literal_eval(d) for d in args.defaults]
        given = [p.default for p in params.values() if p.default is not inspect.Parameter.empty]
        assert defaults == given, name

"""The Python package against the command (issue 17): the API's scorecards are the command's
scores.json byte for byte, a DataFrame scores exactly as the same trace in a CSV file, every
bad input of tests/it/bad_input.rs raises ``InertiaScoreError`` with the command's message,
and ``simulate`` hands over numpy arrays without a copy per sample.

The command is ``$INERTIA_SCORE_BIN`` (``.ci/run`` sets the Rust build's binary), else the
wheel's own ``inertia-score``. The bad inputs are the folders that ``cargo test`` writes with
``INERTIA_SCORE_RECORD_BAD_INPUTS=DIR``, read from ``$INERTIA_SCORE_BAD_INPUTS``; without them
that test skips, visibly, except under ``CI=true``, where it fails.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import inertia_score as isc

ROOT = Path(__file__).resolve().parents[2]
SUITE = ROOT / "test-profiles/suites/frades2-paper.toml"
UNIT_FIXED = ROOT / "test-profiles/units/frades2-fixed-speed.toml"
UNIT_KD8 = ROOT / "test-profiles/units/frades2-dfim-kd8.toml"
RAMP = ROOT / "test-profiles/profiles/rocof-2hz-1s.toml"
ON_CI = os.environ.get("CI") == "true"


def command() -> str:
    exe = os.environ.get("INERTIA_SCORE_BIN") or shutil.which("inertia-score", path=os.path.dirname(sys.executable))
    assert exe, "no inertia-score command: set INERTIA_SCORE_BIN or install the wheel"
    return exe


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([command(), *map(str, args)], cwd=cwd, capture_output=True, text=True)


# --- the API equals the command -------------------------------------------------------------


def test_the_bundled_suite_scores_as_the_command(tmp_path: Path) -> None:
    done = cli("run", SUITE, "--out", tmp_path / "cmd", "--format", "json")
    assert done.returncode == 1, done.stderr  # 8 of 26 cases fail a verdict on purpose
    expected = (tmp_path / "cmd/scores.json").read_text(encoding="utf-8")
    card = isc.run(SUITE)
    assert card.to_json() == expected
    assert card.to_dict() == json.loads(expected)
    assert not card.passed and card.suite == "frades2-paper" and len(card.cases) == 26
    assert sum(not c["pass"] for c in card.cases) == 8
    # With a folder, the API writes the command's report.
    isc.run(SUITE, out=tmp_path / "api", formats=["json", "csv"])
    assert (tmp_path / "api/scores.json").read_text(encoding="utf-8") == expected
    assert (tmp_path / "api/frades2-dfim-kd8/rocof-2hz-1s/trace.csv").is_file()
    assert not (tmp_path / "api/index.html").exists()


def test_the_scorecard_shows_the_suite_matrix() -> None:
    html = isc.run(SUITE)._repr_html_()
    assert 'id="matrix"' in html and "✗ FAIL: 8 of 26 cases fail a check" in html
    assert html.count('data-pass="false"') == 8 and html.count('data-pass="true"') == 18
    assert "<html" not in html


def test_predict_is_the_command_s_json() -> None:
    args = ["--tau-m", "7.9", "--rated-mw", "395", "--rocof", "2", "--window", "1", "--omega1", "314.5"]
    done = cli("predict", *args, "--json")
    assert done.returncode == 0, done.stderr
    got = isc.predict(7.9, 395, 2, window_s=1, omega1=314.5)
    assert got == json.loads(done.stdout)
    # X-Val: the paper's eq. (7), falling frequency, 122.2 MW for Frades 2 (README example).
    assert round(got["prediction"]["eq7_falling_mw"], 1) == 122.2


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A trace of the dfim unit written by the command's `simulate`, in its own folder."""
    d = tmp_path_factory.mktemp("rec")
    done = cli("simulate", "--unit", UNIT_KD8, "--profile", RAMP, "--step", "0.002", "--out", "trace.csv", cwd=d)
    assert done.returncode == 0, done.stderr
    return d


@pytest.mark.parametrize("profile", [RAMP, None], ids=["profile", "detected"])
def test_a_dataframe_scores_as_the_same_csv(recorded: Path, profile: Path | None) -> None:
    pd = pytest.importorskip("pandas")
    out = f"out-{'p' if profile else 'd'}"
    args = ["score", "--trace", "trace.csv", "--unit", UNIT_KD8, "--out", out, "--format", "json"]
    done = cli(*args, *(["--profile", profile] if profile else []), cwd=recorded)
    assert done.returncode in (0, 1), done.stderr
    expected = (recorded / out / "scores.json").read_text(encoding="utf-8")
    # pandas parses floats to the nearest double (round trip), as the core's reader does.
    df = pd.read_csv(recorded / "trace.csv")
    card = isc.score(df, UNIT_KD8, profile, name="trace.csv")
    assert card.to_json() == expected
    window = card.to_dict()["cases"][0]["windows"][0]
    assert window["tau_eff_s"] is not None
    # Time as the index, other column names mapped, a text column: the same scores.
    df2 = df.rename(columns={"time_s": "t", "frequency_hz": "f", "power_mw": "p"}).set_index("t")
    df2["note"] = "x"
    card2 = isc.score(df2, UNIT_KD8, profile, columns={"time": "t", "frequency": "f", "power": "p"}, name="trace.csv")
    case, case2 = card.to_dict()["cases"][0], card2.to_dict()["cases"][0]
    assert case2["windows"] == case["windows"] and case2["verdicts"] == case["verdicts"]
    checks = case2["data_quality"]["checks"]
    assert any("column `note` is not numeric" in c["detail"] for c in checks), checks


def test_a_dataframe_with_datetimes_and_a_span_scores_as_seconds(recorded: Path) -> None:
    """A historian's table: the time as pandas datetimes (with a UTC offset) instead of seconds,
    and a collapse after the event cut off with ``span``. It scores as the seconds, to the
    rounding of the clock."""
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(recorded / "trace.csv")
    want = isc.score(df, UNIT_KD8, RAMP, name="trace.csv").to_dict()["cases"][0]
    stamped = df.copy()
    # Whole nanoseconds, as a recorder stamps them (from float seconds pandas rounds some 1 ns off).
    ns = pd.to_timedelta((df["time_s"] * 1e9).round().astype("int64"), unit="ns")
    stamped["time_s"] = pd.Timestamp("2025-04-28 12:32:00", tz="Europe/Madrid") + ns
    # The recorder's last row: the bus is dead, the frequency reads 0.
    dead = stamped.iloc[[-1]].copy()
    dead["time_s"] += pd.Timedelta(seconds=1)
    dead["frequency_hz"] = 0.0
    stamped = pd.concat([stamped, dead], ignore_index=True)
    with pytest.raises(isc.InertiaScoreError, match="frequency"):
        isc.score(stamped, UNIT_KD8, RAMP, name="trace.csv")
    end = float(df["time_s"].iloc[-1])
    got = isc.score(stamped, UNIT_KD8, RAMP, name="trace.csv", span=f":{end}").to_dict()["cases"][0]
    # The simulation's clock is 1 + i·h in floating point, the stamps' whole nanoseconds: a few
    # ulps apart, and the scores with them.
    for key in ("windows", "verdicts"):
        assert len(got[key]) == len(want[key]), key
        for w, v in zip(got[key], want[key]):
            assert w.keys() == v.keys()
            for k in v:
                if isinstance(v[k], float):
                    assert w[k] == pytest.approx(v[k], rel=1e-9, abs=1e-12), (key, k)
                else:
                    assert w[k] == v[k], (key, k)
    details = {c["check"]: c["detail"] for c in got["data_quality"]["checks"]}
    assert "2025-04-28T10:32:00.000000000Z" in details["time stamps"], details
    assert details["span"].startswith(f"scored 0 s to {end:g} s"), details


def test_a_consumption_positive_table_scores_with_power_sign(recorded: Path) -> None:
    """A pump recorder's sign: the power negated scores backwards with a warning naming the flag,
    and with ``power_sign="consumption"`` exactly as the trace in its own convention."""
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(recorded / "trace.csv")
    want = isc.score(df, UNIT_KD8, RAMP, name="trace.csv").to_dict()["cases"][0]
    flipped = df.copy()
    flipped["power_mw"] = -flipped["power_mw"]
    if "mech_power_mw" in flipped:
        flipped["mech_power_mw"] = -flipped["mech_power_mw"]
    raw = isc.score(flipped, UNIT_KD8, name="trace.csv").to_dict()["cases"][0]
    warn = [c for c in raw["data_quality"]["checks"] if c["check"] == "power direction"]
    assert warn and warn[0]["status"] == "warn" and "--power-sign consumption" in warn[0]["detail"], warn
    got = isc.score(flipped, UNIT_KD8, RAMP, name="trace.csv", power_sign="consumption").to_dict()["cases"][0]
    assert got["windows"] == want["windows"]
    assert got["verdicts"] == want["verdicts"]
    with pytest.raises(isc.InertiaScoreError, match="--power-sign"):
        isc.score(flipped, UNIT_KD8, RAMP, name="trace.csv", power_sign="sideways")


def test_a_simulated_trace_scores_as_its_csv(recorded: Path) -> None:
    trace = isc.simulate(UNIT_KD8, RAMP, step_s=0.002)
    done = cli("score", "--trace", "trace.csv", "--unit", UNIT_KD8, "--profile", RAMP, "--out", "o", cwd=recorded)
    assert done.returncode in (0, 1), done.stderr
    assert isc.score(trace, UNIT_KD8, RAMP).to_json() == (recorded / "o/scores.json").read_text(encoding="utf-8")


def test_validate_is_the_command_s(recorded: Path, tmp_path: Path) -> None:
    rec = recorded / "trace.csv"
    done = cli("validate", "--unit", UNIT_KD8, "--recording", rec, "--out", tmp_path / "cmd", "--format", "json")
    assert done.returncode == 0, done.stdout + done.stderr
    v = isc.validate(UNIT_KD8, rec)
    assert v.to_json() == (tmp_path / "cmd/validation.json").read_text(encoding="utf-8")
    assert v.passed and bool(v) and v.to_dict()["pass"] is True
    # Without step_s, the longest step the unit allows (the DFIM's 5 ms); a given one is kept.
    assert v.to_dict()["step_s"] == 0.005
    assert isc.validate(UNIT_KD8, rec, step_s=0.002).to_dict()["step_s"] == 0.002
    assert "PASS: the model reproduces the recording" in v.summary
    # The unit with K_d halved does not reproduce it: a result (the command's exit 1), not an error.
    halved = UNIT_KD8.read_text(encoding="utf-8").replace("kd_s = 8.0", "kd_s = 4.0", 1)
    bad = isc.validate(halved, rec)
    assert not bad.passed and "FAIL" in bad.summary
    # A recording without a frequency channel: the command's exit-2 message.
    (tmp_path / "nofreq.csv").write_text("time_s,power_mw\n0,1\n1,1\n", encoding="utf-8")
    done = cli("validate", "--unit", UNIT_KD8, "--recording", tmp_path / "nofreq.csv", "--out", tmp_path / "o2")
    assert done.returncode == 2
    with pytest.raises(isc.InertiaScoreError) as e:
        isc.validate(UNIT_KD8, tmp_path / "nofreq.csv")
    assert str(e.value) == done.stderr.strip().removeprefix("error: ")


def test_a_dataframe_with_bad_samples_is_refused_naming_the_line() -> None:
    pd = pytest.importorskip("pandas")
    df = isc.simulate(UNIT_FIXED, RAMP, step_s=0.01).to_pandas()
    df.loc[149, "frequency_hz"] = 0.05
    with pytest.raises(isc.InertiaScoreError) as e:
        isc.score(df, UNIT_FIXED, RAMP, name="bad.csv")
    # X-Val: the message of tests/it/bad_input.rs for the same sample in a CSV file (line 151).
    assert str(e.value) == (
        "`bad.csv` is not a valid trace file: line 151: frequency (`frequency_hz`) is 0.05 Hz, outside [25, 75] Hz "
        "(±50 % of the unit's nominal 50 Hz): a recorder fault or a wrong sample"
    )
    df.loc[149, "frequency_hz"] = float("nan")
    with pytest.raises(isc.InertiaScoreError, match="line 151"):
        isc.score(df, UNIT_FIXED, RAMP, name="bad.csv")
    assert isinstance(pd.DataFrame, type)


# --- simulate -------------------------------------------------------------------------------


def test_simulate_returns_numpy_arrays_of_the_command_s_trace(recorded: Path) -> None:
    trace = isc.simulate(UNIT_KD8, RAMP, step_s=0.002)
    header = (recorded / "trace.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    assert list(trace.columns) == header
    rows = np.loadtxt(recorded / "trace.csv", delimiter=",", skiprows=1)
    for k, name in enumerate(header):
        a = trace[name]
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1
        # The array owns no copy: its memory is the Rust vector, held by its base object.
        assert not a.flags["OWNDATA"] and a.base is not None
        assert np.array_equal(a, rows[:, k]), name
    assert len(trace) == 10001 and trace.time_s[-1] == 20.0
    assert trace.speed_rpm is not None and "mech_power_mw" in trace.channels
    # X-Val: a RoCoF of -2 Hz/s from 1 s to 2 s (the profile rocof-2hz-1s.toml).
    assert trace.frequency_hz[0] == 50.0 and abs(trace.frequency_hz[trace.time_s == 2.0][0] - 48.0) < 1e-9
    pd = pytest.importorskip("pandas")
    df = trace.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == header and len(df) == 10001


def test_a_unit_as_dict_or_toml_text_is_the_file() -> None:
    import tomllib

    text = UNIT_FIXED.read_text(encoding="utf-8")
    by_path = isc.simulate(UNIT_FIXED, RAMP, step_s=0.01)
    for unit in (text, tomllib.loads(text)):
        got = isc.simulate(unit, RAMP, step_s=0.01)
        assert all(np.array_equal(got[k], by_path[k]) for k in by_path.columns)
    bad = tomllib.loads(text)
    bad["tau_m_s"] = 1e308
    with pytest.raises(isc.InertiaScoreError) as e:
        isc.simulate(bad, RAMP)
    assert str(e.value).startswith("invalid unit file `<unit dict>`:\n  - tau_m_s: must be in [0.01, 100] s")
    with pytest.raises(isc.InertiaScoreError) as e:
        isc.simulate(text.replace("tau_m_s = 7.9 ", "tau_m_s = 1e308 "), RAMP)
    assert str(e.value).startswith("invalid unit file `<unit TOML text>`:")


# --- check ----------------------------------------------------------------------------------


def test_check_is_the_command_s(tmp_path: Path) -> None:
    base = ROOT / "reports/baseline/frades2-paper/scores.json"
    card = isc.run(SUITE)
    card.write(tmp_path / "new.json")
    done = cli("check", "--baseline", base, tmp_path / "new.json", "--tolerances", SUITE)
    assert done.returncode == 0, done.stdout + done.stderr
    res = isc.check(base, tmp_path / "new.json", SUITE)
    assert not res.regressed and res and res.text == done.stdout
    assert not isc.check(base, card, SUITE).regressed
    worse = card.to_dict()
    # A window that delivers its declared inertia now delivers half of it.
    w = next(w for c in worse["cases"] for w in c["windows"] if abs((w.get("dp_ratio") or 0) - 1) < 0.05)
    w["dp_ratio"] = 0.5 * w["dp_ratio"]
    (tmp_path / "worse.json").write_text(json.dumps(worse), encoding="utf-8")
    res = isc.check(base, tmp_path / "worse.json", SUITE)
    assert res.regressed and "REGRESSED" in res.text and "<testsuite" in res.junit
    with pytest.raises(isc.InertiaScoreError, match="cannot read `.*missing.json`"):
        isc.check(base, tmp_path / "missing.json")


# --- every bad input of the command's tests -------------------------------------------------


def bad_input_cases() -> list[Path]:
    d = os.environ.get("INERTIA_SCORE_BAD_INPUTS")
    return sorted(p for p in Path(d).iterdir() if p.is_dir()) if d and Path(d).is_dir() else []


def call(args: list[str]) -> None:
    """Runs the API call that a command line asks for; fails on a flag it does not map."""
    args = list(args)
    limits = {}
    while args[0].startswith("--"):
        flag = args.pop(0)
        limits[{"--max-steps": "max_steps", "--max-memory-mb": "max_memory_mb"}[flag]] = int(args.pop(0))
    cmd, pos, opts = args.pop(0), [], {}
    while args:
        a = args.pop(0)
        if a.startswith("--"):
            opts[a] = args.pop(0)
        else:
            pos.append(a)
    num = lambda k: float(opts.pop(k)) if k in opts else None  # noqa: E731
    if cmd == "run":
        fmt, out = opts.pop("--format", "json").split(","), opts.pop("--out", None)
        call_ = lambda: isc.run(pos[0], out=out, formats=fmt, **limits)  # noqa: E731
    elif cmd == "score":
        trace, unit, profile, out = opts.pop("--trace"), opts.pop("--unit"), opts.pop("--profile", None), opts.pop("--out", None)
        kw = dict(required_tau_s=num("--required-tau"), min_rocof_hz_per_s=num("--min-rocof"))
        call_ = lambda: isc.score(trace, unit, profile, out=out, **kw, **limits)  # noqa: E731
    elif cmd == "simulate":
        unit, profile, step = opts.pop("--unit"), opts.pop("--profile"), num("--step") or 0.001
        opts.pop("--out", None)  # the API returns the trace; the refusal comes before any output
        call_ = lambda: isc.simulate(unit, profile, step, **limits)  # noqa: E731
    elif cmd == "predict":
        a = (num("--tau-m"), num("--rated-mw"), num("--rocof"))
        kw = {k: v for k, v in dict(window_s=num("--window"), omega1=num("--omega1"), nominal_hz=num("--nominal-hz")).items() if v is not None}
        call_ = lambda: isc.predict(*a, **kw)  # noqa: E731
    else:
        raise AssertionError(f"no API call for `{cmd}`: map it here")
    assert not opts and len(pos) == (1 if cmd == "run" else 0), f"unmapped arguments {opts} {pos}"
    call_()


def test_every_bad_input_raises_the_command_s_message(monkeypatch: pytest.MonkeyPatch) -> None:
    cases = bad_input_cases()
    if not cases:
        msg = "no recorded bad inputs: run `INERTIA_SCORE_RECORD_BAD_INPUTS=DIR cargo test --test it bad_input` and set INERTIA_SCORE_BAD_INPUTS=DIR"
        if ON_CI:
            pytest.fail(msg)
        pytest.skip(msg)
    assert len(cases) >= 40, f"only {len(cases)} recorded bad inputs"
    for case in cases:
        args = json.loads((case / "args.json").read_text(encoding="utf-8"))
        expected = (case / "stderr.txt").read_text(encoding="utf-8").rstrip("\n")
        assert expected.startswith("error: ")
        monkeypatch.chdir(case)
        with pytest.raises(isc.InertiaScoreError) as e:
            call(args)
        assert "error: " + str(e.value) == expected, f"{case.name}: {args}"
        assert not (case / "out").exists() and not (case / "o").exists(), case.name


# --- the command of the wheel ---------------------------------------------------------------


def test_the_wheel_s_command_is_the_core_s() -> None:
    exe = shutil.which("inertia-score", path=os.path.dirname(sys.executable))
    assert exe, "the wheel installs an inertia-score command beside the interpreter"
    done = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout == f"inertia-score {isc.__version__}\n"
    done = subprocess.run([exe, "run", "/no/such/suite.toml"], capture_output=True, text=True)
    assert done.returncode == 2
    with pytest.raises(isc.InertiaScoreError) as e:
        isc.run("/no/such/suite.toml")
    assert done.stderr == f"error: {e.value}\n"

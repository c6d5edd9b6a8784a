"""inertia-score from Python: the same Rust core as the ``inertia-score`` command.

Here: the public API (``predict``, ``run``, ``simulate``, ``score``, ``check``), its result
types (``Scorecard``, ``Trace``, ``CheckResult``) and the one exception type
(``InertiaScoreError``). No metric, model or message is computed in Python: every number and
every error text comes from the Rust core (``inertia_score._native``), so a scorecard from the
API is byte for byte the command's ``scores.json``, and a bad input raises
``InertiaScoreError`` with the text the command prints after ``error:`` on exit 2.

Not here: ``validate`` (not yet in the core), the command-line entry (``_cli.py``).

Example (a notebook)::

    import pandas as pd
    import inertia_score as isc

    df = pd.read_csv("recording.csv")            # time_s, frequency_hz, power_mw, ...
    card = isc.score(df, unit="units/my-unit.toml", profile="profiles/rocof-2hz-1s.toml")
    card                                          # the suite summary matrix (HTML)
    card.to_dict()["cases"][0]["windows"][0]["tau_eff_s"]
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import InertiaScoreError

__version__: str = _native.__version__

__all__ = [
    "InertiaScoreError",
    "Scorecard",
    "Trace",
    "CheckResult",
    "Validation",
    "predict",
    "validate",
    "run",
    "simulate",
    "score",
    "check",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]
#: A unit or profile: a path to its TOML file, its TOML text, or a dict of the same keys.
FileInput = Union[PathLike, Mapping[str, Any]]


class Scorecard:
    """A run's scores: exactly the content of ``scores.json``.

    ``to_json()`` is the text the command writes (byte-identical), ``to_dict()`` its parsed
    structure, and in a notebook the scorecard shows the suite summary matrix (unit × profile,
    PASS/FAIL), rendered by the same template as the HTML report's suite page.
    """

    __slots__ = ("_json", "_html")

    def __init__(self, scores_json: str, summary_html: str = "") -> None:
        self._json = scores_json
        self._html = summary_html

    def to_json(self) -> str:
        """The text of ``scores.json`` (pretty-printed, trailing newline), byte-identical."""
        return self._json

    def to_dict(self) -> Dict[str, Any]:
        """The structure of ``scores.json`` (a fresh dict on every call)."""
        return json.loads(self._json)

    @property
    def passed(self) -> bool:
        """Whether every verdict of every case passes (the command exits 0, else 1)."""
        return bool(self.to_dict()["pass"])

    @property
    def suite(self) -> str:
        """The suite id (``score-<trace>`` for a scored trace)."""
        return str(self.to_dict()["suite"])

    @property
    def cases(self) -> List[Dict[str, Any]]:
        """The scored cases, as in ``scores.json``."""
        return list(self.to_dict()["cases"])

    def write(self, path: PathLike) -> None:
        """Writes ``scores.json``'s text to ``path``."""
        Path(path).write_text(self._json, encoding="utf-8")

    def _repr_html_(self) -> str:
        return self._html

    def __repr__(self) -> str:
        d = self.to_dict()
        failed = sum(1 for c in d["cases"] if not c["pass"])
        verdict = "PASS" if d["pass"] else f"FAIL ({failed} of {len(d['cases'])} cases)"
        return f"<Scorecard {d['suite']}: {len(d['cases'])} cases, {verdict}>"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scorecard) and other._json == self._json

    def __hash__(self) -> int:
        return hash(self._json)


class Trace:
    """A simulated trace: one numpy array per channel, in trace-file order.

    ``time_s``, ``frequency_hz`` and ``power_mw`` always; ``speed_rpm`` for a unit with a rotor
    (``None`` for a converter); every further model signal by name in ``channels``. The arrays
    take over the Rust core's buffers (no copy per sample).
    """

    __slots__ = ("_columns",)

    def __init__(self, columns: Sequence[Tuple[str, np.ndarray]]) -> None:
        self._columns: Dict[str, np.ndarray] = dict(columns)

    @property
    def time_s(self) -> np.ndarray:
        return self._columns["time_s"]

    @property
    def frequency_hz(self) -> np.ndarray:
        return self._columns["frequency_hz"]

    @property
    def power_mw(self) -> np.ndarray:
        return self._columns["power_mw"]

    @property
    def speed_rpm(self) -> Optional[np.ndarray]:
        return self._columns.get("speed_rpm")

    @property
    def channels(self) -> Dict[str, np.ndarray]:
        """The model's further signals (not time, frequency, power or speed), by name."""
        std = ("time_s", "frequency_hz", "power_mw", "speed_rpm")
        return {k: v for k, v in self._columns.items() if k not in std}

    @property
    def columns(self) -> Dict[str, np.ndarray]:
        """Every column by name, in the order of the command's trace.csv."""
        return dict(self._columns)

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def __len__(self) -> int:
        return len(self.time_s)

    def __repr__(self) -> str:
        return f"<Trace {len(self)} samples: {', '.join(self._columns)}>"

    def to_pandas(self) -> Any:
        """The trace as a pandas DataFrame (needs pandas: ``pip install inertia-score[pandas]``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Trace.to_pandas needs pandas: pip install 'inertia-score[pandas]'") from e
        return pd.DataFrame(self._columns)


class CheckResult:
    """A comparison of a scorecard with its baseline (``inertia-score check``).

    ``regressed`` is the command's exit 1; ``text`` its terminal table, ``markdown`` and
    ``junit`` the files of ``--markdown`` and ``--junit``.
    """

    __slots__ = ("regressed", "text", "markdown", "junit")

    def __init__(self, regressed: bool, text: str, markdown: str, junit: str) -> None:
        self.regressed = regressed
        self.text = text
        self.markdown = markdown
        self.junit = junit

    def __bool__(self) -> bool:
        """True when nothing regressed (``if check(...):`` reads as "passes")."""
        return not self.regressed

    def _repr_markdown_(self) -> str:
        return self.markdown

    def __repr__(self) -> str:
        return self.text


class Validation:
    """A unit model against a field recording (``inertia-score validate``).

    ``to_json()`` is the text of ``validation.json`` (byte-identical to the command's),
    ``to_dict()`` its structure, ``passed`` whether every window's errors are within their
    thresholds and every τ_eff is consistent (the command exits 0, else 1), ``summary`` the
    command's terminal text.
    """

    __slots__ = ("_json", "passed", "summary")

    def __init__(self, validation_json: str, passed: bool, summary: str) -> None:
        self._json = validation_json
        self.passed = passed
        self.summary = summary

    def to_json(self) -> str:
        """The text of ``validation.json``, byte-identical to the command's."""
        return self._json

    def to_dict(self) -> Dict[str, Any]:
        """The structure of ``validation.json`` (a fresh dict on every call)."""
        return json.loads(self._json)

    def __bool__(self) -> bool:
        """True when the model validates."""
        return self.passed

    def __repr__(self) -> str:
        return self.summary


# --- inputs ---------------------------------------------------------------------------------


class _Inputs:
    """Unit and profile arguments as files: a path stays a path; TOML text or a dict is written
    to a private temporary file, whose path messages then name as ``<unit TOML text>`` or
    ``<unit dict>``."""

    def __init__(self) -> None:
        self._dir: Optional[tempfile.TemporaryDirectory] = None
        self._labels: List[Tuple[str, str]] = []

    def __enter__(self) -> "_Inputs":
        return self

    def __exit__(self, *exc: object) -> None:
        if self._dir is not None:
            self._dir.cleanup()

    def path(self, kind: str, value: Optional[FileInput]) -> Optional[str]:
        if value is None:
            return None
        if isinstance(value, Mapping):
            text, label = _native.toml_of_json(json.dumps(value, allow_nan=True)), f"<{kind} dict>"
        elif isinstance(value, os.PathLike):
            return os.fspath(value)
        elif isinstance(value, str):
            if os.path.exists(value) or ("=" not in value and "\n" not in value):
                return value
            text, label = value, f"<{kind} TOML text>"
        else:
            raise TypeError(f"{kind}: a path, TOML text or a dict, not {type(value).__name__}")
        if self._dir is None:
            self._dir = tempfile.TemporaryDirectory(prefix="inertia-score-")
        path = os.path.join(self._dir.name, f"{kind}.toml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        self._labels.append((path, label))
        return path

    def relabel(self, err: InertiaScoreError) -> InertiaScoreError:
        msg = str(err)
        for path, label in self._labels:
            msg = msg.replace(path, label)
        return InertiaScoreError(msg) if msg != str(err) else err


def _formats(formats: Union[str, Iterable[str]]) -> List[str]:
    return [formats] if isinstance(formats, str) else [str(f) for f in formats]


def _opt_path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


# --- the API ----------------------------------------------------------------------------------


def predict(
    tau_m_s: float,
    rated_mw: float,
    rocof_hz_per_s: float,
    window_s: float = 1.0,
    omega1: Optional[float] = None,
    nominal_hz: float = 50.0,
) -> Dict[str, Any]:
    """The paper's analytic predictions (``inertia-score predict --json``).

    Returns ``{"input": {...}, "prediction": {...}}``: eq. (5) linearised and eq. (7) for rising
    and falling frequency, ΔP in MW and per unit. ``omega1`` defaults to 2π·``nominal_hz``.
    A non-physical argument raises ``InertiaScoreError`` naming its flag (``--tau-m: ...``).
    """
    text = _native.predict(
        float(tau_m_s), float(rated_mw), float(rocof_hz_per_s), float(window_s),
        None if omega1 is None else float(omega1), float(nominal_hz),
    )
    return json.loads(text)


def run(
    suite_path: PathLike,
    out: Optional[PathLike] = None,
    formats: Union[str, Iterable[str]] = ("json",),
    *,
    max_steps: Optional[int] = None,
    max_memory_mb: Optional[int] = None,
) -> Scorecard:
    """Simulates and scores every case of a suite (``inertia-score run``).

    With ``out``, the report folder is written there as the command writes it, with the
    ``formats`` asked for (``"json"``, ``"csv"``, ``"png"``, ``"html"``; scores.json always;
    an empty list means all); without it nothing is written. ``max_steps`` and
    ``max_memory_mb`` are the command's ``--max-steps`` and ``--max-memory-mb``.
    Failing verdicts are results (``Scorecard.passed``), not errors; bad input raises
    ``InertiaScoreError``.
    """
    scores, html = _native.run(
        os.fspath(suite_path), _opt_path(out), _formats(formats), max_steps=max_steps, max_memory_mb=max_memory_mb
    )
    return Scorecard(scores, html)


def simulate(
    unit: FileInput,
    profile: FileInput,
    step_s: float = 0.001,
    *,
    max_steps: Optional[int] = None,
    max_memory_mb: Optional[int] = None,
) -> Trace:
    """Simulates one unit on one profile (``inertia-score simulate``) and returns the trace.

    ``unit`` and ``profile`` are each a path, TOML text or a dict. The trace holds numpy arrays
    per channel, the same numbers as the command's trace.csv.
    """
    with _Inputs() as inputs:
        try:
            cols = _native.simulate(
                inputs.path("unit", unit), inputs.path("profile", profile), float(step_s),
                max_steps=max_steps, max_memory_mb=max_memory_mb,
            )
        except InertiaScoreError as e:
            raise inputs.relabel(e) from None
    return Trace(cols)


def _is_dataframe(x: Any) -> bool:
    return type(x).__name__ == "DataFrame" and hasattr(x, "columns") and hasattr(x, "to_numpy")


def _frame_columns(df: Any) -> List[Tuple[str, Any]]:
    """A DataFrame's columns for the core's CSV reader: numbers as float64 arrays, anything
    else as text (which the reader leaves out with a warning, as for a CSV file)."""
    if df.index.name is not None and df.index.name not in df.columns:
        df = df.reset_index()  # a named index (time as the index) is a column of the file
    cols: List[Tuple[str, Any]] = []
    for name in df.columns:
        s = df[name]
        kind = getattr(s.dtype, "kind", "O")
        if kind in "biuf":
            cols.append((str(name), np.ascontiguousarray(s.to_numpy(dtype=np.float64))))
        elif kind == "m":  # timedelta: seconds
            cols.append((str(name), s.dt.total_seconds().to_numpy(dtype=np.float64)))
        else:
            cols.append((str(name), ["" if v is None else str(v) for v in s.tolist()]))
    return cols


def score(
    trace: Any,
    unit: FileInput,
    profile: Optional[FileInput] = None,
    columns: Optional[Union[str, Mapping[str, Optional[str]]]] = None,
    units: Optional[Union[str, Mapping[str, str]]] = None,
    *,
    name: Optional[str] = None,
    out: Optional[PathLike] = None,
    formats: Union[str, Iterable[str]] = ("json",),
    min_rocof_hz_per_s: Optional[float] = None,
    min_rocof_pu_per_s: Optional[float] = None,
    required_tau_s: Optional[float] = None,
    separator: Optional[str] = None,
    decimal_comma: bool = False,
    secondary: bool = False,
    three_phase: Optional[str] = None,
    rate_hz: Optional[float] = None,
    phasor_class: str = "P",
    max_steps: Optional[int] = None,
    max_memory_mb: Optional[int] = None,
    verdicts: Optional[str] = None,
    resample: Optional[str] = None,
    span: Optional[str] = None,
    power_sign: Optional[str] = None,
) -> Scorecard:
    """Scores a trace with the same metrics as ``run`` (``inertia-score score``).

    ``trace`` is a pandas DataFrame, a ``Trace`` from ``simulate``, or the path of a CSV or
    COMTRADE (.cfg) recording. A table is read by the same reader as a CSV file of the same
    values, so it scores exactly like that file; ``name`` is what messages and the scorecard
    call it (default ``dataframe.csv`` / ``trace.csv``). ``columns`` maps the trace's columns
    (``{"time": "t", "frequency": "f_hz", "power": "p", "speed": None}`` or the command's
    ``time=t,frequency=f_hz`` text), ``units`` their units (``{"power": "kW"}``); without
    ``profile`` the RoCoF events are detected in the frequency. The further keywords are the
    command's flags of the same names (``--min-rocof``, ``--min-rocof-pu``, ``--required-tau``,
    ``--verdicts`` (a verdict family: ``paper``, ``rte-gfm-envelope``, ``ffr``, ``withstand``),
    ``--resample`` (``auto``, ``off`` or a step such as ``1ms``), ``--span`` (``"300:620"``: the
    part of the record to score, seconds on its clock), ``--power-sign`` (``"consumption"``: the
    record counts power drawn from the grid as positive, as a pump's recorder often does);
    for files also ``--separator``, ``--decimal-comma``, ``--secondary``, ``--three-phase``,
    ``--rate``, ``--class``); error messages name those flags.
    """
    column_map = _spec(columns, none_word="none")
    unit_spec = _spec(units)
    with _Inputs() as inputs:
        try:
            unit_path = inputs.path("unit", unit)
            profile_path = inputs.path("profile", profile)
            common = dict(
                out=_opt_path(out), formats=_formats(formats), units=unit_spec,
                min_rocof=min_rocof_hz_per_s, min_rocof_pu=min_rocof_pu_per_s, required_tau=required_tau_s,
                verdicts=verdicts, resample=resample, span=span, power_sign=power_sign,
            )
            if _is_dataframe(trace) or isinstance(trace, Trace):
                if any([separator, decimal_comma, secondary, three_phase, rate_hz]) or phasor_class != "P":
                    raise InertiaScoreError(
                        "separator, decimal_comma, secondary, three_phase, rate_hz and phasor_class apply to a "
                        "trace file, not to a table in memory"
                    )
                if max_steps is not None or max_memory_mb is not None:
                    raise InertiaScoreError("max_steps and max_memory_mb apply to files, not to a table in memory")
                if isinstance(trace, Trace):
                    table = [(k, np.ascontiguousarray(v, dtype=np.float64)) for k, v in trace.columns.items()]
                    label = name or "trace.csv"
                else:
                    table = _frame_columns(trace)
                    label = name or "dataframe.csv"
                scores, html = _native.score_table(
                    label, table, unit_path, profile_path, column_map=column_map, **common
                )
            elif isinstance(trace, (str, os.PathLike)):
                if name is not None:
                    raise InertiaScoreError("name applies to a table in memory; a file is named by its path")
                scores, html = _native.score_file(
                    os.fspath(trace), unit_path, profile_path, columns=column_map, separator=separator,
                    decimal_comma=decimal_comma, secondary=secondary, three_phase=three_phase, rate=rate_hz,
                    phasor_class=phasor_class, max_steps=max_steps, max_memory_mb=max_memory_mb, **common,
                )
            else:
                raise TypeError(f"trace: a pandas DataFrame, a Trace or a path, not {type(trace).__name__}")
        except InertiaScoreError as e:
            raise inputs.relabel(e) from None
    return Scorecard(scores, html)


def _spec(value: Optional[Union[str, Mapping[str, Optional[str]]]], none_word: str = "") -> Optional[str]:
    """A mapping as the command's ``KEY=VALUE,...`` text (a string is passed on as it is)."""
    if value is None or isinstance(value, str):
        return value
    return ",".join(f"{k}={none_word if v is None else v}" for k, v in value.items())


def _card_arg(x: Union[PathLike, Scorecard]) -> Tuple[Optional[str], Optional[str]]:
    if isinstance(x, Scorecard):
        return None, x.to_json()
    return os.fspath(x), None


def validate(
    unit: FileInput,
    recording: PathLike,
    columns: Optional[Union[str, Mapping[str, Optional[str]]]] = None,
    units: Optional[Union[str, Mapping[str, str]]] = None,
    *,
    thresholds: PathLike = "field-test",
    fit: Union[str, Iterable[str], None] = None,
    out: Optional[PathLike] = None,
    formats: Union[str, Iterable[str]] = ("json",),
    step_s: Optional[float] = None,
    min_rocof_pu_per_s: Optional[float] = None,
    max_steps: Optional[int] = None,
    max_memory_mb: Optional[int] = None,
    power_sign: Optional[str] = None,
) -> Validation:
    """Validates a unit model against a field recording (``inertia-score validate``).

    The recording's frequency (a CSV or COMTRADE ``.cfg`` path; ``columns`` and ``units`` as
    for ``score``) is imposed on ``unit`` from the recording's pre-event operating point, and
    the simulated power is compared with the measured one before, during and after each
    detected event (ME, MAE, MXE against ``thresholds``: ``"simulation"``, ``"field-test"`` or
    a TOML file), with τ_eff of model and recording reconciled. ``fit`` names unit-file keys to
    calibrate (``"controller.kd_s"`` or a list); with ``out`` the report folder (and the
    calibrated unit file) is written there. The options are the command's flags of the same
    names (``--step``, ``--min-rocof-pu``, ``--power-sign``); errors name those flags. Without
    ``step_s`` the replay takes the longest of 5, 2, 1, 0.5, 0.2 and 0.1 ms that the unit's
    time constants allow.
    """
    keys = [fit] if isinstance(fit, str) else list(fit or [])
    keys = [k.strip() for part in keys for k in part.split(",") if k.strip()]
    with _Inputs() as inputs:
        try:
            unit_path = inputs.path("unit", unit)
            text, passed, summary = _native.validate(
                unit_path, os.fspath(recording), columns=_spec(columns, none_word="none"), units=_spec(units),
                thresholds=os.fspath(thresholds), fit=keys, out=_opt_path(out), formats=_formats(formats),
                step_s=step_s, min_rocof_pu=min_rocof_pu_per_s, max_steps=max_steps, max_memory_mb=max_memory_mb,
                power_sign=power_sign,
            )
        except InertiaScoreError as e:
            raise inputs.relabel(e) from None
    return Validation(text, passed, summary)


def check(
    baseline: Union[PathLike, Scorecard],
    new: Union[PathLike, Scorecard],
    tolerances: Optional[PathLike] = None,
) -> CheckResult:
    """Compares scores with a baseline (``inertia-score check``).

    ``baseline`` and ``new`` are each a scores.json path or a ``Scorecard``; ``tolerances`` a
    TOML file with a ``[tolerances]`` table (a suite file, or one holding only that table).
    A regression is a result (``CheckResult.regressed``); an unreadable file raises
    ``InertiaScoreError``.
    """
    bp, bt = _card_arg(baseline)
    np_, nt = _card_arg(new)
    regressed, text, md, junit = _native.check_scores(bp, bt, np_, nt, _opt_path(tolerances))
    return CheckResult(regressed, text, md, junit)

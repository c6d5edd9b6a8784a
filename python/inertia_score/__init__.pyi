"""Type stubs of the public API of ``inertia_score`` (the docstrings are in __init__.py)."""

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._native import InertiaScoreError as InertiaScoreError

__version__: str

PathLike = Union[str, os.PathLike[str]]
FileInput = Union[PathLike, Mapping[str, Any]]
Array = npt.NDArray[np.float64]

class Scorecard:
    def __init__(self, scores_json: str, summary_html: str = ...) -> None: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @property
    def passed(self) -> bool: ...
    @property
    def suite(self) -> str: ...
    @property
    def cases(self) -> List[Dict[str, Any]]: ...
    def write(self, path: PathLike) -> None: ...
    def _repr_html_(self) -> str: ...

class Trace:
    def __init__(self, columns: Sequence[Tuple[str, Array]]) -> None: ...
    @property
    def time_s(self) -> Array: ...
    @property
    def frequency_hz(self) -> Array: ...
    @property
    def power_mw(self) -> Array: ...
    @property
    def speed_rpm(self) -> Optional[Array]: ...
    @property
    def channels(self) -> Dict[str, Array]: ...
    @property
    def columns(self) -> Dict[str, Array]: ...
    def __getitem__(self, name: str) -> Array: ...
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any: ...

class CheckResult:
    regressed: bool
    text: str
    markdown: str
    junit: str
    def __init__(self, regressed: bool, text: str, markdown: str, junit: str) -> None: ...
    def __bool__(self) -> bool: ...
    def _repr_markdown_(self) -> str: ...

def predict(
    tau_m_s: float,
    rated_mw: float,
    rocof_hz_per_s: float,
    window_s: float = ...,
    omega1: Optional[float] = ...,
    nominal_hz: float = ...,
) -> Dict[str, Any]: ...
def run(
    suite_path: PathLike,
    out: Optional[PathLike] = ...,
    formats: Union[str, Iterable[str]] = ...,
    *,
    max_steps: Optional[int] = ...,
    max_memory_mb: Optional[int] = ...,
    verdicts: Optional[str] = ...,
    resample: Optional[str] = ...,
) -> Scorecard: ...
def simulate(
    unit: FileInput,
    profile: FileInput,
    step_s: float = ...,
    *,
    max_steps: Optional[int] = ...,
    max_memory_mb: Optional[int] = ...,
) -> Trace: ...
def score(
    trace: Any,
    unit: FileInput,
    profile: Optional[FileInput] = ...,
    columns: Optional[Union[str, Mapping[str, Optional[str]]]] = ...,
    units: Optional[Union[str, Mapping[str, str]]] = ...,
    *,
    name: Optional[str] = ...,
    out: Optional[PathLike] = ...,
    formats: Union[str, Iterable[str]] = ...,
    min_rocof_hz_per_s: Optional[float] = ...,
    min_rocof_pu_per_s: Optional[float] = ...,
    required_tau_s: Optional[float] = ...,
    separator: Optional[str] = ...,
    decimal_comma: bool = ...,
    secondary: bool = ...,
    three_phase: Optional[str] = ...,
    rate_hz: Optional[float] = ...,
    phasor_class: str = ...,
    max_steps: Optional[int] = ...,
    max_memory_mb: Optional[int] = ...,
    verdicts: Optional[str] = ...,
    resample: Optional[str] = ...,
    span: Optional[str] = ...,
) -> Scorecard: ...
class Validation:
    passed: bool
    summary: str
    def __init__(self, validation_json: str, passed: bool, summary: str) -> None: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def __bool__(self) -> bool: ...

def validate(
    unit: FileInput,
    recording: PathLike,
    columns: Optional[Union[str, Mapping[str, Optional[str]]]] = ...,
    units: Optional[Union[str, Mapping[str, str]]] = ...,
    *,
    thresholds: PathLike = ...,
    fit: Union[str, Iterable[str], None] = ...,
    out: Optional[PathLike] = ...,
    formats: Union[str, Iterable[str]] = ...,
    step_s: Optional[float] = ...,
    min_rocof_pu_per_s: Optional[float] = ...,
    max_steps: Optional[int] = ...,
    max_memory_mb: Optional[int] = ...,
    power_sign: Optional[str] = ...,
) -> Validation: ...
def check(
    baseline: Union[PathLike, Scorecard],
    new: Union[PathLike, Scorecard],
    tolerances: Optional[PathLike] = ...,
) -> CheckResult: ...

"""Type stubs of the native module ``inertia_score._native`` (PyO3, python/src/lib.rs).

Internal: the public API is ``inertia_score``; these functions take the command's flags as
plain values and return scores.json's text with the summary matrix's HTML.
"""

from typing import Any, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class InertiaScoreError(Exception):
    """Bad input or any other error: the command's exit-2 message (file, key or line, reason)."""

def cli_main(argv: Sequence[str]) -> int: ...
def predict(
    tau_m_s: float, rated_mw: float, rocof_hz_per_s: float, window_s: float, omega1: Optional[float], nominal_hz: float
) -> str: ...
def run(
    suite: str, out: Optional[str], formats: List[str], max_steps: Optional[int] = ..., max_memory_mb: Optional[int] = ...
) -> Tuple[str, str]: ...
def simulate(
    unit: str, profile: str, step_s: float, max_steps: Optional[int] = ..., max_memory_mb: Optional[int] = ...
) -> List[Tuple[str, npt.NDArray[np.float64]]]: ...
def score_file(
    trace: str,
    unit: str,
    profile: Optional[str] = ...,
    out: Optional[str] = ...,
    formats: List[str] = ...,
    columns: Optional[str] = ...,
    units: Optional[str] = ...,
    separator: Optional[str] = ...,
    decimal_comma: bool = ...,
    secondary: bool = ...,
    min_rocof: Optional[float] = ...,
    min_rocof_pu: Optional[float] = ...,
    required_tau: Optional[float] = ...,
    three_phase: Optional[str] = ...,
    rate: Optional[float] = ...,
    phasor_class: str = ...,
    max_steps: Optional[int] = ...,
    max_memory_mb: Optional[int] = ...,
    verdicts: Optional[str] = ...,
    resample: Optional[str] = ...,
    span: Optional[str] = ...,
) -> Tuple[str, str]: ...
def score_table(
    name: str,
    columns: Sequence[Tuple[str, Any]],
    unit: str,
    profile: Optional[str] = ...,
    out: Optional[str] = ...,
    formats: List[str] = ...,
    column_map: Optional[str] = ...,
    units: Optional[str] = ...,
    min_rocof: Optional[float] = ...,
    min_rocof_pu: Optional[float] = ...,
    required_tau: Optional[float] = ...,
    verdicts: Optional[str] = ...,
    resample: Optional[str] = ...,
    span: Optional[str] = ...,
) -> Tuple[str, str]: ...
def validate(
    unit: str,
    recording: str,
    columns: Optional[str] = ...,
    units: Optional[str] = ...,
    thresholds: str = ...,
    fit: List[str] = ...,
    out: Optional[str] = ...,
    formats: List[str] = ...,
    step_s: Optional[float] = ...,
    min_rocof_pu: Optional[float] = ...,
    max_steps: Optional[int] = ...,
    max_memory_mb: Optional[int] = ...,
    power_sign: Optional[str] = ...,
) -> Tuple[str, bool, str]: ...
def check_scores(
    baseline_path: Optional[str],
    baseline_text: Optional[str],
    new_path: Optional[str],
    new_text: Optional[str],
    tolerances: Optional[str] = ...,
) -> Tuple[bool, str, str, str]: ...
def toml_of_json(json: str) -> str: ...

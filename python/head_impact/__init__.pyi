"""head-impact in process: the engine of the head-impact service, without a server. SI units;
accelerations of the injury criteria in g."""

from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import pandas as pd

__version__: str
TEXT_COLUMNS: tuple
TRAILING_COLUMNS: tuple

class Problem(Exception):
    problem: Dict[str, Any]
    status: int
    type: str
    title: str
    detail: str
    errors: List[Dict[str, str]]
    def __init__(self, problem: Mapping[str, Any]) -> None: ...

class MalformedRequest(Problem): ...
class InvalidRequest(Problem): ...
class SolverRefused(Problem): ...

def impact(request: Union[Mapping[str, Any], str, bytes]) -> Dict[str, Any]: ...
def fit(request: Union[Mapping[str, Any], str, bytes]) -> Dict[str, Any]: ...
def severity(request: Mapping[str, Any]) -> Dict[str, Any]: ...
def uncertainty(request: Union[Mapping[str, Any], str, bytes]) -> Dict[str, Any]: ...
def study(
    table: Union[pd.DataFrame, Sequence[Mapping[str, Any]]],
    base: Optional[Mapping[str, Any]] = ...,
) -> pd.DataFrame: ...

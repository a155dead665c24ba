"""head-impact in process: the engine of the head-impact service, without a server.

The contact force of a blunt impact on the head and its injury criteria, by the model of
Rossikhin & Shitikova (2013): ``"shells"`` (default, the shock stage, microseconds) or
``"rigid"`` (the whole impact of two rigid masses, milliseconds). SI units throughout; the
accelerations of the injury criteria are in g (9.80665 m/s^2).

Each function takes what the HTTP operation of the same name takes (a dict of the JSON body)
and answers what it answers, computed by the same code:

- :func:`impact`      POST /impact (the histories as numpy arrays)
- :func:`study`       POST /impact/study (a DataFrame in, a DataFrame out, on every core)
- :func:`fit`         POST /fit
- :func:`severity`    POST /severity
- :func:`uncertainty` POST /impact/uncertainty

A request the service would refuse raises a :class:`Problem` subclass carrying the problem
(``status``, ``title``, ``detail`` and ``errors``, each error a dict with ``field`` and
``message``). The computation releases the GIL. Settings come from the embedded defaults and
the ``HEAD_IMPACT_<SECTION>__<KEY>`` environment variables (read once, at the first call).
"""

from __future__ import annotations

import io
import json
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _head_impact

__version__: str = _head_impact.__version__

__all__ = [
    "impact",
    "study",
    "fit",
    "severity",
    "uncertainty",
    "uncertainty_samples",
    "Problem",
    "MalformedRequest",
    "InvalidRequest",
    "SolverRefused",
    "__version__",
]


class Problem(Exception):
    """A request the service refuses: the RFC 9457 problem it would answer.

    Attributes: ``problem`` (the whole problem as a dict), ``status`` (the HTTP status code the
    service would answer), ``type``, ``title``, ``detail`` and ``errors`` (a list of
    ``{"field": JSON path, "message": what is wrong and what is allowed}``).
    """

    def __init__(self, problem: Mapping[str, Any]):
        self.problem = dict(problem)
        self.status: int = int(problem.get("status", 500))
        self.type: str = str(problem.get("type", ""))
        self.title: str = str(problem.get("title", ""))
        self.detail: str = str(problem.get("detail", ""))
        self.errors: list = list(problem.get("errors", []))
        fields = "; ".join(f"{e.get('field')}: {e.get('message')}" for e in self.errors)
        super().__init__(f"{self.title}: {fields or self.detail}")


class MalformedRequest(Problem):
    """The request is not JSON the service can read (HTTP 400)."""


class InvalidRequest(Problem):
    """The request breaks rules of the contract (HTTP 422 ``invalid-request``); ``errors``
    names every field at fault."""


class SolverRefused(Problem):
    """The solver cannot guarantee a finite, accurate answer for these parameters (HTTP 422
    ``solver-refused``); ``detail`` says why."""


def _raise(status: int, body: bytes) -> None:
    problem = json.loads(body)
    kind = str(problem.get("type", ""))
    if status == 400:
        raise MalformedRequest(problem)
    if kind.endswith(":invalid-request"):
        raise InvalidRequest(problem)
    if kind.endswith(":solver-refused"):
        raise SolverRefused(problem)
    raise Problem(problem)


def _call(function, request: Union[Mapping[str, Any], str, bytes]) -> dict:
    if isinstance(request, (bytes, bytearray)):
        body = bytes(request)
    elif isinstance(request, str):
        body = request.encode()
    else:
        body = json.dumps(request, allow_nan=False).encode()
    status, answer = function(body)
    if status != 200:
        _raise(status, answer)
    return json.loads(answer)


def _with_arrays(history: Optional[dict]) -> Optional[dict]:
    if history is not None:
        history["time"] = np.asarray(history["time"], dtype=np.float64)
        history["force"] = np.asarray(history["force"], dtype=np.float64)
    return history


def impact(request: Mapping[str, Any]) -> dict:
    """Solve one impact: the answer of POST /impact as a dict.

    ``request`` is a POST /impact body as a dict (or its JSON text): ``model`` (``"shells"``,
    default, or ``"rigid"``), ``head`` and ``impactor`` (shells: ``radius`` m, ``thickness`` m,
    ``density`` kg/m^3, ``youngs_modulus`` Pa, ``poisson_ratio`` 1, ``velocity`` m/s; rigid:
    ``mass`` kg, ``velocity`` m/s), ``contact`` (``radius`` m, ``e0`` N/m, ``e_inf`` N/m,
    ``gamma`` 1, ``tau_eps`` s) and optionally ``output``, ``head_mass`` kg,
    ``sensitivities``, ``history``.

    The answer has ``peak_force`` N, ``time_of_peak`` s, ``contact_duration`` s (None if the
    contact does not end within the horizon), ``impulse`` N s, ``severity`` (HIC15, HIC36, GSI,
    3 ms clip and peak acceleration in g, AIS risks), ``warnings``, ... as the service answers;
    ``history["time"]`` (s) and ``history["force"]`` (N) are numpy arrays.

    Raises :class:`InvalidRequest` (naming the fields), :class:`MalformedRequest` or
    :class:`SolverRefused`.
    """
    answer = _call(_head_impact.impact, request)
    _with_arrays(answer.get("history"))
    return answer


def fit(request: Mapping[str, Any]) -> dict:
    """Fit contact-law fields to a measured pulse: the answer of POST /fit as a dict.

    ``request`` is a POST /fit body: the fields of an /impact request (a fitted ``contact``
    field may be left out), ``fit`` (the field names to fit, e.g. ``["e0", "gamma"]``) and
    ``measured`` (``time`` s and ``force`` N lists, optional ``sigma`` N; or ``time`` s and
    ``acceleration`` with ``unit`` ``"g"`` or ``"m/s2"``). The answer's ``parameters`` carry
    each value, ``standard_error`` and ``interval_95`` in the field's unit; ``fitted`` is the
    /impact answer of the fitted scenario (its history as numpy arrays).

    Raises :class:`InvalidRequest`, :class:`MalformedRequest` or :class:`SolverRefused`.
    """
    answer = _call(_head_impact.fit, request)
    fitted = answer.get("fitted")
    if isinstance(fitted, dict):
        _with_arrays(fitted.get("history"))
    return answer


def severity(request: Mapping[str, Any]) -> dict:
    """Head injury criteria of any acceleration pulse: the answer of POST /severity as a dict.

    ``request``: ``time`` (s) and ``acceleration`` (in ``unit``, ``"g"`` or ``"m/s2"``), or
    ``time`` and ``force`` (N) with ``mass`` (kg); optionally ``cfc`` (Hz: 60, 180, 600 or
    1000, the SAE J211 filter). Lists or numpy arrays. The answer's criteria: ``hic15`` and
    ``hic36`` (1, with ``t1``, ``t2`` in s), ``gsi`` (g^2.5 s), ``clip_3ms`` (g),
    ``peak_acceleration`` (g, with its time in s), ``risk`` (AIS probabilities).

    Raises :class:`InvalidRequest` or :class:`MalformedRequest`.
    """
    return _call(_head_impact.severity, _plain(request))


def uncertainty(request: Mapping[str, Any]) -> dict:
    """Statistics of the figures when fields follow distributions: POST /impact/uncertainty.

    ``request``: ``base`` (an /impact request), ``vary`` (field path -> ``{"normal": {"mean",
    "sd"}}``, ``{"lognormal": {"median", "gsd"}}`` or ``{"uniform": {"min", "max"}}``, in the
    field's unit), ``samples`` (a count), ``seed`` and ``indices`` (``"rank_correlation"``,
    default, or ``"sobol"``). The answer's ``outputs`` give, for each figure, its ``unit``,
    ``mean``, ``sd``, ``percentiles``, rank correlations and, with ``"sobol"``, the Sobol'
    first-order and total indices of each varied field (``sobol["indices"]``).

    Raises :class:`InvalidRequest` or :class:`MalformedRequest`.
    """
    return _call(_head_impact.uncertainty, request)


def uncertainty_samples(request: Mapping[str, Any]) -> pd.DataFrame:
    """The samples of :func:`uncertainty` (the same request), one row each in the order drawn:
    POST /impact/uncertainty/csv as a DataFrame.

    Columns: the varied fields (their units), then those of :func:`study`'s answer after its
    inputs (``peak_force`` N, ..., ``warnings``, ``problem``). With ``"indices": "sobol"`` each
    block of d + 2 rows (d varied fields) is A, A with each varied field in turn taken from B,
    and B: the layout SALib's ``sobol.analyze(problem, Y, calc_second_order=False)`` reads.

    Raises :class:`InvalidRequest` or :class:`MalformedRequest`.
    """
    body = json.dumps(dict(request), allow_nan=False).encode()
    status, answer = _head_impact.uncertainty(body, True)
    if status != 200:
        _raise(status, answer)
    return pd.read_csv(
        io.BytesIO(answer),
        dtype={c: str for c in TRAILING_COLUMNS},
        keep_default_na=False,
        na_values={c: [""] for c in _FIGURE_UNITS},
    )


def _plain(value: Any) -> Any:
    """numpy arrays and scalars as lists and floats, for JSON."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


#: The columns of a study's answer that hold text; every other column is a number.
#: The columns of a study's answer after its figures (``warnings``, ``problem``).
TRAILING_COLUMNS = tuple(_head_impact.TRAILING_COLUMNS)
TEXT_COLUMNS = ("model", *TRAILING_COLUMNS)


def study(
    table: Union[pd.DataFrame, Sequence[Mapping[str, Any]]],
    base: Optional[Mapping[str, Any]] = None,
) -> pd.DataFrame:
    """Solve a parameter study: one /impact scenario per row, on every core.

    ``table`` is a DataFrame (or a list of dicts) whose columns are field paths of an /impact
    request, each in its field's unit: ``impactor.velocity`` (m/s), ``contact.gamma`` (1),
    ``contact.e0`` (N/m), ``head.mass`` (kg), ..., ``model`` (``"shells"`` or ``"rigid"``),
    ``head_mass`` (kg). Each row's values are set into a copy of ``base`` (a POST /impact body,
    possibly partial, as a dict; a missing value, NaN or None, keeps the base's) and solved as
    POST /impact with ``"history": False``.

    Returns a DataFrame with the table's index and, in order: the input columns (the table's
    own, unchanged), then
    ``peak_force`` (N), ``time_of_peak`` (s), ``contact_duration`` (s), ``impulse`` (N s),
    ``head_velocity_change`` (m/s), ``peak_acceleration`` (g), ``hic15`` (1), ``hic36`` (1),
    ``gsi`` (g^2.5 s), ``clip_3ms`` (g), ``peak_contact_pressure`` (Pa), ``restitution`` (1,
    rigid model), ``risk_ais<n>_<curve>`` (probability of AIS n or more), ``warnings`` (codes
    separated by spaces) and ``problem``: an empty string for a solved row, otherwise why the
    row has no figures (its title and each ``field: message``). A bad row never stops the
    study. The columns are those of ``head-impact study`` and POST /impact/study, whose
    documentation lists them with their units; ``result.attrs["units"]`` maps each input and figure
    column to its unit.

    Raises :class:`InvalidRequest` for a column that is not a field (naming it) or a base that
    asks for a history, output times or sensitivities.
    """
    if not isinstance(table, pd.DataFrame):
        table = pd.DataFrame(list(table))
    base_json = b"" if base is None else json.dumps(dict(base), allow_nan=False).encode()
    names = [str(name) for name in table.columns]
    columns = [_column(table.iloc[:, i]) for i in range(table.shape[1])]
    status, answer = _head_impact.study(names, columns, base_json)
    if status != 200:
        _raise(status, answer)
    # The answer's own columns; the inputs are the table's, as they were.
    values, warnings, problems = answer
    matrix = np.frombuffer(values, dtype="<f8").reshape(len(_FIGURE_UNITS), len(table)).copy()
    figures = pd.DataFrame(
        {
            **{name: matrix[i] for i, name in enumerate(_FIGURE_UNITS)},
            **dict(zip(TRAILING_COLUMNS, (warnings, problems))),
        }
    )
    figures.index = table.index
    result = pd.concat([table, figures], axis=1)
    result.attrs["units"] = {c: _UNITS[c] for c in result.columns if c in _UNITS}
    return result


def _column(values: pd.Series) -> Union[bytes, list]:
    """A column as the engine takes it: a numeric column as the bytes of its float64s (NaN: no
    value), any other as one text a row (None: no value)."""
    if pd.api.types.is_numeric_dtype(values) and not pd.api.types.is_bool_dtype(values):
        return np.ascontiguousarray(values.to_numpy(dtype="<f8", na_value=np.nan)).tobytes()
    return [None if _missing(v) else str(v) for v in values]


def _missing(value: Any) -> bool:
    try:
        return bool(pd.isna(value))
    except (TypeError, ValueError):
        return False


#: The unit of each column of a study's answer (inputs and figures), from the table that
#: writes them.
_FIGURE_UNITS = {name: unit for name, unit, _ in _head_impact.figure_columns()}
_UNITS = {**dict(_head_impact.input_columns()), **_FIGURE_UNITS}

//! `head_impact._head_impact`: the engine of the service and the command line, called from
//! Python in process. Each function takes the bytes of a request (the JSON body of the HTTP
//! operation; a study, its table's columns) and answers `(status, bytes)`: 200 and the exact body the
//! operation answers, or the problem's status and its JSON. The computation runs with the GIL
//! released; a study runs on `solver.max_concurrent` threads of its own, without the cache.
//! `head_impact/__init__.py` turns these into dicts, numpy arrays, DataFrames and exceptions.

#![forbid(unsafe_code)]

use bytes::Bytes;
use head_impact::config::Settings;
use head_impact::contract::study::{RowCells, StudyBase, StudyTable};
use head_impact::contract::{Contract, Problem};
use head_impact::engine::local_study::{self, FigureColumns};
use head_impact::engine::{Encoding, Engine};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::sync::OnceLock;

/// What every call shares: the runtime and the engine, built once from the embedded defaults
/// (and the `HEAD_IMPACT_<SECTION>__<KEY>` environment variables) on first use.
struct Shared {
    runtime: tokio::runtime::Runtime,
    engine: Engine,
    contract: Contract,
}

static SHARED: OnceLock<Result<Shared, String>> = OnceLock::new();

fn shared() -> PyResult<&'static Shared> {
    SHARED
        .get_or_init(|| {
            let settings = Settings::from_env(None).map_err(|e| e.to_string())?;
            // As many async workers as solver permits: a process kept to one core
            // (`solver.max_concurrent = 1`, one Dask worker a core) runs no idle spinners.
            let runtime = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(settings.solver_concurrency().max(1))
                .enable_all()
                .max_blocking_threads(settings.blocking_threads())
                .build()
                .map_err(|e| format!("cannot start the runtime: {e}"))?;
            let engine = {
                let _inside = runtime.enter();
                Engine::new(&settings)
            };
            Ok(Shared {
                runtime,
                engine,
                contract: Contract::new(settings.request_limits()),
            })
        })
        .as_ref()
        .map_err(|e| PyRuntimeError::new_err(format!("head-impact: {e}")))
}

/// `(200, body)` or `(status, problem JSON)`.
fn answered(py: Python<'_>, result: Result<Vec<u8>, Problem>) -> (u16, Py<PyBytes>) {
    match result {
        Ok(body) => (200, PyBytes::new(py, &body).unbind()),
        Err(problem) => (
            problem.status,
            PyBytes::new(py, &problem.to_json()).unbind(),
        ),
    }
}

/// POST /impact: `(status, body)` for a request body.
#[pyfunction]
fn impact(py: Python<'_>, body: &[u8]) -> PyResult<(u16, Py<PyBytes>)> {
    let shared = shared()?;
    let result =
        py.allow_threads(|| head_impact::service::impact::solve_body(body, &shared.contract));
    Ok(answered(py, result))
}

/// POST /fit: `(status, body)` for a request body.
#[pyfunction]
fn fit(py: Python<'_>, body: &[u8]) -> PyResult<(u16, Py<PyBytes>)> {
    let shared = shared()?;
    let result = py.allow_threads(|| head_impact::service::fit::fit_body(body, &shared.contract));
    Ok(answered(py, result))
}

/// POST /severity: `(status, body)` for a request body.
#[pyfunction]
fn severity(py: Python<'_>, body: &[u8]) -> PyResult<(u16, Py<PyBytes>)> {
    let shared = shared()?;
    let result =
        py.allow_threads(|| head_impact::service::severity::severity_body(body, &shared.contract));
    Ok(answered(py, result))
}

/// POST /impact/uncertainty: `(status, body)` for a request body; the body is the JSON
/// statistics, or with `samples` the CSV table of the samples (POST /impact/uncertainty/csv).
#[pyfunction]
#[pyo3(signature = (body, samples = false))]
fn uncertainty(py: Python<'_>, body: &[u8], samples: bool) -> PyResult<(u16, Py<PyBytes>)> {
    let shared = shared()?;
    let body = Bytes::copy_from_slice(body);
    let encoding = if samples {
        Encoding::Csv
    } else {
        Encoding::Json
    };
    let result = py.allow_threads(|| {
        shared.runtime.block_on(async {
            head_impact::engine::uncertainty::answer(&shared.engine, body, encoding)
                .await
                .map(|(answer, _tier)| answer.to_vec())
        })
    });
    Ok(answered(py, result))
}

/// One column of a study's table as Python hands it over: the little-endian bytes of a
/// float64 array (NaN: no value), or one optional text a row.
enum Column {
    Numbers(Vec<f64>),
    Texts(Vec<Option<String>>),
}

impl Column {
    fn of(value: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(bytes) = value.downcast::<PyBytes>() {
            let bytes = bytes.as_bytes();
            if bytes.len() % 8 != 0 {
                return Err(PyRuntimeError::new_err(
                    "head-impact: a numeric column's bytes are not float64s",
                ));
            }
            Ok(Column::Numbers(
                bytes
                    .chunks_exact(8)
                    .map(|b| f64::from_le_bytes(b.try_into().unwrap_or_default()))
                    .collect(),
            ))
        } else {
            Ok(Column::Texts(value.extract()?))
        }
    }

    fn len(&self) -> usize {
        match self {
            Column::Numbers(numbers) => numbers.len(),
            Column::Texts(texts) => texts.len(),
        }
    }
}

/// Row `row` of `columns`, as the CSV table of them would read: each number the shortest
/// text that reads back as the same float64 (a NaN an empty cell, which keeps the base's
/// value), each text as given.
fn row_of(columns: &[Column], row: usize) -> RowCells {
    let mut numbers = ryu::Buffer::new();
    RowCells::Cells(
        columns
            .iter()
            .map(|column| match column {
                Column::Numbers(x) if x[row].is_nan() => String::new(),
                Column::Numbers(x) => numbers.format(x[row]).to_owned(),
                Column::Texts(t) => t[row].clone().unwrap_or_default(),
            })
            .collect(),
    )
}

/// POST /impact/study of a table given by columns: `names` (the header) and one column a
/// name, each the bytes of a float64 array or a list of optional texts, over `base` (the JSON
/// of the base request; empty: none), solved in process on `solver.max_concurrent` threads
/// ([`local_study`]). Answers `(200, (figures, warnings, problems))`, the answer columns of
/// the route's CSV table: `figures` the bytes of a float64 array of one column per figure
/// column after the other (NaN for an empty cell), `warnings` and `problems` a text a row;
/// or the problem's status and its JSON.
#[pyfunction]
fn study(
    py: Python<'_>,
    names: Vec<String>,
    columns: Vec<Bound<'_, PyAny>>,
    base: &[u8],
) -> PyResult<(u16, PyObject)> {
    let shared = shared()?;
    let columns = columns
        .iter()
        .map(Column::of)
        .collect::<PyResult<Vec<_>>>()?;
    let result = py.allow_threads(|| -> Result<FigureColumns, Problem> {
        let table = StudyTable::new(StudyBase::from_json_slice(base)?, &names)?;
        let rows = columns.first().map_or(0, Column::len);
        if columns.iter().any(|c| c.len() != rows) {
            return Err(Problem::internal());
        }
        let engine = &shared.engine;
        Ok(local_study::answer_rows(
            &table,
            rows,
            &|i| row_of(&columns, i),
            engine.contract(),
            engine.solver_concurrency(),
        ))
    });
    match result {
        Ok(answered) => {
            let values: Vec<u8> = answered
                .figures
                .iter()
                .flatten()
                .flat_map(|x| x.to_le_bytes())
                .collect();
            let columns = (
                PyBytes::new(py, &values),
                answered.warnings,
                answered.problems,
            );
            Ok((200, columns.into_pyobject(py)?.into_any().unbind()))
        }
        Err(problem) => Ok((
            problem.status,
            PyBytes::new(py, &problem.to_json()).into_any().unbind(),
        )),
    }
}

/// The columns of a study's answer after its inputs: `(name, unit, meaning)` of each figure
/// column, in order (then `warnings` and `problem`).
#[pyfunction]
fn figure_columns() -> Vec<(String, &'static str, String)> {
    head_impact::contract::study::figure_columns()
        .into_iter()
        .map(|c| (c.name, c.unit, c.meaning))
        .collect()
}

/// The input columns a study may have: `(field path, unit)` of each.
#[pyfunction]
fn input_columns() -> Vec<(&'static str, &'static str)> {
    head_impact::contract::study::input_columns()
        .into_iter()
        .map(|c| (c.path, c.unit))
        .collect()
}

/// The module.
#[pymodule]
fn _head_impact(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    module.add(
        "TRAILING_COLUMNS",
        head_impact::contract::study::TRAILING_COLUMNS.to_vec(),
    )?;
    module.add_function(wrap_pyfunction!(impact, module)?)?;
    module.add_function(wrap_pyfunction!(fit, module)?)?;
    module.add_function(wrap_pyfunction!(severity, module)?)?;
    module.add_function(wrap_pyfunction!(uncertainty, module)?)?;
    module.add_function(wrap_pyfunction!(study, module)?)?;
    module.add_function(wrap_pyfunction!(figure_columns, module)?)?;
    module.add_function(wrap_pyfunction!(input_columns, module)?)?;
    Ok(())
}

//! `ringnet._ringnet`: the Python extension. It owns only the seam between Python and the
//! host crate: scenarios held as their TOML table and re-checked on every edit, runs and
//! sweeps on a worker thread with the GIL released and Ctrl-C turned into a clean stop, and
//! tables handed to numpy as owned vectors (no copy after the column is built). Everything
//! else (pandas frames, the `Run` object) is the pure-Python layer in `ringnet/__init__.py`.

use numpy::PyArray1;
use pyo3::exceptions::{
    PyFileNotFoundError, PyKeyError, PyOSError, PyPermissionError, PyRuntimeError, PyTypeError,
    PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use ringnet::parallel::Pool;
use ringnet::run::{check_out_dir, simulate_with, write_outputs, Progress};
use ringnet::scenario::{self, Scenario, ScenarioError};
use ringnet::{output, streams, sweep};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use toml::Value;

/// A scenario error as the `ValueError` Python sees, with `ringnet check`'s message; any other
/// error (a file that cannot be read) as an `OSError`.
fn py_err(e: anyhow::Error) -> PyErr {
    if let Some(se) = e.downcast_ref::<ScenarioError>() {
        PyValueError::new_err(se.to_string())
    } else if e.downcast_ref::<std::io::Error>().is_some() {
        PyOSError::new_err(format!("{e:#}"))
    } else {
        PyRuntimeError::new_err(format!("{e:#}"))
    }
}

/// Runs `f` on a worker thread with the GIL released. If Python sees a signal (Ctrl-C) the
/// run is asked to stop through `cancel`, and its result is still returned with the
/// `KeyboardInterrupt`, so the caller can write what the run has before raising it.
fn detached<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    f: impl FnOnce() -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    std::thread::scope(|s| {
        let handle = s.spawn(f);
        let mut interrupt = None;
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
        }
        match py.detach(|| handle.join()) {
            Ok(v) => Ok((v, interrupt)),
            Err(_) => Err(PyRuntimeError::new_err(
                "the run panicked (a bug: please report it)",
            )),
        }
    })
}

/// A checked scenario. Items are the dotted keys of the scenario file
/// (`sc["model.boulder.diameter_m"] = 0.5`); every edit is checked as `ringnet check` would,
/// and an invalid one raises `ValueError` and leaves the scenario as it was.
#[pyclass(module = "ringnet._ringnet", name = "Scenario")]
#[derive(Clone)]
struct PyScenario {
    table: toml::Table,
    checked: Scenario,
    edits: Vec<String>,
}

fn to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        Value::Float(f) => f.into_pyobject(py)?.into_any().unbind(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) => {
            let items: PyResult<Vec<Py<PyAny>>> = a.iter().map(|x| to_py(py, x)).collect();
            PyList::new(py, items?)?.into_any().unbind()
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

fn from_py(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<Value>> = v.try_iter()?.map(|x| from_py(&x?)).collect();
        return Ok(Value::Array(items?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract()?, from_py(&x)?);
        }
        return Ok(Value::Table(t));
    }
    // numpy scalars and other numbers
    if let Ok(f) = v.extract::<f64>() {
        return Ok(Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "cannot put a {} into a scenario (allowed: bool, int, float, str, list, dict)",
        v.get_type().name()?
    )))
}

/// The value at a dotted key path of a table.
fn lookup<'a>(t: &'a toml::Table, key: &str) -> Option<&'a Value> {
    let mut segs = key.split('.');
    let mut cur = t.get(segs.next()?)?;
    for s in segs {
        cur = cur.as_table()?.get(s)?;
    }
    Some(cur)
}

impl PyScenario {
    fn from_checked(sc: Scenario) -> PyResult<Self> {
        let table: toml::Table = toml::from_str(&sc.source)
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", sc.file)))?;
        Ok(PyScenario {
            table,
            checked: sc,
            edits: Vec::new(),
        })
    }

    /// The scenario with defaults filled in, as one table (for keys the file leaves out).
    fn with_defaults(&self) -> toml::Table {
        let mut root = toml::Table::new();
        if let Ok(v) = Value::try_from(&self.checked.model) {
            root.insert("model".into(), v);
        }
        if let Ok(v) = Value::try_from(&self.checked.run) {
            root.insert("run".into(), v);
        }
        if let Ok(v) = Value::try_from(&self.checked.output) {
            root.insert("output".into(), v);
        }
        root
    }
}

#[pymethods]
impl PyScenario {
    fn __getitem__(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        let defaults = self.with_defaults();
        match lookup(&self.table, key).or_else(|| lookup(&defaults, key)) {
            Some(v) => to_py(py, v),
            None => Err(PyKeyError::new_err(format!(
                "{key}: no such key in scenario {:?}",
                self.checked.meta.name
            ))),
        }
    }

    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let value = from_py(value)?;
        let mut table = self.table.clone();
        sweep::set_key(&mut table, key, value.clone())
            .map_err(|m| PyValueError::new_err(format!("{}: {key}: {m}", self.checked.file)))?;
        let text =
            toml::to_string(&table).map_err(|e| PyValueError::new_err(format!("{key}: {e}")))?;
        let edit = format!("{key} = {}", sweep::value_text(&value));
        let file = match self.checked.file.split_once(" (with ") {
            Some((f, _)) => f.to_string(),
            None => self.checked.file.clone(),
        };
        let mut edits = self.edits.clone();
        edits.push(edit);
        let label = format!("{file} (with {})", edits.join(", "));
        let checked =
            scenario::parse_str(&text, &label).map_err(|e| PyValueError::new_err(e.to_string()))?;
        *self = PyScenario {
            table,
            checked,
            edits,
        };
        Ok(())
    }

    fn __contains__(&self, key: &str) -> bool {
        lookup(&self.table, key).is_some() || lookup(&self.with_defaults(), key).is_some()
    }

    /// The scenario's name (`scenario.name`).
    #[getter]
    fn name(&self) -> String {
        self.checked.meta.name.clone()
    }

    /// The file it was loaded from, with its edits.
    #[getter]
    fn file(&self) -> String {
        self.checked.file.clone()
    }

    /// The scenario as TOML text (the file's text until it is edited).
    fn to_toml(&self) -> String {
        self.checked.source.clone()
    }

    /// A copy to edit independently.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, kind={:?}, file={:?})",
            self.checked.meta.name,
            lookup(&self.table, "model.kind")
                .and_then(Value::as_str)
                .unwrap_or("?"),
            self.checked.file
        )
    }
}

/// Loads and checks a scenario file; raises `ValueError` with `ringnet check`'s messages.
#[pyfunction]
fn load_scenario(path: PathBuf) -> PyResult<PyScenario> {
    if let Err(e) = std::fs::metadata(&path) {
        let msg = format!("cannot read scenario file {}: {e}", path.display());
        return Err(match e.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
            _ => PyOSError::new_err(msg),
        });
    }
    let sc = scenario::load(&path).map_err(|e| PyValueError::new_err(e.to_string()))?;
    PyScenario::from_checked(sc)
}

/// Checks scenario text; `file` names it in messages.
#[pyfunction]
fn parse_scenario(text: &str, file: &str) -> PyResult<PyScenario> {
    let sc = scenario::parse_str(text, file).map_err(|e| PyValueError::new_err(e.to_string()))?;
    PyScenario::from_checked(sc)
}

/// One table of a run: its name, its column names and one numpy array per column.
type PyTable = (String, Vec<String>, Vec<Py<PyArray1<f64>>>);

/// Runs a scenario and writes its outputs into `out` (as `ringnet run --out`). Returns the
/// summary (JSON text), whether the run completed, and its tables.
#[pyfunction]
#[pyo3(signature = (scenario, out, threads = 1, progress = true, force = false))]
fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    out: PathBuf,
    threads: usize,
    progress: bool,
    force: bool,
) -> PyResult<(String, bool, Vec<PyTable>)> {
    let sc = &scenario.checked;
    check_out_dir(&out, force).map_err(py_err)?;
    let pool = Pool::new(threads.max(1)).map_err(py_err)?;
    let cancel = AtomicBool::new(false);
    let (result, interrupt) = detached(py, &cancel, || {
        let mut bar = Progress::new(progress);
        let r = simulate_with(sc, &pool, &mut |t, t_end| bar.update(t, t_end), &cancel);
        bar.finish();
        let (output, wall_s) = r?;
        write_outputs(sc, &out, &output, wall_s)?;
        let meta = output::RunMeta {
            scenario: sc.meta.name.clone(),
            wall_s,
        };
        let summary = output::summary::summary_value(&output, &meta);
        anyhow::Ok((summary, output))
    })?;
    let (summary, output) = result.map_err(py_err)?;
    if let Some(e) = interrupt {
        return Err(e);
    }
    let mut tables = Vec::new();
    for t in output.tables {
        let arrays = (0..t.columns.len())
            .map(|j| {
                let col: Vec<f64> = t.rows.iter().map(|r| r[j]).collect();
                PyArray1::from_vec(py, col).unbind()
            })
            .collect();
        tables.push((t.name, t.columns, arrays));
    }
    let text =
        serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((text, !output.interrupted, tables))
}

/// A decoded sensor: its id, name and CSV file.
type DecodedSensor = (u16, String, PathBuf);

/// Decodes an instrument stream into one CSV file per sensor in `out_dir` (as
/// `ringnet decode`); returns the report text, whether the stream is complete, and each
/// sensor's (id, name, CSV path).
#[pyfunction]
fn decode(path: PathBuf, out_dir: PathBuf) -> PyResult<(String, bool, Vec<DecodedSensor>)> {
    let report = streams::decode_to_csv(&path, &out_dir)
        .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
    let sensors = report
        .sensors
        .iter()
        .map(|s| (s.info.id, s.info.name.as_str().to_string(), s.csv.clone()))
        .collect();
    Ok((report.to_string(), report.is_complete(), sensors))
}

/// Runs a sweep file into `out` (as `ringnet sweep`, resuming an interrupted one); returns
/// (runs complete, runs failed, runs read back from an earlier sweep, path of `sweep.csv`).
#[pyfunction]
#[pyo3(signature = (path, out, threads = 0, progress = true, force = false))]
fn run_sweep(
    py: Python<'_>,
    path: PathBuf,
    out: PathBuf,
    threads: usize,
    progress: bool,
    force: bool,
) -> PyResult<(usize, usize, usize, PathBuf)> {
    let plan = sweep::plan(&path).map_err(py_err)?;
    let opts = sweep::SweepOptions {
        out_dir: out.clone(),
        threads,
        force,
        progress,
    };
    let cancel = AtomicBool::new(false);
    let (result, interrupt) = detached(py, &cancel, || {
        sweep::execute(&plan, &opts, &cancel, &sweep::experiment_runner)
    })?;
    let report = result.map_err(py_err)?;
    if let Some(e) = interrupt {
        return Err(e);
    }
    let count =
        |f: fn(&sweep::RunStatus) -> bool| report.results.iter().filter(|r| f(&r.status)).count();
    Ok((
        count(|s| *s == sweep::RunStatus::Complete),
        count(|s| matches!(s, sweep::RunStatus::Failed(_))),
        report.resumed,
        out.join("sweep.csv"),
    ))
}

/// The version of the ringnet crates this extension was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _ringnet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(parse_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(decode, m)?)?;
    m.add_function(wrap_pyfunction!(run_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}

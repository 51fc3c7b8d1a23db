//! The one exception the package raises for a scene that cannot be loaded, built or rendered
//! (`glint.SceneError`): the CLI's located diagnostics, with the first error's file, line,
//! column, scene path and message as attributes, and every error and warning as dictionaries.

use glint::Diagnostic;
use glint::pipeline::Failure;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

pyo3::create_exception!(
    glint,
    SceneError,
    PyException,
    "A scene could not be loaded, built or rendered. Attributes: file, line, column (None when \
     not known), path (where in the scene, e.g. Objects.Mesh[2].Material), message, errors and \
     warnings (lists of dicts with the same keys)."
);

/// One diagnostic as a dictionary: file, line, column, path, message, help.
pub fn diagnostic_dict<'py>(py: Python<'py>, d: &Diagnostic) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("file", d.file.to_string_lossy())?;
    dict.set_item("line", d.loc.map(|l| l.line))?;
    dict.set_item("column", d.loc.map(|l| l.col))?;
    dict.set_item("path", &d.path)?;
    dict.set_item("message", &d.message)?;
    dict.set_item("help", d.help.as_deref())?;
    Ok(dict)
}

/// The exception for `failure`: its message is every error as the CLI prints them, one a line.
pub fn scene_error(py: Python<'_>, failure: &Failure) -> PyErr {
    let text = failure.errors.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n");
    let err = SceneError::new_err(text);
    if let Err(e) = describe(py, &err, failure) {
        return e;
    }
    err
}

/// A `SceneError` about `file` with no place in it (an output that cannot be written).
pub fn file_error(py: Python<'_>, file: &std::path::Path, message: String) -> PyErr {
    let failure =
        Failure { file: file.to_path_buf(), errors: vec![Diagnostic::new(file, None, "", message)], warnings: vec![] };
    scene_error(py, &failure)
}

fn describe(py: Python<'_>, err: &PyErr, failure: &Failure) -> PyResult<()> {
    let value = err.value(py);
    let first = failure.errors.first();
    value.setattr("file", failure.file.to_string_lossy())?;
    value.setattr("line", first.and_then(|d| d.loc).map(|l| l.line))?;
    value.setattr("column", first.and_then(|d| d.loc).map(|l| l.col))?;
    value.setattr("path", first.map(|d| d.path.as_str()).unwrap_or(""))?;
    value.setattr("message", first.map(|d| d.message.as_str()).unwrap_or(""))?;
    let list = |ds: &[Diagnostic]| ds.iter().map(|d| diagnostic_dict(py, d)).collect::<PyResult<Vec<_>>>();
    value.setattr("errors", list(&failure.errors)?)?;
    value.setattr("warnings", list(&failure.warnings)?)?;
    Ok(())
}

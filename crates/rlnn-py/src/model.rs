//! Trained models: `rlnn.QNetwork` (the RLNN's back-propagation network) and `rlnn.QTable` (the
//! tabular baseline), read from the CLI's safetensors files, evaluated on numpy observations.

use std::path::PathBuf;

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rlnn_core::agent::{Agent, RlnnAgent, RlnnConfig, TabularAgent, greedy};
use rlnn_core::experiment::{
    ExperimentConfig, Learner, export_onnx as core_export_onnx, load_learner, load_run_model,
    model_bytes, onnx_bytes, run_dir_of_model, write_onnx_export,
};
use rlnn_core::nn::{Mlp, MlpShape};
use rlnn_core::output::write_output;
use rlnn_core::{Error, Real};

use crate::arrays;
use crate::errors::{CoreResultExt, argument_error, detach_guarded, guarded};

/// Q-values of one observation `(inputs,)` or a batch `(batch, inputs)` of float32 readings, as
/// float32 `(outputs,)` or `(batch, outputs)`.
fn predict_with<'py>(
    obs: &Bound<'py, PyAny>,
    inputs: usize,
    outputs: usize,
    q: impl Fn(&[Real], &mut [Real]),
) -> PyResult<Bound<'py, PyAny>> {
    let py = obs.py();
    let want = format!("a float32 array of shape ({inputs},) or (batch, {inputs})");
    let array = arrays::f32_array(obs, "obs", &want)?;
    let shape = array.shape().to_vec();
    let rows = match shape.as_slice() {
        [n] if *n == inputs => None,
        [b, n] if *n == inputs => Some(*b),
        _ => {
            return Err(argument_error(format!(
                "obs must be {want}, got {}",
                arrays::describe(obs)
            )));
        }
    };
    let x = array
        .as_slice()
        .map_err(|e| argument_error(e.to_string()))?;
    let mut out = vec![0.0; rows.unwrap_or(1) * outputs];
    guarded(|| {
        for (row, q_row) in x.chunks_exact(inputs).zip(out.chunks_exact_mut(outputs)) {
            q(row, q_row);
        }
        Ok(())
    })?;
    let q = PyArray1::from_vec(py, out);
    Ok(match rows {
        None => q.into_any(),
        Some(b) => q.reshape([b, outputs])?.into_any(),
    })
}

/// Greedy actions (eq. 2) from Q-values returned by [`predict_with`].
fn act_from<'py>(q: &Bound<'py, PyAny>, outputs: usize) -> PyResult<Bound<'py, PyAny>> {
    let py = q.py();
    let q = q.cast::<numpy::PyArrayDyn<f32>>()?.readonly();
    let values = q.as_slice().map_err(|e| argument_error(e.to_string()))?;
    if q.ndim() == 1 {
        return Ok((greedy(values) as i64).into_pyobject(py)?.into_any());
    }
    let actions: Vec<i64> = values
        .chunks_exact(outputs)
        .map(|row| greedy(row) as i64)
        .collect();
    Ok(PyArray1::from_vec(py, actions).into_any())
}

/// The RLNN's Q-network: `Q(x) = w2 @ sigmoid(w1 @ x + b1) + b2`, one output per action.
///
/// Build it from its four float32 arrays (`w1 (hidden, inputs)`, `b1 (hidden,)`, `w2 (outputs,
/// hidden)`, `b2 (outputs,)`), or load a trained one with `QNetwork.load`.
#[pyclass(module = "rlnn", name = "QNetwork", frozen)]
pub struct PyQNetwork {
    pub net: Mlp,
    /// The config of the run it was trained in, when it came from one: what its policy card
    /// is built from.
    pub run_config: Option<Box<ExperimentConfig>>,
}

fn matrix(obj: &Bound<'_, PyAny>, name: &str, dims: usize) -> PyResult<(Vec<usize>, Vec<f32>)> {
    let want = if dims == 2 {
        "a 2-D float32 array"
    } else {
        "a 1-D float32 array"
    };
    let a = arrays::f32_array(obj, name, want)?;
    if a.ndim() != dims {
        return Err(argument_error(format!(
            "{name} must be {want}, got {}",
            arrays::describe(obj)
        )));
    }
    Ok((
        a.shape().to_vec(),
        a.as_slice()
            .map_err(|e| argument_error(e.to_string()))?
            .to_vec(),
    ))
}

#[pymethods]
impl PyQNetwork {
    #[new]
    fn new(
        w1: &Bound<'_, PyAny>,
        b1: &Bound<'_, PyAny>,
        w2: &Bound<'_, PyAny>,
        b2: &Bound<'_, PyAny>,
    ) -> PyResult<PyQNetwork> {
        let (w1s, w1) = matrix(w1, "w1", 2)?;
        let (_, b1) = matrix(b1, "b1", 1)?;
        let (w2s, w2) = matrix(w2, "w2", 2)?;
        let (_, b2) = matrix(b2, "b2", 1)?;
        let shape = MlpShape {
            inputs: w1s[1],
            hidden: w1s[0],
            outputs: w2s[0],
        };
        if w2s[1] != shape.hidden {
            return Err(argument_error(format!(
                "w2 must have shape ({}, {}) to follow w1 {:?}, got {:?}",
                shape.outputs, shape.hidden, w1s, w2s
            )));
        }
        let net = guarded(|| Mlp::from_row_major(shape, &w1, &b1, &w2, &b2).or_raise())?;
        Ok(PyQNetwork {
            net,
            run_config: None,
        })
    }

    /// Load a trained network: a `model.safetensors` file written by `rlnn train` (or
    /// `rlnn.train`), or a run folder holding one. A run's network (a folder, or its
    /// `model.safetensors` beside its `config.toml`) keeps the run's config for `to_onnx`'s
    /// policy card, as `rlnn export` reads it.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyQNetwork> {
        let (config, learner) = guarded(|| match run_dir_of_model(&path) {
            Some(dir) => load_run_model(&dir)
                .map(|(config, learner)| (Some(Box::new(config.into_inner())), learner))
                .or_raise(),
            None => load_learner(&path)
                .map(|learner| (None, learner))
                .or_raise(),
        })?;
        match learner {
            Learner::Rlnn(agent) => Ok(PyQNetwork {
                net: agent.into_network(),
                run_config: config,
            }),
            Learner::Tabular(_) => Err(crate::errors::CoreError(Error::bad_file(
                &path,
                "holds a tabular Q-table, not a Q-network; load it with rlnn.QTable.load",
            ))
            .into()),
        }
    }

    /// Q-values of one observation `(inputs,)` or a batch `(batch, inputs)` (float32), as
    /// float32 `(5,)` or `(batch, 5)`.
    fn predict<'py>(&self, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.net.shape();
        predict_with(obs, s.inputs, s.outputs, |x, q| self.net.forward(x, q))
    }

    /// The greedy action (eq. 2) for one observation (an int), or for a batch (an int64 array).
    fn act<'py>(&self, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        act_from(&self.predict(obs)?, self.net.shape().outputs)
    }

    /// Write the network as a safetensors model file (the layout `rlnn train` writes).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        guarded(|| {
            let config = RlnnConfig {
                network: self.net.shape(),
                ..RlnnConfig::default()
            };
            let mut agent = RlnnAgent::new(config, 0).or_raise()?;
            agent.set_network(self.net.clone()).or_raise()?;
            write_output(&path, &model_bytes(&Learner::Rlnn(agent))).or_raise()
        })
    }

    /// Write the network as an ONNX model (opset 13, what `rlnn export --onnx` writes): input
    /// `obs` float32 `(batch, inputs)`, output `q` float32 `(batch, outputs)`, for onnxruntime.
    /// A network of a run (`Run.model`, or `QNetwork.load` of a run) also writes its policy
    /// card to `path` + ".json", the card `rlnn export` writes for that run; one built from
    /// arrays or a bare model file has no config to build a card from.
    fn to_onnx(&self, path: PathBuf) -> PyResult<()> {
        guarded(|| {
            write_onnx_export(&self.net, self.run_config.as_deref(), &path)
                .map(|_| ())
                .or_raise()
        })
    }

    /// `(inputs, hidden, outputs)`.
    #[getter]
    fn shape(&self) -> (usize, usize, usize) {
        let s = self.net.shape();
        (s.inputs, s.hidden, s.outputs)
    }

    /// Input-to-hidden weights, float32 `(hidden, inputs)` (a copy).
    #[getter]
    fn w1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.net.shape();
        Ok(PyArray1::from_vec(py, self.net.to_row_major().w1)
            .reshape([s.hidden, s.inputs])?
            .into_any())
    }

    /// Hidden biases, float32 `(hidden,)`.
    #[getter]
    fn b1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.net.b1().as_slice())
    }

    /// Hidden-to-output weights, float32 `(outputs, hidden)` (a copy).
    #[getter]
    fn w2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.net.shape();
        Ok(PyArray1::from_vec(py, self.net.to_row_major().w2)
            .reshape([s.outputs, s.hidden])?
            .into_any())
    }

    /// Output biases, float32 `(outputs,)`.
    #[getter]
    fn b2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.net.b2().as_slice())
    }

    fn __repr__(&self) -> String {
        let s = self.net.shape();
        format!("QNetwork({}-{}-{})", s.inputs, s.hidden, s.outputs)
    }
}

/// The tabular baseline's Q-table: readings binned per sensor, one row per combination of bins.
#[pyclass(module = "rlnn", name = "QTable", frozen)]
pub struct PyQTable {
    pub agent: TabularAgent,
}

#[pymethods]
impl PyQTable {
    /// Load a trained table: a `model.safetensors` file of a tabular run, or the run folder.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyQTable> {
        match guarded(|| load_learner(&path).or_raise())? {
            Learner::Tabular(agent) => Ok(PyQTable { agent }),
            Learner::Rlnn(_) => Err(crate::errors::CoreError(Error::bad_file(
                &path,
                "holds a Q-network, not a tabular Q-table; load it with rlnn.QNetwork.load",
            ))
            .into()),
        }
    }

    /// A table has no network to export: always raises `ArgumentError` (a `ValueError`)
    /// saying so; the run's `model.safetensors` is its portable form.
    fn to_onnx(&self, path: PathBuf) -> PyResult<()> {
        let _ = path; // nothing is ever written there
        guarded(|| {
            onnx_bytes(&Learner::Tabular(self.agent.clone()))
                .or_raise()
                .map(|_| ())
        })
    }

    /// Q-values of one observation `(inputs,)` or a batch `(batch, inputs)` (float32), as
    /// float32 `(5,)` or `(batch, 5)`.
    fn predict<'py>(&self, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        predict_with(
            obs,
            self.agent.inputs(),
            self.agent.num_actions(),
            |x, q| self.agent.q_values(x, q),
        )
    }

    /// The greedy action for one observation (an int), or for a batch (an int64 array).
    fn act<'py>(&self, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        act_from(&self.predict(obs)?, self.agent.num_actions())
    }

    /// The table row of one observation (float32 `(inputs,)`).
    fn state_index(&self, obs: &Bound<'_, PyAny>) -> PyResult<usize> {
        let n = self.agent.inputs();
        let want = format!("a float32 array of shape ({n},)");
        let a = arrays::f32_array(obs, "obs", &want)?;
        if a.shape() != [n] {
            return Err(argument_error(format!(
                "obs must be {want}, got {}",
                arrays::describe(obs)
            )));
        }
        let x = a.as_slice().map_err(|e| argument_error(e.to_string()))?;
        guarded(|| Ok(self.agent.state_index(x)))
    }

    /// The table, float32 `(states, 5)` (a copy).
    #[getter]
    fn q_table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (states, actions) = self.agent.table_shape();
        Ok(PyArray1::from_slice(py, self.agent.q_table())
            .reshape([states, actions])?
            .into_any())
    }

    /// The inner bin edges, float32 `(bins - 1,)`: a reading `r` falls in bin `#(edges <= r)`.
    #[getter]
    fn bin_edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.agent.bin_edges())
    }

    /// Readings per observation.
    #[getter]
    fn inputs(&self) -> usize {
        self.agent.inputs()
    }

    fn __repr__(&self) -> String {
        let (states, actions) = self.agent.table_shape();
        format!(
            "QTable(states={states}, actions={actions}, bins={})",
            self.agent.bin_edges().len() + 1
        )
    }
}

/// The Python object for a trained learner: a `QNetwork` or a `QTable`.
pub fn model_object(
    py: Python<'_>,
    learner: Learner,
    config: &ExperimentConfig,
) -> PyResult<Py<PyAny>> {
    Ok(match learner {
        Learner::Rlnn(agent) => Py::new(
            py,
            PyQNetwork {
                net: agent.into_network(),
                run_config: Some(Box::new(config.clone())),
            },
        )?
        .into_any(),
        Learner::Tabular(agent) => Py::new(py, PyQTable { agent })?.into_any(),
    })
}

/// Export the Q-network of `model` (a run folder, or a model file) as `rlnn export --onnx`
/// does: the ONNX file `onnx` and, for a run, its policy card `onnx` + ".json" (every
/// observation entry and how to compute it, each action's wheel speeds, the step, robot and
/// sensors). Returns both paths; the card's is None for a bare model file, which has no
/// config to build it from.
#[pyfunction]
pub fn export_onnx(
    py: Python<'_>,
    model: PathBuf,
    onnx: PathBuf,
) -> PyResult<(String, Option<String>)> {
    let done = detach_guarded(py, move || core_export_onnx(&model, &onnx))?.or_raise()?;
    let show = |p: &std::path::Path| p.display().to_string();
    Ok((show(&done.onnx), done.card.as_deref().map(show)))
}

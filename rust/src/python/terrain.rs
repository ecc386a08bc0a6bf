//! Python form of a terrain: `None`, a kind name (`"flat"`, `"rough"`, `"slope"`, `"steps"`)
//! or a dict `{"kind": ..., <parameters>}` (SI units, angles in rad), shared by the
//! `Simulator` and the env keywords. See `Simulator` in `_core.pyi` for the keys.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::physics::terrain::{GridExtent, Terrain, TerrainSpec};
use crate::python::convert::to_py_err;

/// A terrain recipe and the grid it is built on; rebuilding it gives the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainConfig {
    /// The generator and its parameters.
    pub spec: TerrainSpec,
    /// The grid a height field covers (unused for flat).
    pub extent: GridExtent,
}

impl Default for TerrainConfig {
    fn default() -> Self {
        TerrainConfig {
            spec: TerrainSpec::Flat,
            extent: GridExtent::default(),
        }
    }
}

const KEYS: &str = "kind, rms, correlation, seed (rough); angle, start (slope); height, run, \
                    start (steps); x, y, spacing (grid, any kind)";

impl TerrainConfig {
    /// Builds the terrain.
    pub fn build(&self) -> PyResult<Terrain> {
        self.spec.build(&self.extent).map_err(to_py_err)
    }

    /// Parses the Python form (see the module docs); unknown kinds or keys raise
    /// `ValueError` listing the allowed ones, bad values one naming the parameter and range.
    pub fn from_py(obj: Option<&Bound<'_, PyAny>>) -> PyResult<TerrainConfig> {
        let Some(obj) = obj.filter(|o| !o.is_none()) else {
            return Ok(TerrainConfig::default());
        };
        let dict = if let Ok(kind) = obj.extract::<String>() {
            let d = PyDict::new(obj.py());
            d.set_item("kind", kind)?;
            d
        } else {
            obj.cast::<PyDict>()
                .map_err(|_| {
                    PyValueError::new_err(format!(
                        "terrain = {obj} is invalid: expected None, a kind name or a dict with \
                         keys {KEYS}"
                    ))
                })?
                .clone()
        };
        let kind: String = match dict.get_item("kind")? {
            Some(k) => k.extract()?,
            None => {
                return Err(PyValueError::new_err(format!(
                    "terrain dict needs \"kind\"; keys: {KEYS}"
                )))
            }
        };
        let num = |key: &'static str, default: f64| -> PyResult<f64> {
            match dict.get_item(key)? {
                Some(v) => v.extract::<f64>().map_err(|_| {
                    PyValueError::new_err(format!(
                        "terrain[{key:?}] = {v} is invalid: expected a number"
                    ))
                }),
                None => Ok(default),
            }
        };
        let spec = match kind.as_str() {
            "flat" => TerrainSpec::Flat,
            "rough" => TerrainSpec::Rough {
                rms: num("rms", 0.02)?,
                correlation: num("correlation", 0.3)?,
                seed: {
                    match dict.get_item("seed")? {
                        Some(v) => v.extract::<u64>().map_err(|_| {
                            PyValueError::new_err(format!(
                                "terrain[\"seed\"] = {v} is invalid: expected an integer in [0, 2**64)"
                            ))
                        })?,
                        None => 0,
                    }
                },
            },
            "slope" => TerrainSpec::Slope {
                angle: num("angle", 0.1)?,
                start: num("start", 1.0)?,
            },
            "steps" => TerrainSpec::Steps {
                height: num("height", 0.05)?,
                run: num("run", 0.4)?,
                start: num("start", 1.0)?,
            },
            other => {
                return Err(PyValueError::new_err(format!(
                    "terrain kind = {other:?} is invalid: expected one of \"flat\", \"rough\", \
                     \"slope\", \"steps\""
                )))
            }
        };
        let d = GridExtent::default();
        let pair = |key: &'static str, default: [f64; 2]| -> PyResult<[f64; 2]> {
            match dict.get_item(key)? {
                Some(v) => v.extract::<(f64, f64)>().map(|(a, b)| [a, b]).map_err(|_| {
                    PyValueError::new_err(format!(
                        "terrain[{key:?}] = {v} is invalid: expected (min, max) in m"
                    ))
                }),
                None => Ok(default),
            }
        };
        let extent = GridExtent {
            x: pair("x", d.x)?,
            y: pair("y", d.y)?,
            spacing: num("spacing", d.spacing)?,
        };
        let own: &[&str] = match spec {
            TerrainSpec::Flat => &[],
            TerrainSpec::Rough { .. } => &["rms", "correlation", "seed"],
            TerrainSpec::Slope { .. } => &["angle", "start"],
            TerrainSpec::Steps { .. } => &["height", "run", "start"],
        };
        let used: Vec<&str> = ["kind", "x", "y", "spacing"]
            .iter()
            .chain(own)
            .copied()
            .collect();
        for key in dict.keys() {
            let k: String = key.extract()?;
            if !used.contains(&k.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "terrain key {k:?} is invalid for kind {kind:?}: keys are {KEYS}"
                )));
            }
        }
        let config = TerrainConfig { spec, extent };
        config.spec.validate(&config.extent).map_err(to_py_err)?;
        Ok(config)
    }

    /// The dict form (round-trips through [`TerrainConfig::from_py`]).
    pub fn to_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match self.spec {
            TerrainSpec::Flat => d.set_item("kind", "flat")?,
            TerrainSpec::Rough {
                rms,
                correlation,
                seed,
            } => {
                d.set_item("kind", "rough")?;
                d.set_item("rms", rms)?;
                d.set_item("correlation", correlation)?;
                d.set_item("seed", seed)?;
            }
            TerrainSpec::Slope { angle, start } => {
                d.set_item("kind", "slope")?;
                d.set_item("angle", angle)?;
                d.set_item("start", start)?;
            }
            TerrainSpec::Steps { height, run, start } => {
                d.set_item("kind", "steps")?;
                d.set_item("height", height)?;
                d.set_item("run", run)?;
                d.set_item("start", start)?;
            }
        }
        d.set_item("x", (self.extent.x[0], self.extent.x[1]))?;
        d.set_item("y", (self.extent.y[0], self.extent.y[1]))?;
        d.set_item("spacing", self.extent.spacing)?;
        Ok(d)
    }
}

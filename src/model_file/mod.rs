//! Saved models: the JSON files `dad fit` writes and `dad eval` / `dad predict` read.
//!
//! Format `dad-model`, version 1 (one JSON object):
//!
//! | key | meaning |
//! |---|---|
//! | `format` | `"dad-model"` |
//! | `version` | `1`; a reader refuses other versions |
//! | `method` | `"initial"` (the learner alone) or `"dad"` (Alg. 1's selected model) |
//! | `dad_iteration` | the DaD iteration the model comes from (0 = the initial model) |
//! | `validation_error` | its multi-step error on the validation trajectories: a number, or `"inf"` / `"NaN"` when a roll-out diverged (`null`, which earlier versions wrote then, reads as NaN) |
//! | `state_columns`, `control_columns` | the data columns of x and u, in order |
//! | `data` | the data file it was fitted on, as given |
//! | `config` | the resolved `dad fit` config (TOML) that made it |
//! | `model` | the fitted map, tagged by `learner` (below) |
//!
//! `model` for `"learner": "ridge"`: `n_x`, `n_u`, the input standardisation `mean` and
//! `std` (n + m each), and `weights`, (n + m + 1) × n with the intercept last, so that
//! x̂' = x + Wᵀ[(z − mean)/std; 1]. For `"learner": "rff"`: the same plus `include_linear`,
//! `sigma`, the random features `omega` (D × (n + m), standardised units) and `phase` (D),
//! and `weights` of D (+ n + m) + 1 rows. A matrix is `{"rows", "cols", "data"}` with `data`
//! row-major. Numbers are written in shortest round-trip form and read back exactly, so a
//! loaded model predicts the same bits as the one that was saved.

use std::path::Path;

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::learn::rff::{RandomFeatures, RffModel};
use crate::learn::ridge::RidgeModel;
use crate::learn::{Fitted, Learned, Model, Standardizer};

/// The `format` value.
pub const FORMAT: &str = "dad-model";
/// The version this build writes and reads.
pub const VERSION: u32 = 1;

/// Why a model file could not be written or read.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ModelFileError {
    /// The file could not be read.
    #[error("{path}: cannot read: {msg}")]
    Io {
        /// The file name as given.
        path: String,
        /// The OS error.
        msg: String,
    },
    /// Not valid JSON, or not this schema.
    #[error("{path}:{line}:{col}: {msg}")]
    Parse {
        /// The file name as given.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// The parser's message.
        msg: String,
    },
    /// Valid JSON with inconsistent content (format, version, shapes, non-finite values).
    #[error("{path}: {msg}")]
    Invalid {
        /// The file name as given.
        path: String,
        /// What is wrong.
        msg: String,
    },
    /// The model type has no file format.
    #[error("this model type cannot be saved")]
    Unsupported,
}

/// Why a [`SavedModel`] does not make a model: the field at fault and what is wrong. The
/// file reader reports it as [`ModelFileError::Invalid`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SavedModelError {
    /// A matrix whose `data` does not hold `rows × cols` entries.
    #[error("{what}: {len} entries for {rows} × {cols}")]
    Entries {
        /// The field, e.g. `model.weights`.
        what: &'static str,
        /// `data.len()`.
        len: usize,
        /// `rows`.
        rows: usize,
        /// `cols`.
        cols: usize,
    },
    /// A NaN or infinite number.
    #[error("{what}[{index}] is not finite")]
    NotFinite {
        /// The field, e.g. `model.mean`.
        what: &'static str,
        /// 0-based index of the first non-finite entry.
        index: usize,
    },
    /// `mean` and `std` do not have n_x + n_u entries, or n_x is 0.
    #[error("model: mean and std need n_x + n_u = {needed} entries (got {mean}, {std}), n_x >= 1")]
    Standardizer {
        /// n_x + n_u (saturating).
        needed: usize,
        /// Entries of `mean`.
        mean: usize,
        /// Entries of `std`.
        std: usize,
    },
    /// A standard deviation ≤ 0.
    #[error("model.std: entries must be > 0")]
    StdNotPositive,
    /// Ridge weights that are not (n + m + 1) × n.
    #[error("model.weights: ridge needs {rows_needed} × {n_x} (got {rows} × {cols})")]
    RidgeWeights {
        /// n + m + 1.
        rows_needed: usize,
        /// n.
        n_x: usize,
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
    },
    /// An RFF bandwidth that is not a positive number.
    #[error("model.sigma: must be > 0 (got {0})")]
    Sigma(f64),
    /// RFF phases whose count differs from the rows of omega.
    #[error("model.phase: needs one entry per row of omega")]
    Phase,
    /// RFF parts whose shapes disagree.
    #[error("model: omega, weights and n_x + n_u do not fit together")]
    RffShapes,
}

/// A dense matrix, row-major.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Matrix {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// `rows × cols` entries, row by row.
    pub data: Vec<f64>,
}

impl Matrix {
    fn from_mat(m: faer::MatRef<'_, f64>) -> Self {
        Matrix {
            rows: m.nrows(),
            cols: m.ncols(),
            data: (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
                .collect(),
        }
    }
    fn to_mat(&self, what: &'static str) -> Result<Mat<f64>, SavedModelError> {
        // Checked: a product that wraps could match a short `data`.
        if self.rows.checked_mul(self.cols) != Some(self.data.len()) {
            return Err(SavedModelError::Entries {
                what,
                len: self.data.len(),
                rows: self.rows,
                cols: self.cols,
            });
        }
        Ok(Mat::from_fn(self.rows, self.cols, |i, j| {
            self.data[i * self.cols + j]
        }))
    }
}

/// The fitted map, tagged by learner.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "learner", rename_all = "snake_case", deny_unknown_fields)]
pub enum SavedModel {
    /// [`RidgeModel`].
    Ridge {
        /// State dimension n.
        n_x: usize,
        /// Control dimension m.
        n_u: usize,
        /// Input means (n + m).
        mean: Vec<f64>,
        /// Input standard deviations (n + m).
        std: Vec<f64>,
        /// (n + m + 1) × n, intercept last.
        weights: Matrix,
    },
    /// [`RffModel`].
    Rff {
        /// State dimension n.
        n_x: usize,
        /// Control dimension m.
        n_u: usize,
        /// Input means (n + m).
        mean: Vec<f64>,
        /// Input standard deviations (n + m).
        std: Vec<f64>,
        /// Regress on [φ; z; 1] rather than [φ; 1].
        include_linear: bool,
        /// RBF length scale σ (standardised units).
        sigma: f64,
        /// Frequencies Ω, D × (n + m).
        omega: Matrix,
        /// Phases b (D).
        phase: Vec<f64>,
        /// D (+ n + m) + 1 rows, n columns, intercept last.
        weights: Matrix,
    },
}

/// A saved model with what made it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// `initial` or `dad`.
    pub method: String,
    /// DaD iteration of the model (0 = initial).
    pub dad_iteration: usize,
    /// Multi-step error on the validation trajectories.
    #[serde(with = "float_or_name")]
    pub validation_error: f64,
    /// State column names.
    pub state_columns: Vec<String>,
    /// Control column names.
    pub control_columns: Vec<String>,
    /// The data file, as given.
    pub data: String,
    /// The resolved `dad fit` config (TOML).
    pub config: String,
    /// The fitted map.
    pub model: SavedModel,
}

/// A float that may be non-finite: a JSON number, or `"inf"`, `"-inf"`, `"NaN"` (JSON has no
/// such numbers, and serde_json would write `null`, which it cannot read back as a float).
mod float_or_name {
    use serde::{de::Error as _, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            v if v.is_finite() => s.serialize_f64(v),
            v if v.is_nan() => s.serialize_str("NaN"),
            v if v > 0.0 => s.serialize_str("inf"),
            _ => s.serialize_str("-inf"),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Option::<serde_json::Value>::deserialize(d)? {
            None => Ok(f64::NAN),
            Some(serde_json::Value::Number(n)) => {
                n.as_f64().ok_or_else(|| D::Error::custom("not a float"))
            }
            Some(serde_json::Value::String(s)) => match s.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "NaN" => Ok(f64::NAN),
                _ => Err(D::Error::custom(format!(
                    "invalid value {s:?}, expected a number, \"inf\", \"-inf\" or \"NaN\""
                ))),
            },
            Some(_) => Err(D::Error::custom(
                "invalid type, expected a number, \"inf\", \"-inf\" or \"NaN\"",
            )),
        }
    }
}

impl SavedModel {
    /// The saved form of `model`, checked as a reader checks it ([`SavedModel::build`]), so
    /// that every file written reads back.
    ///
    /// # Errors
    /// [`ModelFileError::Unsupported`] for a model other than ridge or RFF,
    /// [`ModelFileError::Invalid`] for one that is not finite.
    pub fn of(model: &dyn Model) -> Result<SavedModel, ModelFileError> {
        let saved = Self::of_unchecked(model)?;
        saved.build().map_err(|e| ModelFileError::Invalid {
            path: String::new(),
            msg: e.to_string(),
        })?;
        Ok(saved)
    }

    fn of_unchecked(model: &dyn Model) -> Result<SavedModel, ModelFileError> {
        match model.fitted().ok_or(ModelFileError::Unsupported)? {
            Fitted::Ridge(m) => Ok(SavedModel::Ridge {
                n_x: m.n_x,
                n_u: m.n_u,
                mean: m.scaler.mean.clone(),
                std: m.scaler.std.clone(),
                weights: Matrix::from_mat(m.weights.as_ref()),
            }),
            Fitted::Rff(m) => {
                let f = m.features();
                Ok(SavedModel::Rff {
                    n_x: m.n_x,
                    n_u: m.n_u,
                    mean: m.scaler().mean.clone(),
                    std: m.scaler().std.clone(),
                    include_linear: m.include_linear(),
                    sigma: f.sigma(),
                    omega: Matrix::from_mat(f.omega()),
                    phase: f.phase().to_vec(),
                    weights: Matrix::from_mat(m.weights()),
                })
            }
        }
    }

    /// Registry name of the learner.
    pub fn learner(&self) -> &'static str {
        match self {
            SavedModel::Ridge { .. } => "ridge",
            SavedModel::Rff { .. } => "rff",
        }
    }

    /// The model, checked: shapes agree, every number finite, standard deviations > 0.
    ///
    /// # Errors
    /// A [`SavedModelError`] naming the inconsistent field.
    pub fn build(&self) -> Result<Box<dyn Model>, SavedModelError> {
        let finite = |what: &'static str, v: &[f64]| -> Result<(), SavedModelError> {
            match v.iter().position(|x| !x.is_finite()) {
                Some(index) => Err(SavedModelError::NotFinite { what, index }),
                None => Ok(()),
            }
        };
        let scaler = |n_x: usize, n_u: usize, mean: &[f64], std: &[f64]| {
            // Checked: with n_x + n_u = mean.len(), no later sum of the sizes can overflow.
            let fits = n_x
                .checked_add(n_u)
                .is_some_and(|d| n_x > 0 && mean.len() == d && std.len() == d);
            if !fits {
                return Err(SavedModelError::Standardizer {
                    needed: n_x.saturating_add(n_u),
                    mean: mean.len(),
                    std: std.len(),
                });
            }
            finite("model.mean", mean)?;
            finite("model.std", std)?;
            if std.iter().any(|s| *s <= 0.0) {
                return Err(SavedModelError::StdNotPositive);
            }
            Ok(Standardizer {
                mean: mean.to_vec(),
                std: std.to_vec(),
            })
        };
        match self {
            SavedModel::Ridge {
                n_x,
                n_u,
                mean,
                std,
                weights,
            } => {
                let s = scaler(*n_x, *n_u, mean, std)?;
                finite("model.weights.data", &weights.data)?;
                let w = weights.to_mat("model.weights")?;
                if w.nrows() != n_x + n_u + 1 || w.ncols() != *n_x {
                    return Err(SavedModelError::RidgeWeights {
                        rows_needed: n_x + n_u + 1,
                        n_x: *n_x,
                        rows: w.nrows(),
                        cols: w.ncols(),
                    });
                }
                Ok(Box::new(Learned::Ridge(RidgeModel::new(w, s, *n_x, *n_u))))
            }
            SavedModel::Rff {
                n_x,
                n_u,
                mean,
                std,
                include_linear,
                sigma,
                omega,
                phase,
                weights,
            } => {
                let s = scaler(*n_x, *n_u, mean, std)?;
                finite("model.omega.data", &omega.data)?;
                finite("model.phase", phase)?;
                finite("model.weights.data", &weights.data)?;
                if !(sigma.is_finite() && *sigma > 0.0) {
                    return Err(SavedModelError::Sigma(*sigma));
                }
                let features =
                    RandomFeatures::from_parts(omega.to_mat("model.omega")?, phase.clone(), *sigma)
                        .ok_or(SavedModelError::Phase)?;
                let w = weights.to_mat("model.weights")?;
                RffModel::from_parts(features, s, w, *include_linear, *n_x, *n_u)
                    .map(|m| Box::new(Learned::Rff(m)) as Box<dyn Model>)
                    .ok_or(SavedModelError::RffShapes)
            }
        }
    }
}

impl ModelFile {
    /// The file for `model` (see the module docs for the fields), as `dad fit` and the
    /// Python package save it.
    ///
    /// # Errors
    /// [`ModelFileError::Unsupported`] for a model type without a file format.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        method: &str,
        model: &dyn Model,
        dad_iteration: usize,
        validation_error: f64,
        state_columns: Vec<String>,
        control_columns: Vec<String>,
        data: &str,
        config: &str,
    ) -> Result<ModelFile, ModelFileError> {
        Ok(ModelFile {
            format: FORMAT.into(),
            version: VERSION,
            method: method.into(),
            dad_iteration,
            validation_error,
            state_columns,
            control_columns,
            data: data.into(),
            config: config.into(),
            model: SavedModel::of(model)?,
        })
    }

    /// The file as pretty JSON.
    pub fn to_json(&self) -> String {
        // Only strings, integers, floats (non-finite ones as strings) and arrays:
        // serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Parses `text` (labelled `label`) and checks format and version.
    ///
    /// # Errors
    /// [`ModelFileError::Parse`] or [`ModelFileError::Invalid`].
    pub fn parse(label: &str, text: &str) -> Result<ModelFile, ModelFileError> {
        // Check the header first, so a future version gets a clear message rather than a
        // schema error.
        #[derive(Deserialize)]
        struct Header {
            format: Option<String>,
            version: Option<u32>,
        }
        let parse_err = |e: serde_json::Error| ModelFileError::Parse {
            path: label.to_string(),
            line: e.line(),
            col: e.column(),
            msg: e.to_string().split(" at line ").next().unwrap_or("").into(),
        };
        let invalid = |msg: String| ModelFileError::Invalid {
            path: label.to_string(),
            msg,
        };
        let h: Header = serde_json::from_str(text).map_err(parse_err)?;
        if h.format.as_deref() != Some(FORMAT) {
            return Err(invalid(format!(
                "not a dad model file (format = {:?}, expected {FORMAT:?})",
                h.format.unwrap_or_default()
            )));
        }
        if h.version != Some(VERSION) {
            let got = h.version.map_or("missing".to_string(), |v| v.to_string());
            return Err(invalid(format!(
                "model file version {got}; this dad reads version {VERSION}"
            )));
        }
        let f: ModelFile = serde_json::from_str(text).map_err(parse_err)?;
        f.model.build().map_err(|e| invalid(e.to_string()))?;
        Ok(f)
    }

    /// Reads and checks `path`.
    ///
    /// # Errors
    /// As [`ModelFile::parse`], and [`ModelFileError::Io`].
    pub fn read(path: &Path) -> Result<ModelFile, ModelFileError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ModelFileError::Io {
            path: label.clone(),
            msg: e.to_string(),
        })?;
        Self::parse(&label, &text)
    }

    /// The model (checked when the file was read).
    ///
    /// # Errors
    /// [`ModelFileError::Invalid`] for inconsistent content (only for a hand-built value).
    pub fn build(&self) -> Result<Box<dyn Model>, ModelFileError> {
        self.model.build().map_err(|e| ModelFileError::Invalid {
            path: String::new(),
            msg: e.to_string(),
        })
    }
}

#[cfg(test)]
mod tests;

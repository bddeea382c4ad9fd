//! `fit.projection`: the registered system whose state projection `dad fit` applies to every
//! predicted state (the helicopter's quaternion renormalisation), checked against the data.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::check::Invalid;
use crate::system::System;

/// `[fit]`.
///
#[doc = include_str!("../keys/fit.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct FitSection {
    /// Seed of every random draw of the fit.
    pub seed: u64,
    /// The system whose `project` maps predictions back onto the state manifold.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projection: Option<String>,
}

crate::kind::keys!(FitSection, "../keys/fit.md");

/// Why a state projection does not apply (to the data, or to a saved model).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProjectionError {
    /// The projection's system observes states of another size than the data's.
    #[error(
        "fit.projection = {system:?} projects states of {expects} entries, but the data has {got}"
    )]
    Size {
        /// The system named by `fit.projection`.
        system: &'static str,
        /// Its observed state size.
        expects: usize,
        /// The data's (or model's) state size n.
        got: usize,
    },
    /// A saved model's embedded config is not a `dad fit` config.
    #[error("its config does not parse (line {line} of `config`): {msg}")]
    Config {
        /// 1-based line within the embedded config (0 when unknown).
        line: usize,
        /// The parser's first line.
        msg: String,
    },
    /// `fit.projection` names no registered system (the field is `fit.projection`).
    #[error("{0}")]
    Unknown(Invalid),
}

/// The state projection of `fit.projection`: the named system's, or the identity.
#[derive(Clone, Default)]
pub struct StateProjection {
    system: Option<Arc<dyn System>>,
}

impl StateProjection {
    /// The projection `section` names.
    ///
    /// # Errors
    /// `(key, reason)` when the name is not a registered system.
    pub fn of(section: &FitSection) -> Result<Self, Invalid> {
        let Some(name) = &section.projection else {
            return Ok(Self::default());
        };
        match crate::commands::simulate::build_system(name, &[]) {
            Ok(system) => Ok(Self {
                system: Some(system),
            }),
            Err(_) => {
                let systems: Vec<&str> = crate::registry::entries()
                    .iter()
                    .filter(|e| e.kind == "system")
                    .map(|e| e.name)
                    .collect();
                Err(Invalid::new(
                    "projection".into(),
                    format!(
                        "unknown system {name:?}; expected one of {}",
                        systems.join(", ")
                    ),
                ))
            }
        }
    }

    /// Checks that the projection applies to states of `n` entries.
    ///
    /// # Errors
    /// [`ProjectionError::Size`], naming the system and both sizes.
    pub fn check(&self, n: usize) -> Result<(), ProjectionError> {
        match &self.system {
            Some(s) if s.observed_dim() != n => Err(ProjectionError::Size {
                system: s.name(),
                expects: s.observed_dim(),
                got: n,
            }),
            _ => Ok(()),
        }
    }

    /// Whether [`StateProjection::apply`] changes states (false for the identity, which
    /// roll-outs then skip: [`crate::dad::Projection`]'s `None`).
    pub fn projects(&self) -> bool {
        self.system.is_some()
    }

    /// Projects one predicted state (n entries) in place.
    pub fn apply(&self, x: &mut [f64]) {
        if let Some(s) = &self.system {
            s.project(x);
        }
    }
}

//! Exploration policies π_explore of DAgger system identification (§2.2): random controls,
//! the expert (the controller on the true dynamics), a noisy expert, ε-random perturbation
//! of the current command (the paper's Baxter setup), or none (Fig. 6b: the roll-outs come
//! from the current policy instead).

use std::sync::Arc;

use faer::{Col, ColRef};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::Policy;
use crate::check::Invalid;
use crate::kind::registry;
use crate::rng::TrialRng;
use crate::system::System;

/// Random command noise: per-control std, or (unset) half of each control's box half-width,
/// or 0.05 for unbounded controls (the helicopter's value, docs/systems.md §7).
///
#[doc = include_str!("../keys/exploration.random.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RandomExplore {
    /// Per-control std.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub std: Option<Vec<f64>>,
}

crate::kind::keys!(RandomExplore, "../keys/exploration.random.md");

/// The expert (no parameters).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct ExpertExplore {}

crate::kind::keys!(ExpertExplore, "../keys/exploration.expert.md");

/// The expert plus Gaussian command noise.
///
#[doc = include_str!("../keys/exploration.expert_noisy.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ExpertNoisyExplore {
    /// Per-control std.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub std: Option<Vec<f64>>,
}

crate::kind::keys!(ExpertNoisyExplore, "../keys/exploration.expert_noisy.md");

/// ε-random: with probability ε per step, add a Gaussian perturbation to the command of the
/// current policy (the paper's Baxter exploration).
///
#[doc = include_str!("../keys/exploration.eps_random.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EpsRandomExplore {
    /// Probability of a perturbation.
    pub epsilon: f64,
    /// Per-control std.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub std: Option<Vec<f64>>,
}

crate::kind::keys!(EpsRandomExplore, "../keys/exploration.eps_random.md");

impl Default for EpsRandomExplore {
    fn default() -> Self {
        Self {
            epsilon: 0.2,
            std: None,
        }
    }
}

/// No exploration roll-outs (no parameters).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct NoExplore {}

crate::kind::keys!(NoExplore, "../keys/exploration.none.md");

registry! {
    /// `[exploration.<name>]`.
    ExplorationConfig: "exploration" {
        /// Gaussian commands around the zero/trim command.
        Random(RandomExplore) = "random", "Gaussian commands around the zero/trim command";
        /// The expert policy.
        Expert(ExpertExplore) = "expert", "the controller on the true dynamics";
        /// The expert plus Gaussian command noise.
        ExpertNoisy(ExpertNoisyExplore) = "expert_noisy", "the expert plus Gaussian command noise";
        /// The current policy with ε-random perturbations.
        EpsRandom(EpsRandomExplore) = "eps_random", "current policy, perturbed with probability epsilon";
        /// No exploration roll-outs.
        None(NoExplore) = "none", "no exploration roll-outs (Fig. 6b)";
    }
}

impl Default for ExplorationConfig {
    fn default() -> Self {
        ExplorationConfig::Random(RandomExplore::default())
    }
}

impl ExplorationConfig {
    /// True when the policy perturbs the current learned policy (ε-random), so it is built
    /// anew for each DAgger iteration and its roll-outs count as the learned policy's.
    pub fn follows_current(&self) -> bool {
        matches!(self, ExplorationConfig::EpsRandom(_))
    }
    /// True when the expert is needed to build this policy.
    pub fn needs_expert(&self) -> bool {
        matches!(
            self,
            ExplorationConfig::Expert(_) | ExplorationConfig::ExpertNoisy(_)
        )
    }
    /// The configured std, if any.
    pub fn std(&self) -> Option<&Vec<f64>> {
        match self {
            ExplorationConfig::Random(r) => r.std.as_ref(),
            ExplorationConfig::ExpertNoisy(r) => r.std.as_ref(),
            ExplorationConfig::EpsRandom(r) => r.std.as_ref(),
            _ => None,
        }
    }
    /// Checks ranges against the control dimension m.
    ///
    /// # Errors
    /// `(key, reason)` relative to `exploration.<name>`.
    pub fn validate(&self, m: usize) -> Result<(), Invalid> {
        if let Some(std) = self.std() {
            crate::check::non_negative_vec("std", std, m)?;
        }
        if let ExplorationConfig::EpsRandom(e) = self {
            crate::check::in_range("epsilon", e.epsilon, 0.0, 1.0)?;
        }
        Ok(())
    }
    /// Builds the policy. `expert` must be given when [`Self::needs_expert`]; `current` is
    /// the policy being explored around (ε-random). Returns `None` for `none`, or when the
    /// needed policy is missing.
    pub fn build(
        &self,
        system: Arc<dyn System>,
        expert: Option<Arc<dyn Policy>>,
        current: Option<Arc<dyn Policy>>,
    ) -> Option<Arc<dyn Policy>> {
        let std = default_std(system.as_ref(), self.std());
        Some(match self {
            ExplorationConfig::Random(_) => Arc::new(Perturbed {
                base: None,
                system,
                std,
                epsilon: 1.0,
            }),
            ExplorationConfig::Expert(_) => expert?,
            ExplorationConfig::ExpertNoisy(_) => Arc::new(Perturbed {
                base: Some(expert?),
                system,
                std,
                epsilon: 1.0,
            }),
            ExplorationConfig::EpsRandom(e) => Arc::new(Perturbed {
                base: current,
                system,
                std,
                epsilon: e.epsilon,
            }),
            ExplorationConfig::None(_) => return None,
        })
    }
}

/// The random policy with the default std: what the initial "random roll-outs" use.
pub fn random_policy(system: Arc<dyn System>, std: Option<&Vec<f64>>) -> Arc<dyn Policy> {
    let std = default_std(system.as_ref(), std);
    Arc::new(Perturbed {
        base: None,
        system,
        std,
        epsilon: 1.0,
    })
}

fn default_std(system: &dyn System, std: Option<&Vec<f64>>) -> Vec<f64> {
    match (std, system.control_bounds()) {
        (Some(s), _) => s.clone(),
        (None, Some((lo, hi))) => (0..lo.nrows()).map(|i| 0.25 * (hi[i] - lo[i])).collect(),
        (None, None) => vec![0.05; system.control_dim()],
    }
}

/// u = base(x) (or the zero/trim command) plus, with probability ε, Gaussian noise; clipped.
struct Perturbed {
    base: Option<Arc<dyn Policy>>,
    system: Arc<dyn System>,
    std: Vec<f64>,
    epsilon: f64,
}

impl Policy for Perturbed {
    fn act(&self, t: usize, x: ColRef<'_, f64>, rng: &mut TrialRng) -> Col<f64> {
        let mut u = match &self.base {
            Some(p) => p.act(t, x, rng),
            None => self.system.explore_base(x),
        };
        // Draw both numbers every step so the stream position does not depend on ε.
        let coin: f64 = rng.random();
        for (i, s) in self.std.iter().enumerate() {
            let z: f64 = StandardNormal.sample(rng);
            if coin < self.epsilon {
                u[i] += s * z;
            }
        }
        super::clip_to_bounds(self.system.as_ref(), &mut u);
        u
    }
}

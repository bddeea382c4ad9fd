//! The true plants (simulators), each behind the [`System`] trait (`plant.rs`, with the
//! contract between simulator state and observation), and the systems' registry block:
//! one line per system, which also declares its module, so a new system is one file and
//! one line here (ARCHITECTURE.md, "Checklists"). `defaults.rs` holds what each system
//! supplies the config (its default task and reference); `dual.rs` the dual numbers of the
//! cartpole's exact Jacobians.

pub mod defaults;
pub mod dual;
pub mod plant;

pub use plant::{StateErrorFn, System};

use crate::kind::registry;
use defaults::Registered;

registry! {
    /// `[system.<name>]`. Each line also declares the system's module (`cartpole` is
    /// `src/system/cartpole/`, `toy` is `src/system/toy.rs`): a new system is one file and
    /// one line here.
    SystemConfig: "system" => System, Registered, declaring modules {
        /// Cartpole swing-up (Fig. 2).
        Cartpole(cartpole::Cartpole) = "cartpole", "cartpole swing-up, RK4 (Fig. 2)";
        /// Helicopter hover, 21-D (Fig. 3, 6).
        Helicopter(helicopter::Helicopter) = "helicopter", "helicopter hover, 21-D error-state (Fig. 3, 6)";
        /// Videre Erratic differential-drive base, pose observed (Fig. 4).
        Erratic(erratic::Erratic) = "erratic", "Videre Erratic base: velocity lag, limits, wheel slip; pose (x, y, θ) observed (Fig. 4)";
        /// Baxter left arm, 7 joints under torque control (Fig. 5).
        Baxter(arm::Arm) = "baxter", "Baxter left arm, 7 joints, torque control against gravity, actuator noise (Fig. 5)";
        /// A toy linear system (tests only: the one-file, one-line check of the registry).
        #[cfg(test)]
        Toy(toy::Toy) = "toy", "a toy linear system (tests only)";
    }
}

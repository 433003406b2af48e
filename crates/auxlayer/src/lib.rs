//! # auxlayer
//!
//! Resilient leader-follower consensus of multi-agent systems under false-data-injection
//! attacks, with an auxiliary layer of virtual agents and event-triggered communication
//! between the layers (Purohit and Jain, "On Event-Triggered Resilient Consensus Using
//! Auxiliary Layer").
//!
//! The pieces, each small and separate:
//! - the model: [`graph`], [`design`], [`attack`], [`dynamics`], assembled in [`model`];
//! - the trigger policies: [`trigger`] (pure functions of state and parameters);
//! - the integrators: [`integrate`] (Dormand-Prince 5(4) with dense output and exact
//!   root isolation) and the forward Euler of the paper, driven by [`sim`];
//! - the scenario format and its one-time validation: [`scenario`];
//! - the theory beside the observation: [`theory`] and [`metrics`].
#![warn(missing_docs)]
// `!(v > 0.0)` is how the validation rejects NaN along with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod attack;
pub mod design;
pub mod dynamics;
pub mod error;
pub mod graph;
pub mod integrate;
pub mod linalg;
pub mod metrics;
pub mod model;
pub mod output;
pub use auxlayer_core::rng;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod theory;
pub mod trigger;

pub use error::{Error, Result};
pub use scenario::{Scenario, ScenarioFile};
pub use sim::{simulate, simulate_with, Run};

/// `Err` with a message when this processor lacks an instruction set the library was
/// compiled for. On x86-64 the workspace builds for AVX2 (`.cargo/config.toml`); such a
/// build on a processor without it would stop at its first AVX2 instruction, so the
/// binaries and the Python module ask first and say what to do instead.
pub fn processor_supported() -> std::result::Result<(), String> {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        // `is_x86_feature_detected!` answers `true` without asking when the feature is
        // enabled at compile time: ask the processor (cpuid leaf 7, EBX bit 5; leaf 1,
        // ECX bits 27 and 28 for AVX with the operating system's register saving).
        #[allow(unused_unsafe)]
        // SAFETY: `cpuid` exists on every x86-64 processor; leaf 7 is read only when
        // leaf 0 says it exists.
        let avx2 = unsafe {
            use std::arch::x86_64::{__cpuid, __cpuid_count};
            let max_leaf = __cpuid(0).eax;
            let leaf1 = __cpuid(1).ecx;
            let os_avx = leaf1 & (1 << 27) != 0 && leaf1 & (1 << 28) != 0;
            os_avx && max_leaf >= 7 && __cpuid_count(7, 0).ebx & (1 << 5) != 0
        };
        if !avx2 {
            return Err(
                "this build of auxlayer uses AVX2 instructions, which this processor \
                        lacks: rebuild it without them, `RUSTFLAGS=\"\" cargo build --release` \
                        (README, \"Building\")"
                    .to_string(),
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn this_processor_runs_this_build() {
        // The machines that build and test the workspace run what they build: an `Err`
        // here is a wrong reading of the processor's feature bits.
        assert_eq!(super::processor_supported(), Ok(()));
    }
}

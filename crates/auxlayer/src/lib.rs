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
pub mod compare;
pub mod design;
pub mod dynamics;
pub mod error;
pub mod graph;
pub mod integrate;
pub mod linalg;
pub mod metrics;
pub mod model;
pub mod output;
pub mod protocol;
pub use auxlayer_core::number;
pub use auxlayer_core::rng;
pub mod robot;
pub mod robustness;
pub mod scenario;
pub mod sim;
pub mod single;
pub mod theory;
pub mod trigger;

pub use error::{Error, Result};
pub use scenario::{Scenario, ScenarioFile};
pub use sim::{simulate, simulate_with, Run};

/// [`Error::Processor`] when this processor lacks an instruction set the library was
/// compiled for. On x86-64 Linux the workspace builds for AVX2 (`.cargo/config.toml`),
/// and the CLI and the Python module ask this first. It catches processors with AVX but
/// without AVX2 (and systems that do not save the AVX registers); on a processor without
/// any AVX, code compiled this way may stop at an illegal instruction before it gets
/// here (this function is compiled for AVX2 too).
pub fn processor_supported() -> Result<()> {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        if !avx2_usable() {
            return Err(Error::Processor {
                instructions: "AVX2".into(),
            });
        }
    }
    Ok(())
}

/// Whether the processor has AVX2 and the operating system saves the AVX registers.
/// `is_x86_feature_detected!` answers `true` without asking when the feature is enabled
/// at compile time, so this asks the processor: cpuid leaf 7 EBX bit 5 (AVX2), leaf 1 ECX
/// bits 27 (OSXSAVE) and 28 (AVX), and XCR0 bits 1 and 2 (SSE and AVX state saved).
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
fn avx2_usable() -> bool {
    use std::arch::x86_64::{__cpuid, __cpuid_count};
    #[allow(unused_unsafe)]
    // SAFETY: `cpuid` exists on every x86-64 processor; leaf 7 is read only when leaf 0
    // says it exists.
    let (max_leaf, leaf1) = unsafe { (__cpuid(0).eax, __cpuid(1).ecx) };
    if leaf1 & (1 << 27) == 0 || leaf1 & (1 << 28) == 0 || max_leaf < 7 {
        return false;
    }
    let (lo, _hi): (u32, u32);
    // SAFETY: `xgetbv` with ECX = 0 reads XCR0; it exists when OSXSAVE is set (checked
    // above). It touches no memory.
    unsafe {
        std::arch::asm!("xgetbv", in("ecx") 0u32, out("eax") lo, out("edx") _hi,
            options(nomem, nostack, preserves_flags));
    }
    if lo & 0b110 != 0b110 {
        return false;
    }
    #[allow(unused_unsafe)]
    // SAFETY: as above (leaf 7 exists).
    let leaf7 = unsafe { __cpuid_count(7, 0).ebx };
    leaf7 & (1 << 5) != 0
}

#[cfg(test)]
mod tests {
    #[test]
    fn this_processor_runs_this_build() {
        // The machines that build and test the workspace run what they build: an `Err`
        // here is a wrong reading of the processor's feature bits.
        super::processor_supported().unwrap();
    }
}

//! Scenario files: the raw TOML data ([`ScenarioFile`]) and its validation, once, into a
//! [`Scenario`] that nothing downstream re-validates.
//!
//! Unknown keys are errors. Any key can be overridden before validation with
//! `section.key=value` (the value is TOML: `2.5`, `"euler"`, `[1, 2]`).
//!
//! The pieces, each depending only on those listed before it: the checks every section
//! uses (`checks`); the defaults that belong to no type of their own (`defaults`); the deserializer of the sections selected by `kind` (`tagged`); the
//! sections as written (`trigger`, `layers`, then `file` with [`ScenarioFile`]); every key
//! with a default, with it (`keys`, which `docs/SCENARIO.md` is checked against); the text
//! parser and its overrides (`parse`); the validated settings (`settings`), the trigger's
//! event rule (`rule`) and the [`Scenario`] built from them all (`build`).

mod build;
mod checks;
pub mod defaults;
mod file;
pub mod keys;
mod layers;
mod link_attacks;
mod parse;
mod rule;
mod settings;
mod tagged;
mod trigger;

pub use build::Scenario;
pub use file::{
    AttackFile, BoundedRandomAttack, ByzantineAttack, ByzantineEntry, ConstantAttack, DosAttack,
    DynamicsFile, HardwareFile, LinkEnds, LinkFile, LinksAttack, OffsetAttack, OutputFile,
    RampAttack, Receivers, ReplayAttack, ScenarioFile, SinusoidAttack, SolverFile,
};
pub use layers::{AuxiliaryFile, InitialRule, PhysicalFile};
pub use link_attacks::MAX_REPLAY_SENDERS;
pub use parse::{apply_override, misspelling_of, parse_file, set_note, set_note_in};
pub use settings::{
    AgentEvents, Hardware, Method, Recording, SolverConfig, AGENT_EVENTS_EXACT_MAX,
};
pub use trigger::{
    AttackTerm, DistributedTrigger, DynamicTrigger, PeriodicTrigger, Split, StaticTrigger,
    TriggerFile, TriggerParams,
};

//! Developer automation for the mercury workspace.
//!
//! This crate backs the `cargo xtask` alias (see `.cargo/config.toml`). It is
//! split into a library (this file and its modules) and a thin command-line
//! front end in `main.rs`, so that every helper is unit-testable and reusable
//! from [`cases`].
//!
//! * [`fpdiff`] — MercuryDPM-style tolerant comparison of text output against
//!   gold files, plus exact byte comparison for determinism checks.
//! * [`report`] — the [`report::Check`] result type and the summary
//!   [`report::Report`] printed at the end of `cargo xtask fulltest`.
//! * [`cargo_test`] — running `cargo test` / `cargo fmt` / `cargo clippy` with
//!   streamed output and turning the results into checks.
//! * [`util`] — workspace paths, running driver binaries, streaming commands.
//! * [`cases`] — the physics/regression cases run by `fulltest` and `bless`.
//! * [`contact_cases`] — the contact-law verification (Chung & Ooi tests 1-8, one check per
//!   law) through the engine, with closed forms from [`physics`].
//! * [`fault_cases`] — fault injection: the kill test, signals, a full disk, escaping
//!   particles.
//! * [`output_cases`] — runs with every file switched off write nothing, default runs the
//!   documented files.
//! * [`scene_cases`] — every `examples/*.toml` scene file against its driver (`mercury run`).
//! * [`lammps`] — running LAMMPS (`lmp`) on the inputs in `xtask/lammps/`; [`peers`] —
//!   `cargo xtask peers chung-ooi`, Chung & Ooi's tests 5, 6, 8 through LAMMPS beside mercury.
//! * [`restart_grammar`] — an independent checker of restart files against MercuryDPM 1.0's
//!   reader rules; [`restart_cases`] runs it on mercury's restarts.

pub mod bench;
pub mod cargo_test;
pub mod cases;
pub mod cg_cases;
pub mod chart;
pub mod contact_cases;
pub mod fault_cases;
pub mod flow_cases;
pub mod fpdiff;
pub mod lammps;
pub mod mesh_cases;
pub mod output_cases;
pub mod peers;
pub mod physics;
pub mod report;
pub mod restart_cases;
pub mod restart_grammar;
pub mod scene_cases;
pub mod stability;
pub mod stability_cases;
pub mod util;

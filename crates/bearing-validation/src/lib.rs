//! The paper's experiments, their claims, figures and report, and golden-spectrum comparison.
//!
//! # Guide
//!
//! This crate reproduces C. Chen, Z. Deng, H. Wang, T. He, "Simulation of Friction Fault of
//! Lightly Loaded Flywheel Bearing Cage and Its Fault Characteristics", *Sensors* 2022, 22, 8346,
//! figure group by figure group, with the model and protocol of the repository's `docs/model.md`
//! (cited below as "model.md §N").
//!
//! * An [`Experiment`] (one module per figure group in [`experiments`]) has an id, a title, what
//!   the paper shows, and `run(&Config) -> ExperimentOutput` with figures ([`plot::Figure`]),
//!   tables ([`table::Table`]), checked claims ([`claims::Claim`]) and golden data
//!   ([`golden::GoldenData`]). [`experiments::registry`] lists them in report order.
//! * A [`Config`] is `Full` (4 s records after a 0.2 s transient, model.md §6) or `Quick`
//!   (0.5 s records, for tests and goldens). An experiment asks for a [`simulation::Simulation`]: a
//!   `bearing_dynamics::Scenario` (built by [`experiments::scenarios`] from the paper's Table 1)
//!   and the outputs to keep. Simulations go through a shared cache ([`sim_cache::SimCache`]), keyed by
//!   the scenario's canonical RON text, so a scenario used by several experiments is simulated
//!   once.
//! * [`runner::run`] runs experiments in parallel (rayon) and collects them in registry order, so
//!   the output is the same for any number of threads; [`report::write_outputs`] writes SVG + CSV
//!   per figure, the tables, `report.md` and a self-contained `report.html`, all atomically
//!   ([`io::write_atomic`]).
//! * [`runner::check`] compares a run with `fixtures/golden/<id>.ron` and returns a readable diff;
//!   [`runner::bless`] rewrites the goldens. `cargo xtask reproduce [--check]` and
//!   `cargo xtask bless` drive all of this.
//! * Experiments (ids): `table2` (Table 2 + CWRU multipliers), `fig06_07` (healthy),
//!   `fig08_09` (light load), `fig10_11` (heavy load), `fig12_15` (ξ sweep), `fig16_21` (contact
//!   forces), `fig22_26` (load region), `fig27_32` (waveforms at three f_ce), `fig33_34` (R_L, R_U
//!   vs f_ce), `readings` (θ₀ sweep, δ sign, unit of φ, channel), `recordings` (measured data),
//!   `sim_to_real` (our addition: simulated twins of the measured CWRU records, line families
//!   compared).
//! * Parameter sweeps (grids over a scenario, each case simulated and measured, as one table)
//!   moved to the `bearing-sweep` crate; [`sweep`] re-exports it for one release.
//! * The analysis ([`analysis`]) reads sideband amplitudes by a least-squares fit of the whole
//!   line lattice m f_b + n f_c (primary) and by a ±2 Hz peak search (contrast), each with its
//!   resolution flag; claims that need unresolved lines are reported as not evaluated.
//! * A claim is a predicate over measured numbers: [`claims::Verdict::Holds`] or
//!   [`claims::Verdict::DoesNotHold`] with the numbers. Trend claims use Spearman's ρ
//!   ([`claims::spearman`]) and monotonicity counts. A claim that does not hold is a result.
//!
//! # Example
//!
//! ```
//! use bearing_validation::{experiments::select, claims::Verdict, Config, Profile};
//!
//! let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
//! let cfg = Config::new(Profile::Quick, &root);
//! let table2 = &select(&["table2".to_string()])?[0];
//! let out = table2.run(&cfg)?;
//! // Table 2 of the paper: f_b = 2.375 f_n, f_c = 0.601 f_n, f_VC = 5.409 f_n.
//! assert_eq!(out.claims[0].verdict, Verdict::Holds);
//! assert!(out.tables[0].to_markdown().contains("2.375"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod claims;
pub mod error;
pub mod experiment;
pub mod experiments;
pub mod golden;
/// Manifests of record sets and the diagnosis benchmark moved to the `bearing-datasets`
/// crate; these paths are kept for one release.
pub use bearing_datasets::{benchmark, manifest as recordings};

/// The plotting layer moved to the `bearing-plot` crate; this path is kept for one release (use
/// `bearing_plot` directly).
pub use bearing_plot as plot;

/// File output moved to the `bearing-io` crate; this path is kept for one release (use
/// `bearing_io` directly).
pub mod io {
    #[doc(no_inline)]
    pub use bearing_io::*;
    /// Moved to `bearing_io::write` (deprecated path).
    pub mod signal {
        #[doc(no_inline)]
        pub use bearing_io::write::*;
    }
}
pub mod report;
pub mod runner;
pub mod sim_cache;
pub mod simulation;
/// The parameter-sweep library moved to the `bearing-sweep` crate; this path is kept for one
/// release (use `bearing_sweep` directly).
pub use bearing_sweep as sweep;
pub mod table;

pub use error::ValidationError;
pub use experiment::{Config, Experiment, ExperimentOutput, Profile};

/// The examples of the crate's README.md, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The former name of [`sim_cache`] (kept for one release; use `sim_cache`).
pub use sim_cache as sim;
/// The former name of [`simulation`] (kept for one release; use `simulation`).
pub use simulation as simulate;

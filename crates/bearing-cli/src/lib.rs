//! The clap definition of the `bearing` command line, as a library.
//!
//! # Guide
//!
//! The `bearing` binary (`src/main.rs`) parses its arguments with [`command`] and dispatches to
//! its subcommands; everything else of the command line lives in the binary. The library exists
//! so that tools can reuse the definition: `cargo xtask dist` generates the shell completions
//! (bash, zsh, fish) and the man page from [`command`], so they never drift from `--help`.
//!
//! * [`cli`] — the derive definitions ([`cli::Cli`] and one `Args` struct per subcommand).
//! * [`command`] — the [`clap::Command`] with the long version: `bearing --version` prints the
//!   version of this crate and of every library crate it is built on ([`crate_versions`]).
//!
//! # Example
//!
//! ```
//! let cmd = bearing_cli::command();
//! assert_eq!(cmd.get_name(), "bearing");
//! let subcommands: Vec<&str> = cmd.get_subcommands().map(|s| s.get_name()).collect();
//! assert_eq!(subcommands, ["simulate", "analyze", "freqs", "sweep"]);
//! // `bearing --version` lists the library crates with their versions.
//! let long = cmd.get_long_version().unwrap_or_default();
//! assert!(long.contains("bearing-dynamics") && long.contains("bearing-signal"));
//! ```
#![warn(missing_docs)]

pub mod cli;

use clap::CommandFactory;

/// Version of this crate (`bearing-cli`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Name and version of `bearing-cli` and of every library crate it is built on, lowest first.
pub fn crate_versions() -> Vec<(&'static str, &'static str)> {
    let mut v = bearing_dynamics::crate_versions().to_vec();
    v.push(("bearing-signal", bearing_signal::VERSION));
    v.push(("bearing-cli", VERSION));
    v
}

/// The text after `bearing ` in `bearing --version`: the version, then one line per crate.
pub fn long_version() -> String {
    let mut s = String::from(VERSION);
    for (name, version) in crate_versions() {
        s.push_str(&format!("\n  {name:<20} {version}"));
    }
    s
}

/// The full `bearing` command (arguments, subcommands, help, long version).
pub fn command() -> clap::Command {
    // clap wants a 'static string; the command is built once or twice per process.
    let long: &'static str = Box::leak(long_version().into_boxed_str());
    cli::Cli::command().long_version(long)
}

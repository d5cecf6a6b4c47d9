//! The `daf` command-line tool: argument parsing, files, progress and exit codes. Thin: every
//! computation lives in the library crates.

mod exit;
#[cfg(test)]
mod fuzz_replay;
mod input;
mod interrupt;
mod lock;
mod output;
mod progress;

mod cmd_codes;
mod cmd_config;
mod cmd_evt;
mod cmd_fit;
mod cmd_merge;
mod cmd_pass;
mod cmd_roughness;
mod cmd_run;
mod cmd_screen;
mod cmd_traffic;
mod cmd_wim;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// Extreme dynamic amplification factors of highway bridges.
#[derive(Parser, Debug)]
#[command(name = "daf", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a whole study: traffic × roughness samples, DAFs, extreme-value fits, report.
    Run(cmd_run::Args),
    /// Merge the output folders of `daf run --shard K/N` into one study.
    Merge(cmd_merge::Args),
    /// Print or check scenarios.
    #[command(subcommand)]
    Config(cmd_config::Command),
    /// One deterministic crossing of vehicles over the bridge.
    Pass(cmd_pass::Args),
    /// Generate an ISO 8608 road profile.
    Roughness(cmd_roughness::Args),
    /// Random traffic from the cellular automaton; weigh-in-motion records.
    #[command(subcommand)]
    Traffic(cmd_traffic::Command),
    /// Peaks-over-threshold fit (GPD by MLE and Bayesian MCMC) of a column of data.
    Fit(Box<cmd_fit::Args>),
    /// Extreme-value distributions from given parameters.
    #[command(subcommand)]
    Evt(cmd_evt::Command),
    /// Design-code dynamic amplification factors.
    Codes(cmd_codes::Args),
}

fn main() {
    // Output piped into `head` and closed early ends `daf` quietly, as any Unix filter does,
    // instead of a panic in `println!` (Rust ignores SIGPIPE by default).
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match parse() {
        Ok(cli) => cli,
        // --help and --version print and exit 0; a usage error is one line, exit 2.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            eprintln!("daf: {}", exit::clap_one_line(&e));
            std::process::exit(2);
        }
    };
    let result = match cli.command {
        Command::Run(a) => cmd_run::run(a),
        Command::Merge(a) => cmd_merge::run(a),
        Command::Config(c) => cmd_config::run(c),
        Command::Pass(a) => cmd_pass::run(a),
        Command::Roughness(a) => cmd_roughness::run(a),
        Command::Traffic(c) => cmd_traffic::run(c),
        Command::Fit(a) => cmd_fit::run(*a),
        Command::Evt(c) => cmd_evt::run(c),
        Command::Codes(a) => cmd_codes::run(a),
    };
    if let Err(err) = result {
        eprintln!("daf: {}", exit::one_line(&err));
        std::process::exit(exit::code(&err));
    }
}

/// Parse the arguments, with negative numbers taken as values everywhere (`--span -30` reaches
/// the check that says it must be positive, instead of reading as an unknown flag `-3`).
fn parse() -> Result<Cli, clap::Error> {
    fn negatives(cmd: clap::Command) -> clap::Command {
        let names: Vec<String> = cmd.get_subcommands().map(|s| s.get_name().to_string()).collect();
        names.iter().fold(cmd.allow_negative_numbers(true), |c, n| c.mut_subcommand(n, negatives))
    }
    let matches = negatives(Cli::command()).try_get_matches()?;
    Cli::from_arg_matches(&matches)
}

//! `daf config`: print the default scenario, or check a scenario file.

use std::path::PathBuf;

use anyhow::Result;
use daf_study::Scenario;

use crate::exit::bad_input;

/// Subcommands of `daf config`.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Print the default scenario (the paper's case), every key commented.
    Default,
    /// Parse and validate a scenario; print its resolved form (every key) and hash.
    Check {
        /// The scenario file.
        file: PathBuf,
    },
    /// Print a `daf pass` scenario re-running one event of a screened study (its day screened
    /// again from the scenario's seed): `daf config event --day D --event E screened.toml`.
    Event {
        /// The screened study's scenario file.
        file: PathBuf,
        /// Day (as in `events.csv`).
        #[arg(long)]
        day: usize,
        /// Re-run event of that day (the `event` column of `events.csv`).
        #[arg(long)]
        event: usize,
    },
}

/// Run `daf config`.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Default => {
            print!("{}", daf_study::scenario::DEFAULT_TOML);
            Ok(())
        }
        Command::Check { file } => {
            let sc = load_scenario(Some(&file))?;
            // The study's context is what `Scenario::validate` builds to check the physics:
            // built once here, it also gives the WIM record's line (the deck is built once).
            let ctx = daf_study::physics::StudyContext::new(sc.clone())
                .map_err(|e| anyhow::Error::new(e).context(file.display().to_string()))?;
            print!("{}", sc.to_toml());
            eprintln!("daf: {}: valid; scenario hash {}", file.display(), sc.hash());
            if let Some(w) = &ctx.wim {
                eprintln!("daf: {}", crate::cmd_wim::source_line(&sc, w));
            }
            Ok(())
        }
        Command::Event { file, day, event } => {
            let sc = load_scenario(Some(&file))?;
            // The context resolves `screening.days` against a record's calendar.
            let ctx = daf_study::physics::StudyContext::new(sc)
                .map_err(|e| anyhow::Error::new(e).context(file.display().to_string()))?;
            let days = ctx.scenario.screening.days;
            if day >= days {
                return Err(bad_input(format!(
                    "--day {day}: the study screens days 0 to {} (screening.days)",
                    days.saturating_sub(1)
                )));
            }
            let setup = daf_study::screen::ScreenSetup::new(&ctx)?;
            let text = daf_study::screen::event_pass_toml(&ctx, &setup, day, event).map_err(
                |e| match e {
                    daf_study::StudyError::Scenario { key, reason } if key == "event" => {
                        bad_input(format!("--event {event}: {reason}"))
                    }
                    e => anyhow::Error::new(e),
                },
            )?;
            print!("{text}");
            Ok(())
        }
    }
}

/// Read a scenario file, or the default when `None`. Parse errors name the file, key and line.
pub fn load_scenario(file: Option<&PathBuf>) -> Result<Scenario> {
    match file {
        None => Ok(Scenario::default()),
        Some(f) => {
            let text = std::fs::read_to_string(f)
                .map_err(|e| bad_input(format!("--config {}: cannot read: {e}", f.display())))?;
            Scenario::from_toml_str(&text)
                .map_err(|e| anyhow::Error::new(e).context(format!("{}", f.display())))
        }
    }
}

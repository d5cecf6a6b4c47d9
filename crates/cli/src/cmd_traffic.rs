//! `daf traffic`: the cellular automaton on its own — the fundamental diagram on a ring
//! (`diagram`) and one traffic sample's trajectories (`run`) — and a weigh-in-motion record's
//! summary (`wim`, in `cmd_wim`).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use daf_sim::SimError;
use daf_sim::error::{DeckParam, Param, SolverParam, TrafficParam};
use daf_sim::traffic::{RingRoad, TrafficSample, density_grid, vehicles_for_density};
use daf_study::StudyError;
use daf_study::traffic_config::{TrafficSection, TrafficSource};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::exit::bad_input;
use crate::output::{prepare_out_dir, write_atomic};

/// Subcommands of `daf traffic`.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Fundamental diagram (flow against density) of the automaton on a ring.
    Diagram(DiagramArgs),
    /// One traffic sample over the bridge: trajectories as CSV.
    Run(RunArgs),
    /// Summarise a weigh-in-motion record (CASTOR or CSV).
    Wim(crate::cmd_wim::Args),
}

/// `daf traffic diagram`.
#[derive(clap::Args, Debug)]
pub struct DiagramArgs {
    /// Number of lanes.
    #[arg(long, default_value_t = 1)]
    lanes: usize,
    /// Maximum speed, cells per step: one value for every lane, or one per lane (`3,4,5`).
    #[arg(long, default_value = "5", value_delimiter = ',')]
    vmax: Vec<u32>,
    /// Random slowdown probability p.
    #[arg(long, default_value_t = 0.25)]
    slowdown: f64,
    /// Lane-change probability (several lanes).
    #[arg(long, default_value_t = 0.5)]
    lane_change: f64,
    /// Cells per lane of the ring.
    #[arg(long, default_value_t = 2000)]
    cells: usize,
    /// Updates averaged per density.
    #[arg(long, default_value_t = 6000)]
    steps: u64,
    /// Updates run before averaging (default: as many as cells, long enough for the
    /// deterministic p = 0 transient to die out).
    #[arg(long)]
    warmup: Option<u64>,
    /// Lowest density, vehicles per cell.
    #[arg(long, default_value_t = 0.02)]
    from: f64,
    /// Highest density, vehicles per cell.
    #[arg(long, default_value_t = 0.9)]
    to: f64,
    /// Density increment, vehicles per cell.
    #[arg(long, default_value_t = 0.02)]
    step: f64,
    /// Update interval, s (for `flow_veh_per_h`).
    #[arg(long, default_value_t = 1.0)]
    time_step: f64,
    /// Master seed; density point i draws from stream i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// `daf traffic run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// TOML file: `seed`, `span`, `approach_length` and a `[traffic]` table.
    #[arg(long)]
    config: PathBuf,
    /// Output directory (created; must be empty unless --force).
    #[arg(long)]
    out: PathBuf,
    /// Overwrite a non-empty output directory.
    #[arg(long)]
    force: bool,
    /// Override the file's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Print the summary (`summary.json`) on stdout too.
    #[arg(long)]
    json: bool,
    /// Stream of the generator (a study's sample index).
    #[arg(long, default_value_t = 0)]
    stream: u64,
}

/// Run `daf traffic`.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Diagram(a) => diagram(a),
        Command::Run(a) => run_sample(a),
        Command::Wim(a) => crate::cmd_wim::run(a),
    }
}

#[derive(Serialize)]
struct Point {
    density: f64,
    flow: f64,
    flow_veh_per_h: f64,
}

#[derive(Serialize)]
struct Diagram {
    points: Vec<Point>,
}

fn diagram(a: DiagramArgs) -> Result<()> {
    if a.lanes == 0 || a.lanes > 8 {
        return Err(bad_input(format!("--lanes must be 1 to 8, got {}", a.lanes)));
    }
    let max_speed = match a.vmax.len() {
        1 => vec![a.vmax[0]; a.lanes],
        n if n == a.lanes => a.vmax.clone(),
        n => {
            return Err(bad_input(format!(
                "--vmax: {n} values for {} lanes (give 1 or one per lane)",
                a.lanes
            )));
        }
    };
    let checks = [("--from", a.from), ("--to", a.to)];
    for (name, x) in checks {
        if !(x > 0.0 && x <= 1.0) {
            return Err(bad_input(format!(
                "{name} must be a density in (0, 1] vehicles per cell, got {x}"
            )));
        }
    }
    if a.to < a.from {
        return Err(bad_input(format!("--to {} is below --from {}", a.to, a.from)));
    }
    // The flow in veh/h must stay finite: 3600 / time_step.
    if !(a.time_step > 0.0 && (3600.0 / a.time_step).is_finite()) {
        return Err(bad_input(format!("--time-step must be positive, got {}", a.time_step)));
    }
    if a.steps == 0 {
        return Err(bad_input("--steps must be at least 1"));
    }
    let road =
        RingRoad { cells: a.cells, max_speed, slowdown: a.slowdown, lane_change: a.lane_change };
    road.validate().map_err(flag_error)?;
    let warmup = a.warmup.unwrap_or(a.cells as u64);
    let densities = density_grid(a.from, a.to, a.step).map_err(flag_error)?;
    // Each density has its own stream: the diagram does not depend on the thread count.
    let points: Vec<Point> = densities
        .par_iter()
        .enumerate()
        .map(|(i, &rho)| -> Result<Point, SimError> {
            let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
            rng.set_stream(i as u64);
            let (n, density) = vehicles_for_density(rho, a.cells);
            let flow = road.flow(n, warmup, a.steps, &mut rng)?;
            Ok(Point { density, flow, flow_veh_per_h: flow * 3600.0 / a.time_step })
        })
        .collect::<Result<_, _>>()
        .map_err(flag_error)?;
    let mut out = String::new();
    if a.json {
        out = serde_json::to_string_pretty(&Diagram { points })?;
        out.push('\n');
    } else {
        out.push_str("density_veh_per_cell  flow_veh_per_cell_per_step  flow_veh_per_h\n");
        for p in &points {
            let _ = writeln!(out, "{:<20}  {:<26}  {}", p.density, p.flow, p.flow_veh_per_h);
        }
    }
    std::io::stdout().lock().write_all(out.as_bytes()).context("cannot write to stdout")?;
    Ok(())
}

/// A [`RingRoad`] or diagram error names a physical parameter: say it as the flag that sets it.
fn flag_error(e: SimError) -> anyhow::Error {
    match e {
        SimError::InvalidParameter { param, reason } => {
            let flag = match &param {
                Param::Ring(r) => r.name().to_string(),
                Param::Traffic(TrafficParam::MaxSpeed) => "vmax".into(),
                Param::Traffic(TrafficParam::Slowdown) => "slowdown".into(),
                Param::Traffic(TrafficParam::LaneChange) => "lane-change".into(),
                // Not a flag of this command: its scenario key.
                other => return bad_input(format!("`{}`: {reason}", daf_study::keys::key(other))),
            };
            bad_input(format!("--{flag}: {reason}"))
        }
        other => other.into(),
    }
}

/// The file of `daf traffic run`.
#[derive(Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
struct RunFile {
    /// Master seed.
    seed: u64,
    /// Bridge span, m.
    span: f64,
    /// Approach before the bridge, m.
    approach_length: f64,
    /// The automaton.
    traffic: TrafficSection,
}

impl Default for RunFile {
    fn default() -> Self {
        Self { seed: 1, span: 30.0, approach_length: 25.0, traffic: TrafficSection::default() }
    }
}

fn read_run_file(path: &Path) -> Result<RunFile> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("--config {}: {e}", path.display())))?;
    // The scenario reader's message: the key (`traffic.lanes`) and the line, on one line.
    toml::from_str(&text).map_err(|e| {
        anyhow::Error::new(daf_study::pass::toml_error(&text, &e))
            .context(format!("--config {}", path.display()))
    })
}

fn run_sample(a: RunArgs) -> Result<()> {
    let file = read_run_file(&a.config)?;
    if file.traffic.source != TrafficSource::Automaton {
        return Err(bad_input(format!(
            "{}: traffic.source = \"wim\": `daf traffic run` runs the automaton; summarise a \
             record with `daf traffic wim`",
            a.config.display()
        )));
    }
    let traffic = file
        .traffic
        .validate()
        .map_err(|e| anyhow::Error::new(e).context(format!("--config {}", a.config.display())))?;
    let seed = a.seed.unwrap_or(file.seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(a.stream);
    // Everything is computed and checked before the output directory is touched.
    let sample =
        daf_sim::traffic::sample_window(&traffic, file.span, file.approach_length, &mut rng)
            .map_err(|e| match e {
                // This file's keys are `span` and `approach_length` (a study's are
                // `bridge.span` and `simulation.approach_length`), the rest the study's.
                SimError::InvalidParameter { param, reason } => {
                    let key = match param {
                        Param::Deck(DeckParam::Span) => "span".to_string(),
                        Param::Solver(SolverParam::ApproachLength) => "approach_length".into(),
                        p => daf_study::keys::key(&p),
                    };
                    StudyError::Scenario {
                        key,
                        reason: reason.render(&daf_study::keys::ScenarioKeys),
                    }
                }
                e => StudyError::from(e),
            })?;
    let (trajectories, vehicles) = csv_tables(&traffic, &sample);
    let summary = serde_json::json!({
        "seed": seed,
        "stream": a.stream,
        "span_m": file.span,
        "approach_length_m": file.approach_length,
        "duration_s": sample.duration,
        "vehicles": sample.vehicles.len(),
        "start_time_s": sample.stats.start_time,
        "waited_steps": sample.stats.waited_steps,
        "windows_skipped": sample.stats.windows_skipped,
        "entered": sample.stats.entered,
        "exited": sample.stats.exited,
        "lane_changes": sample.stats.lane_changes,
        "max_queue": sample.stats.max_queue,
        "queued_at_end": sample.stats.queued_at_end,
        "lane_changes_on_bridge": sample.stats.lane_changes_on_bridge,
        "traffic": file.traffic,
    });
    prepare_out_dir(&a.out, a.force)?;
    write_atomic(&a.out.join("trajectories.csv"), trajectories.as_bytes())?;
    write_atomic(&a.out.join("vehicles.csv"), vehicles.as_bytes())?;
    let mut json = serde_json::to_string_pretty(&summary)?;
    json.push('\n');
    write_atomic(&a.out.join("summary.json"), json.as_bytes())?;
    if a.json {
        print!("{json}");
    }
    if sample.stats.queued_at_end > traffic.config.lanes && sample.stats.max_queue > 10 {
        eprintln!(
            "warning: {} arrivals were still queued at the road's entry (longest queue {}): the \
             flow asked for exceeds what the lanes carry",
            sample.stats.queued_at_end, sample.stats.max_queue
        );
    }
    eprintln!(
        "traffic: {} vehicle{} in a {} s window, written to {}",
        sample.vehicles.len(),
        if sample.vehicles.len() == 1 { "" } else { "s" },
        sample.duration,
        a.out.display()
    );
    Ok(())
}

/// `trajectories.csv` (one row per vehicle and knot) and `vehicles.csv` (one row per vehicle).
fn csv_tables(traffic: &daf_sim::traffic::Traffic, sample: &TrafficSample) -> (String, String) {
    use daf_study::csv_io::{Num, csv_text};
    let mut tr = Vec::new();
    let mut ve = Vec::new();
    for v in &sample.vehicles {
        let class = &traffic.classes[v.class];
        if let Some((t, x)) = v.trajectory.knots() {
            for (&tk, &xk) in t.iter().zip(x) {
                let speed = v.trajectory.speed(tk);
                tr.push((v.id, class.name.as_str(), v.lane, Num(tk), Num(xk), Num(speed)));
            }
        }
        ve.push((
            v.id,
            class.name.as_str(),
            v.lane,
            Num(class.length),
            Num(class.front_overhang),
            class.cells,
            Num(v.trajectory.position(0.0)),
            Num(v.trajectory.position(sample.duration)),
        ));
    }
    let tr_header = ["vehicle", "class", "lane", "t_s", "x_m", "v_m_per_s"];
    let ve_header = [
        "vehicle",
        "class",
        "lane",
        "length_m",
        "front_overhang_m",
        "cells",
        "x_at_start_m",
        "x_at_end_m",
    ];
    (csv_text(&tr_header, tr), csv_text(&ve_header, ve))
}

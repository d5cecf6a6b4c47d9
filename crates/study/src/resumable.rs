//! Running a study's samples with a [`checkpoint`](crate::checkpoint) journal: every finished
//! sample is appended to the journal as its `samples.csv` rows, and the samples already in a
//! journal are read back instead of being run again. The rows are the same either way (a row
//! re-read from its text is the value written, see [`crate::samples`]), so a resumed run writes
//! the same bytes as one that was never interrupted.

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;

use crate::StudyError;
use crate::checkpoint::{Header, Unit, Writer};
use crate::physics::{SampleHistory, StudyContext};
use crate::runner::{SampleSet, SampleTimings, jobs, run_sample_keeping_example};
use crate::samples::{HEADER, SampleRow, from_csv, rows_of, sort_rows, to_csv};
use crate::shard::Shard;

/// The unit name of sample journals.
pub const UNIT: &str = "sample";

/// The journal id of sample `index` of `class`.
pub fn unit_id(class: &str, index: usize) -> String {
    format!("{class}/{index}")
}

/// The journal header of the samples of `shard` of `ctx`'s scenario, written by `build`.
pub fn header(ctx: &StudyContext, shard: Shard, build: &str) -> Header {
    Header::new(
        UNIT,
        ctx.scenario.hash(),
        ctx.scenario.study.seed,
        shard.to_string(),
        build.to_string(),
        HEADER,
        ctx.scenario.to_toml(),
    )
}

/// How many of `shard`'s samples `done` already holds.
pub fn done_count(ctx: &StudyContext, shard: Shard, done: &BTreeMap<String, Unit>) -> usize {
    jobs(ctx, shard).iter().filter(|(c, i)| done.contains_key(&unit_id(c, *i))).count()
}

/// Run the samples of `shard` that `done` does not hold, journalling each to `journal` as it
/// finishes (`on_done` is called after), and return all of them, sorted, as
/// [`crate::runner::run_samples`] would.
pub fn run_samples_journaled(
    ctx: &StudyContext,
    shard: Shard,
    journal: &Writer,
    done: &BTreeMap<String, Unit>,
    on_done: &(dyn Fn() + Sync),
) -> Result<SampleSet, StudyError> {
    let t0 = Instant::now();
    let span = ctx.span();
    let (old, new): (Vec<_>, Vec<_>) =
        jobs(ctx, shard).into_iter().partition(|(c, i)| done.contains_key(&unit_id(c, *i)));
    let fresh: Vec<(Vec<SampleRow>, SampleTimings, Option<SampleHistory>)> = new
        .par_iter()
        .map(|(c, i)| {
            let (r, h) = run_sample_keeping_example(ctx, c, *i)?;
            let rows = rows_of(&r, span);
            let t = SampleTimings {
                traffic_cpu_s: r.traffic_s,
                dynamics_cpu_s: r.dynamics_s,
                samples: 1,
                steps: r.steps as u64,
                wall_s: 0.0,
            };
            journal.record(&Unit { id: unit_id(c, *i), text: body(&rows), meta: meta(&t) })?;
            on_done();
            Ok((rows, t, h))
        })
        .collect::<Result<_, StudyError>>()?;
    let mut timings = SampleTimings::default();
    let mut rows = Vec::new();
    for (c, i) in &old {
        let u = &done[&unit_id(c, *i)];
        let origin = format!("{}: unit {}", journal.path().display(), u.id);
        let back = from_csv(&format!("{HEADER}\n{}", u.text), &origin)?;
        if back.is_empty() || back.iter().any(|r| r.class != *c || r.sample != *i) {
            return Err(StudyError::Data {
                origin,
                line: 0,
                reason: "its rows are not of that sample".into(),
            });
        }
        add(&mut timings, &from_meta(&u.meta));
        rows.extend(back);
    }
    let mut examples = Vec::new();
    for (r, t, h) in fresh {
        add(&mut timings, &t);
        rows.extend(r);
        examples.extend(h);
    }
    sort_rows(&mut rows, &ctx.scenario.study.classes);
    timings.wall_s = t0.elapsed().as_secs_f64();
    Ok(SampleSet { rows, indices: shard.indices(ctx.scenario.study.samples), timings, examples })
}

/// The rows' text without the header line.
fn body(rows: &[SampleRow]) -> String {
    let csv = to_csv(rows);
    csv.split_once('\n').map_or(String::new(), |(_, b)| b.to_string())
}

fn meta(t: &SampleTimings) -> BTreeMap<String, f64> {
    BTreeMap::from([
        ("traffic_cpu_s".to_string(), t.traffic_cpu_s),
        ("dynamics_cpu_s".to_string(), t.dynamics_cpu_s),
        ("steps".to_string(), t.steps as f64),
    ])
}

fn from_meta(m: &BTreeMap<String, f64>) -> SampleTimings {
    let get = |k: &str| m.get(k).copied().unwrap_or(0.0);
    SampleTimings {
        traffic_cpu_s: get("traffic_cpu_s"),
        dynamics_cpu_s: get("dynamics_cpu_s"),
        steps: get("steps") as u64,
        samples: 1,
        wall_s: 0.0,
    }
}

fn add(sum: &mut SampleTimings, t: &SampleTimings) {
    sum.traffic_cpu_s += t.traffic_cpu_s;
    sum.dynamics_cpu_s += t.dynamics_cpu_s;
    sum.steps += t.steps;
    sum.samples += t.samples;
}

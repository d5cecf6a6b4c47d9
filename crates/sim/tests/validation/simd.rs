//! The solver's time loop compiled for AVX2 (chosen at run time when the CPU has it) gives the
//! same numbers as the baseline build, bit for bit: every recorded deflection of a sample of
//! rough-road traffic on the beam and on the grillage, lane changes included.

use daf_sim::bridge::{Bridge, BridgeConfig};
use daf_sim::coupling::{Activation, CoupledSolver, SolverOptions};
use daf_sim::fleet;
use daf_sim::integrate::Integrator;
use daf_sim::response::HistoryRecorder;
use daf_sim::roughness::{MAX_LANES, ProfileGenerator, ProfileSpec, RoughnessClass, TrackLayout};
use daf_sim::{Deck, GrillageParams, LaneChange, LateralPath, Trajectory, Vehicle};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

fn trucks(lanes: &[f64]) -> Vec<Box<dyn Vehicle>> {
    let kinds = ["truck_2", "truck_4", "truck_5", "truck_3"];
    (0..6)
        .map(|k| {
            let t = fleet::find(kinds[k % kinds.len()]).unwrap();
            let tr = Trajectory::Constant {
                speed: 20.0 + 2.5 * (k % 4) as f64,
                entry_time: 0.4 * k as f64,
            };
            let lane = k % lanes.len();
            let mut path = LateralPath::in_lane(lane, lanes[lane]);
            if k == 1 && lanes.len() > 1 {
                // One vehicle moves across into the next lane on the deck.
                path.changes.push(LaneChange { t_start: 1.4, duration: 1.0, lane: 1, y: lanes[1] });
            }
            Box::new(t.build(tr, lane).unwrap().with_lateral(path)) as Box<dyn Vehicle>
        })
        .collect()
}

fn histories(deck: &dyn Deck, modes: usize, lanes: &[f64], portable: bool) -> HistoryRecorder {
    let opts = SolverOptions {
        dt: 1e-3,
        duration: 4.0,
        integrator: Integrator::Modal { modes },
        activation: Activation::Approach { length_m: 25.0 },
        ..Default::default()
    };
    let fractions: Vec<f64> = (1..8).map(|k| k as f64 / 8.0).collect();
    let mut solver = CoupledSolver::new(deck, &opts, &fractions).unwrap();
    let mut spec = ProfileSpec::iso(RoughnessClass::C);
    let mut centres = [0.0; MAX_LANES];
    centres[..lanes.len()].copy_from_slice(lanes);
    spec.layout =
        TrackLayout { lanes: lanes.len(), centres: Some(centres), ..TrackLayout::default() };
    let road = ProfileGenerator::new(&spec, -60.0, 120.0)
        .unwrap()
        .sample(&mut ChaCha8Rng::seed_from_u64(11));
    let mut vehicles = trucks(lanes);
    let mut rec = HistoryRecorder::default();
    if portable {
        solver.run_portable(&mut vehicles, &road, &mut rec).unwrap();
    } else {
        solver.run(&mut vehicles, &road, &mut rec).unwrap();
    }
    rec
}

fn assert_same_bits(a: &HistoryRecorder, b: &HistoryRecorder) {
    let (a, b) = (&a.response, &b.response);
    assert_eq!(a.t_s.len(), b.t_s.len());
    assert!(a.t_s.len() > 3000);
    for (x, y) in a.dynamic_m.iter().flatten().zip(b.dynamic_m.iter().flatten()) {
        assert_eq!(x.to_bits(), y.to_bits());
    }
    for (x, y) in a.static_m.iter().flatten().zip(b.static_m.iter().flatten()) {
        assert_eq!(x.to_bits(), y.to_bits());
    }
    // The sample did load the deck.
    let peak = a.dynamic_m.iter().flatten().cloned().fold(0.0, f64::max);
    assert!(peak > 1e-4, "{peak}");
}

#[test]
fn the_vector_build_gives_the_baseline_numbers_on_the_grillage() {
    let deck = GrillageParams { modes: 30, ..GrillageParams::default() }.build().unwrap();
    let lanes = [-3.75, 0.0, 3.75];
    assert_same_bits(&histories(&deck, 30, &lanes, false), &histories(&deck, 30, &lanes, true));
}

#[test]
fn the_vector_build_gives_the_baseline_numbers_on_the_beam() {
    let beam: Bridge = BridgeConfig::default().build().unwrap();
    let lanes = [0.0];
    assert_same_bits(&histories(&beam, 10, &lanes, false), &histories(&beam, 10, &lanes, true));
}

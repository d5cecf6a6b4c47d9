//! The traffic cellular automaton against its exact results (deterministic ring, the vmax = 1
//! closed form, the free-flow branch), its invariants (conservation, no overlap, symmetric lane
//! changes) and its contract with the study (the window, determinism by seed).

use std::collections::BTreeMap;

use daf_sim::Trajectory;
use daf_sim::error::{ClassField, DeckParam, Param, RingParam, TrafficParam};
use daf_sim::traffic::{
    Automaton, Boundary, CaVehicle, RingRoad, TrafficConfig, VehicleClass, WindowStart,
    place_on_ring, sample_window,
};
use proptest::prelude::*;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

fn one_lane(cells: usize, vmax: u32, p: f64) -> RingRoad {
    RingRoad { cells, max_speed: vec![vmax], slowdown: p, lane_change: 0.0 }
}

/// Deterministic NaSch (p = 0) on a ring: once the transient is over, every update moves
/// exactly min(N vmax, L − N) cells — all vehicles at vmax in free flow, or every gap
/// consumed in the jammed branch — so the flow is min(ρ vmax, 1 − ρ) exactly, step by step.
#[test]
fn ring_without_slowdown_flow_is_exact() {
    let cells = 1000;
    for vmax in [1, 3, 5] {
        let road = one_lane(cells, vmax, 0.0);
        for (i, rho) in
            daf_sim::traffic::density_grid(0.02, 0.9, 0.04).unwrap().into_iter().enumerate()
        {
            let (n, _) = daf_sim::traffic::vehicles_for_density(rho, cells);
            let mut r = rng(7, i as u64);
            let mut ca = road.populate(n, &mut r).unwrap();
            // The transient of the deterministic model ends within a few ring lengths.
            for _ in 0..3 * cells {
                ca.step(&mut r);
            }
            let exact = (n as u64 * u64::from(vmax)).min((cells - n) as u64);
            for step in 0..200 {
                let moved = ca.step(&mut r).moved;
                assert_eq!(moved, exact, "vmax {vmax}, N {n}, step {step}");
            }
        }
    }
}

/// NaSch with vmax = 1 (parallel update) has the exact stationary flow
/// J = ½[1 − √(1 − 4(1−p)ρ(1−ρ))] (Schadschneider & Schreckenberg 1993, the 2-cluster
/// approximation being exact for vmax = 1).
#[test]
fn ring_vmax_one_matches_closed_form() {
    let cells = 2000;
    for (pi, p) in [0.25, 0.5, 0.75].into_iter().enumerate() {
        let road = one_lane(cells, 1, p);
        for (ri, rho) in [0.1, 0.3, 0.5, 0.8].into_iter().enumerate() {
            let (n, rho) = daf_sim::traffic::vehicles_for_density(rho, cells);
            let mut r = rng(11, (pi * 10 + ri) as u64);
            let j = road.flow(n, 1000, 4000, &mut r).unwrap();
            let exact = 0.5 * (1.0 - (1.0 - 4.0 * (1.0 - p) * rho * (1.0 - rho)).sqrt());
            // Tolerance: over 8 seeds at each of these (p, ρ) the 4000-step average scattered
            // with a standard deviation of 1.2e-4 to 5.1e-4 and a mean offset below 2.1e-4
            // (finite ring, O(1/L)); 2e-3 is four of the worst standard deviations.
            assert!((j - exact).abs() < 2e-3, "p {p}, rho {rho}: J = {j}, exact {exact}");
        }
    }
}

/// At low density vehicles hardly meet: each moves vmax − 1 with probability p and vmax
/// otherwise, so J = ρ (vmax − p).
#[test]
fn free_flow_branch_is_rho_times_vmax_minus_p() {
    let cells = 5000;
    for (vmax, p) in [(5, 0.25), (3, 0.5), (4, 0.1)] {
        let road = one_lane(cells, vmax, p);
        let rho = 0.02;
        let (n, rho) = daf_sim::traffic::vehicles_for_density(rho, cells);
        let mut r = rng(3, u64::from(vmax));
        let j = road.flow(n, 2000, 4000, &mut r).unwrap();
        let free = rho * (f64::from(vmax) - p);
        // Interactions are rare at ρ = 0.02 (mean gap 49 cells) but not absent: they can only
        // lower the flow. Over 4 seeds J / free was 0.9971 to 0.9997 (sampling scatter ≈ 5e-4):
        // 1.002 above is four scatters, 0.994 below leaves room for the interactions.
        assert!(j <= free * 1.002, "vmax {vmax}, p {p}: J = {j} above the free flow {free}");
        assert!(j > free * 0.994, "vmax {vmax}, p {p}: J = {j}, free flow {free}");
    }
}

/// Mirror a lane index.
fn mirror(lane: usize, lanes: usize) -> usize {
    lanes - 1 - lane
}

/// The lane-change rules are symmetric: with the lanes mirrored (and their speed limits with
/// them), the same random numbers give the mirrored evolution, update after update. This
/// covers the incentive, safety, advantage and conflict rules, and the tie coin between
/// neighbours of different limits (heads takes the faster one, a mirror-invariant meaning; the
/// coin's fairness is tested in `lane_change_ties_are_a_fair_coin_with_the_default_lanes`).
/// Between neighbours of equal limits heads takes the upper lane, symmetric only in
/// distribution: see `lane_changes_have_no_preferred_side`.
#[test]
fn lane_changes_are_mirror_symmetric() {
    for (seed, vmax) in [(1u64, [3u32, 4, 5]), (2, [2, 5, 3]), (3, [5, 4, 3])] {
        let cells = 400;
        let lanes = vmax.len();
        let mirrored: Vec<u32> = (0..lanes).map(|l| vmax[mirror(l, lanes)]).collect();
        let mut a = Automaton::new(cells, true, &vmax, 0.3, 0.8);
        let mut b = Automaton::new(cells, true, &mirrored, 0.3, 0.8);
        // Same vehicles in the same order (ids match), lanes mirrored.
        let mut r = rng(seed, 0);
        let mut placed = Vec::new();
        for lane in 0..lanes {
            let lengths: Vec<u32> = (0..40).map(|_| r.random_range(1..=3)).collect();
            let classes: Vec<usize> = lengths.iter().map(|&c| c as usize).collect();
            let mut tmp = Automaton::new(cells, true, &vmax, 0.3, 0.8);
            place_on_ring(&mut tmp, lane, &lengths, &classes, &mut r).unwrap();
            placed.extend(tmp.vehicles().iter().cloned());
        }
        for v in &placed {
            a.insert(v.lane, v.front, v.cells, 0, v.class).unwrap();
            b.insert(mirror(v.lane, lanes), v.front, v.cells, 0, v.class).unwrap();
        }
        let (mut ra, mut rb) = (rng(seed, 1), rng(seed, 1));
        let mut changes = 0;
        for step in 0..500 {
            changes += a.step(&mut ra).lane_changes;
            b.step(&mut rb);
            for (x, y) in a.vehicles().iter().zip(b.vehicles()) {
                assert_eq!(x.id, y.id);
                assert_eq!((x.front, x.speed), (y.front, y.speed), "step {step}");
                assert_eq!(x.lane, mirror(y.lane, lanes), "step {step}");
            }
        }
        // The test means something only if vehicles did change lanes.
        assert!(changes > 100, "only {changes} lane changes");
    }
}

/// With equal lanes, moves to the left and to the right are equally frequent (the rules have
/// no preferred side) and the outer lanes end up equally full.
#[test]
fn lane_changes_have_no_preferred_side() {
    let cells = 2000;
    let mut ca = Automaton::new(cells, true, &[4, 4, 4], 0.25, 0.5);
    let mut r = rng(5, 0);
    // Equally full lanes: any net drift would be a preferred side, not a relaxation.
    for lane in 0..3 {
        place_on_ring(&mut ca, lane, &[1; 400], &[0; 400], &mut r).unwrap();
    }
    let (mut left, mut right) = (0i64, 0i64);
    let mut occupancy = [0u64; 3];
    for _ in 0..3000 {
        let before: Vec<usize> = ca.vehicles().iter().map(|v| v.lane).collect();
        ca.step(&mut r);
        for (v, &b) in ca.vehicles().iter().zip(&before) {
            match v.lane.cmp(&b) {
                std::cmp::Ordering::Greater => left += 1,
                std::cmp::Ordering::Less => right += 1,
                std::cmp::Ordering::Equal => {}
            }
            occupancy[v.lane] += 1;
        }
    }
    let total = (left + right) as f64;
    // Changes are roughly independent events: the left/right split has a standard deviation of
    // about √total / 2; allow four of them.
    assert!(total > 10_000.0, "{total} changes");
    assert!(((left - right) as f64).abs() < 4.0 * total.sqrt() / 2.0, "{left} vs {right}");
    let (o0, o2) = (occupancy[0] as f64, occupancy[2] as f64);
    assert!((o0 - o2).abs() / (o0 + o2) < 0.02, "outer lanes hold {o0} and {o2}");
}

/// With the paper's limits 3 / 4 / 5, a middle-lane vehicle at v = 1, blocked, with both
/// neighbours free, can reach v = 2 on either side: an exact tie, which a fair coin breaks
/// (a rule preferring the faster lane would send all of them to the fast lane).
#[test]
fn lane_change_ties_are_a_fair_coin_with_the_default_lanes() {
    let trials = 4000;
    let mut fast = 0;
    for seed in 0..trials {
        let mut ca = Automaton::new(60, false, &[3, 4, 5], 0.0, 1.0);
        // A standing leader two cells ahead: the follower can reach 1 < min(v + 1, 4) = 2.
        ca.insert(1, 22, 1, 0, 0).unwrap();
        let id = ca.insert(1, 20, 1, 1, 0).unwrap();
        ca.step(&mut rng(31, seed));
        let v = ca.vehicles().iter().find(|v| v.id == id).unwrap();
        assert_ne!(v.lane, 1, "lane_change = 1: the blocked vehicle always changes");
        fast += usize::from(v.lane == 2);
    }
    // Binomial(4000, ½): standard deviation 31.6; four of them.
    let expected = trials as f64 / 2.0;
    assert!((fast as f64 - expected).abs() < 4.0 * 31.6, "{fast} of {trials} to the fast lane");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Vehicles are conserved and move as the rules say, whatever the lanes, speeds,
    /// probabilities and lengths: from one update to the next the set of ids is the previous
    /// one plus the inserted ones minus those that left; each vehicle's odometer and front
    /// advance by exactly its new speed (never above its lane's limit), its lane by at most one,
    /// its length and class never; a vehicle leaves only an open road and only once its rear
    /// could have passed the last cell, and no vehicle whose rear has passed it stays; no two
    /// vehicles ever share a cell.
    #[test]
    fn vehicles_are_conserved_and_never_overlap(
        seed in 0u64..10_000,
        vmax in proptest::collection::vec(1u32..=6, 1..=4),
        p in 0.0f64..=1.0,
        change in 0.0f64..=1.0,
        fill in 0.05f64..0.6,
        ring in any::<bool>(),
    ) {
        let cells = 300;
        let lanes = vmax.len();
        let mut ca = Automaton::new(cells, ring, &vmax, p, change);
        ca.freeze_cells(100..120);
        let mut r = rng(seed, 0);
        if ring {
            for lane in 0..lanes {
                let mut lengths = Vec::new();
                let mut used = 0;
                while (used as f64) < fill * cells as f64 {
                    let c = r.random_range(1..=3u32);
                    lengths.push(c);
                    used += c;
                }
                let classes: Vec<usize> = (0..lengths.len()).collect();
                place_on_ring(&mut ca, lane, &lengths, &classes, &mut r).unwrap();
            }
        }
        let snapshot = |ca: &Automaton| -> BTreeMap<u64, CaVehicle> {
            ca.vehicles().iter().map(|v| (v.id, v.clone())).collect()
        };
        let top = *vmax.iter().max().unwrap() as usize;
        let mut moved_some = false;
        for _ in 0..300 {
            if !ring {
                for (lane, &top) in vmax.iter().enumerate() {
                    if r.random::<f64>() < fill {
                        let c = r.random_range(1..=3u32);
                        let _ = ca.insert(lane, c as usize - 1, c, top, lane);
                    }
                }
            }
            let before = snapshot(&ca);
            prop_assert_eq!(before.len(), ca.vehicles().len(), "ids are unique");
            let exited = ca.exited();
            ca.step(&mut r);
            prop_assert!(ca.is_consistent());
            let after = snapshot(&ca);
            prop_assert_eq!(after.len(), ca.vehicles().len(), "ids are unique");
            for (id, v) in &after {
                let Some(b) = before.get(id) else {
                    return Err(TestCaseError::fail(format!("vehicle {id} came from nowhere")));
                };
                prop_assert_eq!((v.cells, v.class), (b.cells, b.class));
                prop_assert!(v.lane.abs_diff(b.lane) <= 1 && v.lane < lanes);
                prop_assert!(v.speed <= vmax[v.lane]);
                prop_assert_eq!(v.odometer, b.odometer + u64::from(v.speed), "vehicle {}", id);
                let front = b.front + v.speed as usize;
                prop_assert_eq!(v.front, if ring { front % cells } else { front });
                if !ring {
                    // Still on the road: its rear has not passed the last cell.
                    prop_assert!(v.front + 1 < cells + v.cells as usize, "{:?}", v);
                }
                moved_some |= v.speed > 0;
            }
            let gone: Vec<&CaVehicle> =
                before.values().filter(|b| !after.contains_key(&b.id)).collect();
            prop_assert_eq!(gone.len() as u64, ca.exited() - exited);
            if ring {
                prop_assert!(gone.is_empty());
            }
            for b in gone {
                // Its rear after the move, at most `top` cells on, is past the last cell.
                prop_assert!(b.front + top + 1 >= cells + b.cells as usize, "left early: {:?}", b);
            }
        }
        // (p = 1 can stall a full ring; otherwise something moves.)
        prop_assert!(moved_some || p > 0.9 || ca.vehicles().is_empty());
    }
}

fn paper_traffic() -> daf_sim::traffic::Traffic {
    TrafficConfig::default().validate().unwrap()
}

/// Same seed and stream, same sample; another stream, another sample.
#[test]
fn samples_are_deterministic_by_seed() {
    let t = paper_traffic();
    let a = sample_window(&t, 30.0, 25.0, &mut rng(42, 3)).unwrap();
    let b = sample_window(&t, 30.0, 25.0, &mut rng(42, 3)).unwrap();
    let c = sample_window(&t, 30.0, 25.0, &mut rng(42, 4)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
}

fn knots(tr: &Trajectory) -> (&[f64], &[f64]) {
    assert!(matches!(tr, Trajectory::Monotone { .. }), "the CA gives monotone cubic trajectories");
    tr.knots().unwrap()
}

/// The window's contract: every returned vehicle's body meets the bridge or its approach in
/// [0, duration]; at t = 0 nothing is there (window_start = "empty"); knots every update from
/// −1 s to duration + 1 s, positions non-decreasing, speeds within the lane's limit.
#[test]
fn window_vehicles_load_the_bridge_and_start_behind_the_approach() {
    let t = paper_traffic();
    let (span, approach) = (30.0, 25.0);
    let mut total = 0;
    for i in 0..40 {
        let s = sample_window(&t, span, approach, &mut rng(9, i)).unwrap();
        assert_eq!(s.duration, 12.0);
        // min_vehicles = 1: some vehicle reaches the deck in every window.
        assert!(s.vehicles.iter().any(|v| v.trajectory.position(s.duration) > 0.0));
        total += s.vehicles.len();
        for v in &s.vehicles {
            let class = &t.classes[v.class];
            let (ts, xs) = knots(&v.trajectory);
            assert_eq!(ts.len(), 15, "knots from -1 to 13 s");
            assert_eq!((ts[0], ts[14]), (-1.0, 13.0));
            let vmax = f64::from(t.config.max_speed[v.lane]) * t.config.cell_length;
            for k in 0..14 {
                let dx = xs[k + 1] - xs[k];
                // (1e-9: positions are sums of cells and a bridge offset in floating point.)
                assert!(dx > -1e-9 && dx <= vmax + 1e-9, "step of {dx} m in lane {}", v.lane);
                // CA motion: a whole number of cells per update.
                assert!((dx / 7.5 - (dx / 7.5).round()).abs() < 1e-9);
            }
            // Front bumper at t = 0 before the approach (empty start)…
            let bumper0 = v.trajectory.position(0.0) + class.front_overhang;
            assert!(bumper0 <= -approach + 1e-9, "bumper at {bumper0} m at t = 0");
            // …and the body on the approach or bridge at some time in the window.
            let bumper_end = v.trajectory.position(s.duration) + class.front_overhang;
            assert!(bumper_end > -approach, "never reaches the approach: {bumper_end} m");
        }
    }
    // 1000 veh/h over 12 s is 3.3 arrivals at the approach per window (1000 samples gave a
    // mean of 3.40, s.d. 1.46); over 40 windows the mean's standard error is 0.23, and the
    // accepted range is about four of them either side.
    let mean = total as f64 / 40.0;
    assert!((2.5..4.3).contains(&mean), "{mean} vehicles per window");
}

/// The arrival model delivers the flows asked for: over an hour-long window the vehicles that
/// cross the left support number flow × 1 h within renewal noise — in every lane when lanes
/// are kept (`lane_change = 0`), in total when vehicles change lanes on the way.
#[test]
fn open_road_carries_the_requested_flow() {
    for lane_change in [0.0, 0.5] {
        let cfg = TrafficConfig {
            duration: 3600.0,
            window_start: WindowStart::Immediate,
            lane_change,
            ..TrafficConfig::default()
        };
        let t = cfg.validate().unwrap();
        let s = sample_window(&t, 30.0, 25.0, &mut rng(1, 1)).unwrap();
        let crossing: Vec<_> = s
            .vehicles
            .iter()
            .filter(|v| v.trajectory.position(0.0) < 0.0 && v.trajectory.position(3600.0) >= 0.0)
            .collect();
        // Headways are renewal intervals with a coefficient of variation below 1, so a count of
        // mean m has a standard deviation below √m: four of them.
        let check = |count: usize, m: f64, what: &str| {
            assert!((count as f64 - m).abs() < 4.0 * m.sqrt(), "{what}: {count} for {m}");
        };
        check(crossing.len(), 1000.0, "all lanes");
        if lane_change == 0.0 {
            for (lane, q) in [600.0, 300.0, 100.0].into_iter().enumerate() {
                check(crossing.iter().filter(|v| v.lane == lane).count(), q, "lane");
            }
        }
    }
}

/// A ring works as a window too: trajectories are continuous across the ring's seam.
#[test]
fn ring_window_is_continuous() {
    let cfg = TrafficConfig { boundary: Boundary::Ring, ..TrafficConfig::default() };
    let t = cfg.validate().unwrap();
    let s = sample_window(&t, 30.0, 25.0, &mut rng(2, 0)).unwrap();
    assert!(!s.vehicles.is_empty());
    for v in &s.vehicles {
        let (_, xs) = knots(&v.trajectory);
        assert!(xs.windows(2).all(|w| w[1] >= w[0] && w[1] - w[0] <= 5.0 * 7.5 + 1e-9), "{xs:?}");
        assert!(xs.iter().all(|x| x.abs() < 500.0), "{xs:?}");
    }
}

/// The window's trajectories are C¹ (issue 5 §2): at every knot the speed just before and
/// just after agree, and between knots the position never goes back. (1e-5 m/s: the cubics'
/// accelerations stay below 300 m/s², so 1e-9 s either side moves the speed by < 3e-7; the
/// CA's own speed jumps by 7.5 m/s or more whenever it changes.)
#[test]
fn window_trajectories_have_continuous_speed() {
    let t = paper_traffic();
    let mut jumps = 0;
    for i in 0..20 {
        let s = sample_window(&t, 30.0, 25.0, &mut rng(13, i)).unwrap();
        for v in &s.vehicles {
            let (ts, xs) = knots(&v.trajectory);
            for (k, &tk) in ts.iter().enumerate() {
                let (a, b) = (v.trajectory.speed(tk - 1e-9), v.trajectory.speed(tk + 1e-9));
                assert!((a - b).abs() < 1e-5, "vehicle {} at {tk} s: {a} vs {b}", v.id);
                if k > 0 && k + 1 < ts.len() {
                    let (d0, d1) = (xs[k] - xs[k - 1], xs[k + 1] - xs[k]);
                    jumps += usize::from((d0 - d1).abs() > 1.0);
                }
            }
            let mut last = f64::NEG_INFINITY;
            for j in 0..=1400 {
                let p = v.trajectory.position(-1.0 + j as f64 * 0.01);
                assert!(p >= last, "vehicle {}: {p} after {last}", v.id);
                last = p;
            }
        }
    }
    // The test means something only if the CA's speed did change at some knots.
    assert!(jumps > 50, "{jumps} speed changes");
}

/// The default mix is the fleet's default types with their own lengths and overhangs, and a
/// class is tied to its fleet type: unknown names are refused, the length and overhang default
/// to the type's, and a length that cannot hold the type's axles is refused.
#[test]
fn classes_are_tied_to_the_fleet() {
    let defaults = daf_sim::traffic::default_classes();
    assert_eq!(
        defaults.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(),
        daf_sim::fleet::DEFAULT_NAMES
    );
    let t = paper_traffic();
    for (c, k) in defaults.iter().zip(&t.classes) {
        let ty = daf_sim::fleet::find(&c.name).unwrap();
        assert_eq!((k.length, k.front_overhang), (ty.length, ty.front_overhang), "{}", c.name);
    }
    let with = |class: VehicleClass| TrafficConfig { classes: vec![class], ..Default::default() };
    let class = |name: &str, length: Option<f64>| VehicleClass {
        name: name.into(),
        length,
        share: 1.0,
        front_overhang: None,
    };
    let e = with(class("truck_9", None)).validate().unwrap_err();
    assert_eq!(e.param(), Some(&Param::Class { class: 0, field: ClassField::Type }), "{e}");
    assert!(e.to_string().contains("truck_9"), "{e}");
    let t5 = daf_sim::fleet::find("truck_5").unwrap();
    let k = &with(class("truck_5", None)).validate().unwrap().classes[0];
    assert_eq!((k.length, k.front_overhang), (t5.length, t5.front_overhang));
    // 8 m cannot hold a 5-axle articulated vehicle (axles over 12.8 m): refused, not allowed to
    // occupy 2 cells with its axles overlapping the next vehicle's.
    let e = with(class("truck_5", Some(8.0))).validate().unwrap_err();
    assert_eq!(e.param(), Some(&Param::Class { class: 0, field: ClassField::Length }), "{e}");
    assert!(e.to_string().contains("truck_5"), "{e}");
    let wheelbase = t5.params.axles.last().unwrap().position;
    let exact = t5.front_overhang + wheelbase;
    assert!(with(class("truck_5", Some(exact))).validate().is_ok());
    assert!(with(class("truck_5", Some(exact - 0.01))).validate().is_err());
    // A longer body is the user's to choose: kept, with the cells it covers.
    let k = &with(class("truck_5", Some(18.0))).validate().unwrap().classes[0];
    assert_eq!((k.length, k.cells), (18.0, 3));
}

/// Bad keys are refused with the key's name.
#[test]
fn bad_configuration_names_the_parameter() {
    let bad = |c: TrafficConfig| c.validate().unwrap_err().param().cloned().unwrap();
    let max_speed = TrafficConfig { max_speed: vec![3, 4], ..Default::default() };
    assert_eq!(bad(max_speed), TrafficParam::MaxSpeed.into());
    let slowdown = TrafficConfig { slowdown: 1.5, ..Default::default() };
    assert_eq!(bad(slowdown), TrafficParam::Slowdown.into());
    let flow = TrafficConfig { flow: vec![600.0, -1.0, 0.0], ..Default::default() };
    assert_eq!(bad(flow), TrafficParam::Flow.into());
    let class = VehicleClass {
        name: "truck_2".into(),
        length: Some(-1.0),
        share: 1.0,
        front_overhang: None,
    };
    assert_eq!(
        bad(TrafficConfig { classes: vec![class], ..Default::default() }),
        Param::Class { class: 0, field: ClassField::Length }
    );
    let short = TrafficConfig { warmup: 10.0, ..Default::default() }.validate().unwrap();
    let e = sample_window(&short, 30.0, 25.0, &mut rng(1, 1)).unwrap_err();
    assert!(e.param() == Some(&TrafficParam::Warmup.into()) && e.is_bad_input());
}

/// Values that would overflow a step or cell count, or exhaust memory, are errors naming the
/// key (review 1d), not panics or aborts.
#[test]
fn huge_values_are_errors_not_panics() {
    let bad = |c: TrafficConfig, key: Param| {
        let e = c.validate().unwrap_err();
        assert!(e.is_bad_input() && e.param() == Some(&key), "{key:?}: {e}");
    };
    bad(TrafficConfig { max_wait: 1e300, ..Default::default() }, TrafficParam::MaxWait.into());
    bad(TrafficConfig { duration: 1e300, ..Default::default() }, TrafficParam::Duration.into());
    bad(TrafficConfig { duration: 1e12, ..Default::default() }, TrafficParam::Duration.into());
    bad(TrafficConfig { warmup: 1e300, ..Default::default() }, TrafficParam::Warmup.into());
    // 1e-300 s updates: the default warm-up alone would be 3e302 of them.
    bad(TrafficConfig { time_step: 1e-300, ..Default::default() }, TrafficParam::Warmup.into());
    bad(
        TrafficConfig { upstream_length: 1e15, ..Default::default() },
        TrafficParam::UpstreamLength.into(),
    );
    bad(
        TrafficConfig { downstream_length: 1e15, ..Default::default() },
        TrafficParam::DownstreamLength.into(),
    );
    bad(
        TrafficConfig { cell_length: 1e-300, ..Default::default() },
        TrafficParam::UpstreamLength.into(),
    );
    let ring = TrafficConfig { boundary: Boundary::Ring, ..Default::default() };
    bad(TrafficConfig { ring_length: 1e15, ..ring.clone() }, TrafficParam::RingLength.into());
    bad(
        TrafficConfig { density: vec![1e300, 1.0, 1.0], ..ring.clone() },
        TrafficParam::Density.into(),
    );
    // Flow beyond one arrival per update would only grow the entry queue.
    bad(
        TrafficConfig { flow: vec![1e12, 300.0, 100.0], min_headway: 0.0, ..Default::default() },
        TrafficParam::Flow.into(),
    );
    let long = VehicleClass {
        name: "truck_2".into(),
        length: Some(1e300),
        share: 1.0,
        front_overhang: None,
    };
    bad(
        TrafficConfig { classes: vec![long], ..Default::default() },
        Param::Class { class: 0, field: ClassField::Length },
    );
    let shares = VehicleClass {
        name: "truck_2".into(),
        length: None,
        share: f64::MAX,
        front_overhang: None,
    };
    bad(
        TrafficConfig { classes: vec![shares.clone(), shares], ..Default::default() },
        TrafficParam::Classes.into(),
    );
    // The bridge span comes from elsewhere (the study's bridge, `daf traffic run`'s file).
    let t = paper_traffic();
    let e = sample_window(&t, 1e15, 25.0, &mut rng(1, 1)).unwrap_err();
    assert_eq!(e.param(), Some(&DeckParam::Span.into()), "{e}");
    // The diagram's grid and ring.
    let e = daf_sim::traffic::density_grid(0.02, 0.9, 1e-12).unwrap_err();
    assert_eq!(e.param(), Some(&RingParam::DensityStep.into()), "{e}");
    assert_eq!(daf_sim::traffic::density_grid(0.02, 0.9, 0.02).unwrap().len(), 45);
    let road = RingRoad { cells: usize::MAX, ..one_lane(10, 5, 0.25) };
    assert_eq!(road.validate().unwrap_err().param(), Some(&RingParam::Cells.into()));
    let e = one_lane(100, 5, 0.25).flow(10, u64::MAX, 10, &mut rng(1, 1)).unwrap_err();
    assert_eq!(e.param(), Some(&RingParam::Warmup.into()), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Any valid `[traffic]` table gives a sample that keeps the window's contract (or a clear
    /// error naming `traffic.window_start` when no window qualifies), never a panic.
    #[test]
    fn any_valid_table_gives_a_well_formed_sample(
        seed in 0u64..10_000,
        lanes in 1usize..=4,
        top in 2u32..=6,
        p in 0.0f64..0.6,
        change in 0.0f64..=1.0,
        q in 50.0f64..800.0,
        ring in any::<bool>(),
        start in 0usize..3,
        span in 5.0f64..80.0,
        approach in 0.0f64..40.0,
        duration in 1.0f64..20.0,
        on_bridge in any::<bool>(),
    ) {
        let cfg = TrafficConfig {
            lanes,
            max_speed: (0..lanes).map(|l| top - (l as u32 % 2)).collect(),
            slowdown: p,
            lane_change: change,
            lane_change_on_bridge: on_bridge,
            boundary: if ring { Boundary::Ring } else { Boundary::Open },
            flow: vec![q; lanes],
            density: vec![q / 60.0; lanes],
            window_start: [WindowStart::Empty, WindowStart::EmptyBridge, WindowStart::Immediate][start],
            duration,
            ..TrafficConfig::default()
        };
        let t = cfg.validate().unwrap();
        let s = match sample_window(&t, span, approach, &mut rng(seed, 0)) {
            Ok(s) => s,
            Err(e) => {
                prop_assert!(e.param() == Some(&TrafficParam::WindowStart.into()), "{e}");
                return Ok(());
            }
        };
        prop_assert!(s.duration >= duration - 1e-9);
        prop_assert!(s.vehicles.iter().any(|v| v.trajectory.position(s.duration) > 0.0));
        prop_assert!(s.vehicles.windows(2).all(|w| w[0].id < w[1].id));
        for v in &s.vehicles {
            prop_assert!(v.lane < lanes && v.class < t.classes.len());
            let (ts, xs) = knots(&v.trajectory);
            prop_assert!(ts.len() >= 2 && ts.len() == xs.len());
            prop_assert!(ts.windows(2).all(|w| w[1] > w[0]));
            prop_assert!(xs.windows(2).all(|w| w[1] >= w[0] - 1e-9));
            if t.config.window_start == WindowStart::Empty {
                let bumper = v.trajectory.position(0.0) + t.classes[v.class].front_overhang;
                prop_assert!(bumper <= -approach + 1e-9);
            }
        }
    }
}

/// With the optional keep-slow rule the lane use reaches a steady state within the default
/// upstream road: the lane shares of the window's vehicles are the same 1.5 km and 8 km after
/// the entry, and most trucks keep to the slow lane. (Without it the shares drift with the
/// length: docs/traffic.md §5.)
#[test]
fn keep_slow_rule_gives_steady_lane_shares() {
    let shares = |upstream_length: f64| {
        let cfg = TrafficConfig {
            keep_slow: 1.0,
            upstream_length,
            warmup: upstream_length / 22.5 * 1.5 + 100.0,
            ..TrafficConfig::default()
        };
        let t = cfg.validate().unwrap();
        let mut lanes = [0usize; 3];
        for i in 0..150 {
            for v in sample_window(&t, 30.0, 25.0, &mut rng(21, i)).unwrap().vehicles {
                lanes[v.lane] += 1;
            }
        }
        let total = lanes.iter().sum::<usize>() as f64;
        lanes.map(|n| n as f64 / total)
    };
    let (near, far) = (shares(1500.0), shares(8000.0));
    // About 500 vehicles per run: a share near 0.8 has a binomial standard error of 0.018, a
    // difference of two runs 0.025 (more with the correlation of vehicles in a window); 0.08
    // is about three of those. Measured: 0.82 / 0.17 / 0.005 and 0.83 / 0.16 / 0.004.
    for l in 0..3 {
        assert!((near[l] - far[l]).abs() < 0.08, "lane {l}: {near:?} vs {far:?}");
    }
    assert!(near[0] > 0.7, "{near:?}");
}

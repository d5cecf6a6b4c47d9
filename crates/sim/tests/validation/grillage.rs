//! The grillage deck against closed forms and invariants: one girder is the beam (frequencies
//! and Fryba's moving force to round-off), Courbon's rigid-section distribution, the first
//! torsional frequency of a girder, Maxwell–Betti reciprocity, static equilibrium, symmetry, and
//! convergence in elements and modes.

use daf_sim::bridge::BridgeConfig;
use daf_sim::coupling::{SolverOptions, simulate};
use daf_sim::error::{DeckParam, Param};
use daf_sim::integrate::Integrator;
use daf_sim::loads::MovingForce;
use daf_sim::response::daf_measures;
use daf_sim::{Deck, Grillage, GrillageParams, LateralPath, SmoothRoad, Trajectory, Vehicle};

/// One girder carrying the whole default section, torsion stiff enough that the torsional
/// modes lie above the bending modes compared.
fn one_girder(elements: usize) -> GrillageParams {
    GrillageParams {
        girders: 1,
        elements,
        girder_inertia: 2.9,
        girder_torsion: 50.0,
        width: 4.0,
        diaphragms: vec![],
        modes: 60,
        ..GrillageParams::default()
    }
}

/// The `count` lowest frequencies of the modes of `g` that bend without twisting (a centred
/// load excites only these): the modes whose twist components are at round-off.
fn bending_frequencies(g: &Grillage, count: usize) -> Vec<f64> {
    let p = g.params();
    (0..g.n_modes())
        .filter(|&m| {
            let twist: f64 = (0..=p.elements)
                .filter_map(|e| g.dof(0, e, 1))
                .map(|d| g.mode_row(d)[m].abs())
                .fold(0.0, f64::max);
            let bend: f64 = (0..=p.elements)
                .filter_map(|e| g.dof(0, e, 0))
                .map(|d| g.mode_row(d)[m].abs())
                .fold(0.0, f64::max);
            twist < 1e-9 * bend
        })
        .take(count)
        .map(|m| g.frequencies()[m])
        .collect()
}

#[test]
fn one_girder_has_the_beam_frequencies_to_round_off() {
    let g = one_girder(40).build().unwrap();
    let beam = BridgeConfig::default().build().unwrap();
    let f = bending_frequencies(&g, 8);
    assert_eq!(f.len(), 8);
    for (k, fk) in f.iter().enumerate() {
        let rel = fk / beam.frequencies()[k] - 1.0;
        assert!(rel.abs() < 1e-9, "mode {k}: {fk} vs {}", beam.frequencies()[k]);
    }
}

/// A moving force crossing one girder on its centreline gives the beam's history (Fryba's
/// problem, itself checked against the exact series in the bridge suite) to round-off, with
/// Newmark on the full system (the two models have the same bending matrices) and modally.
#[test]
fn one_girder_reproduces_the_beams_moving_force_history() {
    let beam = BridgeConfig::default().build().unwrap();
    let g = one_girder(40).build().unwrap();
    let run = |deck: &dyn Deck, integrator| {
        let v: Vec<Box<dyn Vehicle>> = vec![Box::new(MovingForce::new(
            1e5,
            Trajectory::Constant { speed: 25.0, entry_time: 0.0 },
            0,
        ))];
        let mut v = v;
        let opts = SolverOptions { dt: 1e-3, duration: 1.6, integrator, ..Default::default() };
        simulate(deck, &mut v, &SmoothRoad, &opts, &[0.5]).unwrap()
    };
    let a = run(&beam, Integrator::Newmark);
    let b = run(&g, Integrator::Newmark);
    // The grillage's outputs at 0.5: girder 1 then the section (the same girder).
    assert_eq!(b.dynamic_m.len(), 2);
    let peak = a.dynamic_m[0].iter().copied().fold(0.0, f64::max);
    for (x, y) in a.dynamic_m[0].iter().zip(&b.dynamic_m[0]) {
        assert!((x - y).abs() < 1e-9 * peak, "{x} vs {y}");
    }
    for (x, y) in a.static_m[0].iter().zip(&b.static_m[1]) {
        assert!((x - y).abs() < 1e-9 * peak, "{x} vs {y}");
    }
    // Modal with 10 bending modes of the beam and the girder's modes below 60: the torsional
    // modes are not excited by a centred load, so the DAF agrees closely.
    let am = daf_measures(&run(&beam, Integrator::Modal { modes: 10 }))[0];
    let bm = daf_measures(&run(&g, Integrator::Modal { modes: 60 }))[0];
    assert!((am.daf / bm.daf - 1.0).abs() < 1e-4, "{} vs {}", am.daf, bm.daf);
}

/// Courbon: transverse members rigid in bending and free in torsion, girders free in torsion:
/// the section stays straight and girder `i` carries `P (1/n + e y_i / Σ y_j²)`.
#[test]
fn rigid_transverse_members_give_courbons_distribution() {
    let p = GrillageParams {
        girder_torsion: 0.0,
        transverse_inertia: Some(1e4),
        transverse_torsion: Some(0.0),
        diaphragms: vec![],
        diaphragm_inertia: 0.0,
        diaphragm_torsion: 0.0,
        ..GrillageParams::default()
    };
    let g = p.build().unwrap();
    let (l, ei) = (p.span, p.youngs_modulus * p.girder_inertia);
    let ys = g.girders().to_vec();
    let sum_y2: f64 = ys.iter().map(|y| y * y).sum();
    for e in [0.0, 1.7, -3.9] {
        let force = 1e5;
        let u = g.static_solution(&[(l / 2.0, e, force)]);
        let one = force * l.powi(3) / (48.0 * ei);
        for (i, &y) in ys.iter().enumerate() {
            let share = 1.0 / ys.len() as f64 + e * y / sum_y2;
            let w = g.shape_at(l / 2.0, y).value(&u);
            assert!(
                (w / (share * one) - 1.0).abs() < 1e-5,
                "e {e} girder {}: {w} vs {}",
                i + 1,
                share * one
            );
        }
    }
}

/// One girder's first torsional frequency, twist held at the supports: `(1/2L) √(GJ/I_p)`;
/// linear torsion elements with consistent polar mass converge as h², 1.6e-4 at 40 elements.
#[test]
fn first_torsional_frequency_of_a_girder_is_the_closed_form() {
    let p = GrillageParams { girder_torsion: 0.02, ..one_girder(40) };
    let g = p.build().unwrap();
    let exact =
        1.0 / (2.0 * p.span) * (p.shear_modulus() * p.girder_torsion / p.polar_mass()).sqrt();
    let nearest = g
        .frequencies()
        .iter()
        .copied()
        .min_by(|a, b| (a - exact).abs().total_cmp(&(b - exact).abs()))
        .unwrap();
    let rel = nearest / exact - 1.0;
    assert!(rel.abs() < 5e-4 && rel > 0.0, "{nearest} vs {exact}: {rel:e}");
}

/// Maxwell–Betti: the deflection at A under a unit load at B equals that at B under a unit load
/// at A, for points between girders, on cantilevers and on node lines alike.
#[test]
fn static_response_is_reciprocal() {
    let g = GrillageParams::default().build().unwrap();
    let pts = [(7.3, -5.1), (15.0, 0.4), (22.2, 3.3), (3.75, 5.5), (11.1, -1.15)];
    for &(xa, ya) in &pts {
        let ua = g.static_solution(&[(xa, ya, 1.0)]);
        for &(xb, yb) in &pts {
            let ub = g.static_solution(&[(xb, yb, 1.0)]);
            let ab = g.shape_at(xa, ya).value(&ub);
            let ba = g.shape_at(xb, yb).value(&ua);
            assert!((ab - ba).abs() < 1e-12 * ab.abs().max(1e-12), "{ab} vs {ba}");
        }
    }
}

/// A load on the centreline deflects mirror-image girders equally; a load at `+e` gives the
/// mirror image of a load at `−e`.
#[test]
fn the_deck_is_symmetric() {
    let g = GrillageParams::default().build().unwrap();
    let ys = g.girders().to_vec();
    let n = ys.len();
    let u = g.static_solution(&[(11.0, 1.3, 1e5)]);
    let v = g.static_solution(&[(11.0, -1.3, 1e5)]);
    for j in 0..n {
        let a = g.shape_at(13.0, ys[j]).value(&u);
        let b = g.shape_at(13.0, ys[n - 1 - j]).value(&v);
        // Mirror images agree to the solve's rounding (the fill-reducing ordering is not
        // symmetric, so they are not bit-identical).
        assert!((a - b).abs() < 1e-10 * a.abs(), "{a} vs {b}");
    }
}

/// A rigid section shares a centred load equally: the deflections under the load at the
/// centreline equal those under equal shares placed on each girder.
#[test]
fn centred_load_on_rigid_section_matches_equal_shares() {
    let p = GrillageParams {
        transverse_inertia: Some(1e4),
        girder_torsion: 0.0,
        transverse_torsion: Some(0.0),
        diaphragms: vec![],
        ..GrillageParams::default()
    };
    let g = p.build().unwrap();
    let ys = g.girders().to_vec();
    let u = g.static_solution(&[(9.0, 0.0, 5e5)]);
    let shares: Vec<(f64, f64, f64)> =
        ys.iter().map(|&y| (9.0, y, 5e5 / ys.len() as f64)).collect();
    let v = g.static_solution(&shares);
    for &y in &ys {
        let (a, b) = (g.shape_at(20.0, y).value(&u), g.shape_at(20.0, y).value(&v));
        assert!((a / b - 1.0).abs() < 1e-5, "{a} vs {b}");
    }
}

/// Static equilibrium: across any section the girders' bending moments add up to the simply
/// supported total, whatever the loads' eccentricities, so at the nodes the mean of the girders'
/// deflections is the line beam's with the whole section's `EI`, to round-off.
#[test]
fn the_section_mean_is_the_beam() {
    let g = GrillageParams::default().build().unwrap();
    let beam = BridgeConfig::default().build().unwrap();
    let loads = [(3.3, -4.9, 7e4), (8.1, -3.1, 9e4), (12.6, 0.7, 1.2e5), (21.0, 4.4, 6e4)];
    let u = g.static_solution(&loads);
    let flat: Vec<(f64, f64)> = loads.iter().map(|&(x, _, p)| (x, p)).collect();
    for k in 1..8 {
        let x = 30.0 * k as f64 / 8.0;
        let mean = g.girders().iter().map(|&y| g.shape_at(x, y).value(&u)).sum::<f64>() / 5.0;
        let b = beam.static_deflection(x, &flat);
        assert!((mean / b - 1.0).abs() < 1e-9, "x {x}: {mean} vs {b}");
    }
}

/// Convergence in elements: the first six frequencies and the static deflection of the outer
/// girder under an eccentric midspan load change by less than 5e-4 and 1e-4 from 40 to 80
/// elements (the torsion-dominated modes converge as h² with linear torsion elements: 2.6e-4
/// observed, against 1e-8 for the pure bending mode).
#[test]
fn converges_in_elements() {
    let mut last: Option<(Vec<f64>, f64)> = None;
    for elements in [20, 40, 80] {
        let p = GrillageParams { elements, ..GrillageParams::default() };
        let g = p.build().unwrap();
        let u = g.static_solution(&[(15.0, 3.75, 1e5)]);
        let w = g.shape_at(15.0, g.girders()[4]).value(&u);
        let f: Vec<f64> = g.frequencies()[..6].to_vec();
        println!("{elements} elements: f {f:?}, outer girder {w:e} m");
        if let Some((f0, w0)) = &last {
            let df = f.iter().zip(f0).map(|(a, b)| (a / b - 1.0).abs()).fold(0.0, f64::max);
            let dw = (w / w0 - 1.0).abs();
            if elements == 80 {
                assert!(df < 5e-4 && dw < 1e-4, "40 → 80: df {df:e}, dw {dw:e}");
            }
        }
        last = Some((f, w));
    }
}

/// Convergence in modes: the DAF of a pair of forces crossing in the slow lane, at every girder
/// that the load reaches (static maximum ≥ 10 % of the largest) and at the section, against the
/// full system (Newmark): within 5e-4 from 30 modes (the built-in scenario's) on. Observed:
/// 1.1e-4 at 10 modes, 2.2e-4 at 40, 1.9e-5 at 120 (the mode-acceleration correction leaves
/// only the dynamic part of the truncated modes, small for moving forces); the study-level
/// convergence with rough roads and trucks is in docs/grillage.md.
#[test]
fn converges_in_modes_towards_the_full_system() {
    let g = GrillageParams { modes: 120, ..GrillageParams::default() }.build().unwrap();
    let run = |integrator| {
        let lateral = LateralPath::in_lane(0, -3.75);
        let mut v: Vec<Box<dyn Vehicle>> = (0..2)
            .map(|k| {
                let tr = Trajectory::Constant { speed: 22.0, entry_time: 0.2 * k as f64 };
                Box::new(MovingForce::new(1e5, tr, 0).with_lateral(lateral.clone()))
                    as Box<dyn Vehicle>
            })
            .collect();
        let opts = SolverOptions { dt: 1e-3, duration: 2.0, integrator, ..Default::default() };
        daf_measures(&simulate(&g, &mut v, &SmoothRoad, &opts, &[0.5]).unwrap())
    };
    let full = run(Integrator::Newmark);
    let s_top = full.iter().map(|m| m.s_max_m).fold(0.0, f64::max);
    for modes in [10, 30, 120] {
        let m = run(Integrator::Modal { modes });
        for (a, b) in m.iter().zip(&full) {
            let rel = (a.daf / b.daf - 1.0).abs();
            println!(
                "modes {modes} girder {:?}: DAF {} vs full {}: {rel:e}",
                a.girder, a.daf, b.daf
            );
            if modes >= 30 && b.s_max_m >= 0.1 * s_top {
                assert!(rel < 5e-4, "modes {modes} girder {:?}: {rel:e}", a.girder);
            }
        }
    }
}

/// A wheel off the deck's width is refused, naming the key.
#[test]
fn a_wheel_off_the_deck_is_refused() {
    let g = GrillageParams::default().build().unwrap();
    let tr = Trajectory::Constant { speed: 20.0, entry_time: 0.0 };
    let mut v: Vec<Box<dyn Vehicle>> =
        vec![Box::new(MovingForce::new(1e5, tr, 0).with_lateral(LateralPath::fixed(6.0)))];
    let opts = SolverOptions { dt: 1e-3, duration: 0.5, ..Default::default() };
    let e = simulate(&g, &mut v, &SmoothRoad, &opts, &[0.5]).unwrap_err();
    assert_eq!(e.param(), Some(&DeckParam::LaneCentres.into()), "{e}");
    assert!(e.to_string().contains("off the deck"), "{e}");
}

#[test]
fn invalid_grillage_values_name_their_parameter() {
    for (p, key) in [
        (GrillageParams { girders: 0, ..Default::default() }, DeckParam::Girders.into()),
        (
            GrillageParams { girder_spacing: 0.0, ..Default::default() },
            DeckParam::GirderSpacing.into(),
        ),
        (GrillageParams { width: 5.0, ..Default::default() }, DeckParam::Width.into()),
        (GrillageParams { diaphragms: vec![1.2], ..Default::default() }, Param::Diaphragm(0)),
        (
            GrillageParams { poisson_ratio: 0.7, ..Default::default() },
            DeckParam::PoissonRatio.into(),
        ),
    ] {
        let e = p.build().unwrap_err();
        assert_eq!(e.param(), Some(&key), "{key:?}: {e}");
    }
}

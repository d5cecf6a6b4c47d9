//! One crossing of a simply supported beam by a vehicle: Yang & Yau's (1997) benchmark, a
//! 25 m beam crossed at 100 km/h by a sprung mass (5750 kg on a 1.595 MN/m spring). They give
//! a maximum midspan deflection of 2.407 mm against 2.206 mm static.
//!
//! `cargo run --release -p daf-sim --example crossing`

use daf_sim::{BridgeConfig, SmoothRoad, SolverOptions, SprungMass, Trajectory, Vehicle};

fn main() -> Result<(), daf_sim::SimError> {
    let beam = BridgeConfig {
        span: 25.0,
        elements: 40,
        youngs_modulus: 2.87e9,
        inertia: 2.9,
        mass_per_length: 2303.0,
        damping_ratio: 0.0,
        supports: vec![],
    }
    .build()?;
    println!("first frequencies: {:.3?} Hz", &beam.frequencies()[..3]);

    let speed = 100.0 / 3.6;
    let path = Trajectory::Constant { speed, entry_time: 0.0 };
    let mut vehicles: Vec<Box<dyn Vehicle>> =
        vec![Box::new(SprungMass::new(5750.0, 1.595e6, 0.0, None, path, 0))];
    let opts = SolverOptions { dt: 1e-4, duration: 25.0 / speed, ..SolverOptions::default() };
    let r = daf_sim::simulate(&beam, &mut vehicles, &SmoothRoad, &opts, &[0.25, 0.5])?;
    for (m, f) in daf_sim::daf_measures(&r).iter().zip([0.25, 0.5]) {
        println!(
            "at {f} L: dynamic {:.4} mm, static {:.4} mm, DAF {:.4}",
            m.d_max_m * 1e3,
            m.s_max_m * 1e3,
            m.daf
        );
    }
    println!("{} steps", r.t_s.len());
    Ok(())
}

//! The physics validation suite: one test binary for the crate (link time on two cores), one
//! module per stage, each checked against closed forms, published benchmarks and invariants.

mod bridge;
mod dense;
mod grillage;
mod grillage_roll;
mod roughness;
mod screening;
mod simd;
mod traffic;
mod vehicles;
mod wim;

//! Random streams of a study.
//!
//! Every random number of sample `i` of class `c` comes from ChaCha8 streams keyed by the master
//! seed and `(c, i)` alone — one stream per component (traffic, fleet variation, roughness) — so a
//! sample is the same whatever the thread count, the shard count or the order in which samples run,
//! and adding draws to one component never shifts another's. Each fit gets its own MCMC seed from
//! the master seed and the fit's identity (class, location, measure).

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use sha2::{Digest, Sha256};

/// The random components of one sample; each gets its own stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// The traffic cellular automaton (arrivals, slowdowns, lane changes).
    Traffic,
    /// The per-sample variation of vehicle types (GVW, axle loads).
    Fleet,
    /// The random phases of the road profile.
    Roughness,
}

impl Component {
    fn tag(self) -> &'static str {
        match self {
            Component::Traffic => "traffic",
            Component::Fleet => "fleet",
            Component::Roughness => "roughness",
        }
    }
}

/// The first eight bytes (little endian) of the SHA-256 of `text`: a well-mixed 64-bit key.
fn key64(text: &str) -> u64 {
    let digest = Sha256::digest(text.as_bytes());
    let mut b = [0u8; 8];
    b.copy_from_slice(&digest.as_slice()[..8]);
    u64::from_le_bytes(b)
}

/// The generator of `component` for sample `index` of roughness class `class`.
///
/// Keyed by the class *label*, not its position in the scenario, so that running `["C"]` alone
/// reproduces class C of a `["A", "B", "C"]` study.
pub fn sample_rng(master: u64, class: &str, index: usize, component: Component) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(master);
    rng.set_stream(key64(&format!("daf/sample/{class}/{index}/{}", component.tag())));
    rng
}

/// The generator of `component` for day `day` of a screened study (the automaton, the gross
/// weights): one stream per day, so a day is the same whatever the shard that runs it.
pub fn day_rng(master: u64, day: usize, component: Component) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(master);
    rng.set_stream(key64(&format!("daf/day/{day}/{}", component.tag())));
    rng
}

/// The road of event number `event` of day `day` (its ordinal among the day's events) on
/// roughness class `class`.
pub fn event_rng(master: u64, class: &str, day: usize, event: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(master);
    rng.set_stream(key64(&format!("daf/event/{class}/{day}/{event}/roughness")));
    rng
}

/// The MCMC seed of the fit of `measure` at span fraction `fraction` for `class`.
pub fn fit_seed(master: u64, class: &str, fraction: f64, measure: &str) -> u64 {
    key64(&format!("daf/fit/{master}/{class}/{fraction}/{measure}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_distinct_and_repeatable() {
        let mut a = sample_rng(1, "A", 0, Component::Traffic);
        let mut a2 = sample_rng(1, "A", 0, Component::Traffic);
        let mut b = sample_rng(1, "A", 1, Component::Traffic);
        let mut c = sample_rng(1, "A", 0, Component::Fleet);
        let x: u64 = a.random();
        assert_eq!(x, a2.random::<u64>());
        assert_ne!(x, b.random::<u64>());
        assert_ne!(x, c.random::<u64>());
        assert_ne!(fit_seed(1, "A", 0.5, "daf"), fit_seed(1, "A", 0.5, "daf_n"));
        let mut other_master = sample_rng(2, "A", 0, Component::Traffic);
        assert_ne!(x, other_master.random::<u64>());
    }
}

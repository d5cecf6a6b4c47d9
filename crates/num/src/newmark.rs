//! Newmark's average-acceleration rule, shared by the bridge, the moving loads and the vehicles
//! of `daf-sim` so that its constants are written once.

/// Newmark's average-acceleration rule (γ = 1/2, β = 1/4) for a step `dt`: its constants and
/// the end-of-step rates from the end-of-step displacement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newmark {
    /// `4/dt²` (1/s²): the mass factor of the effective stiffness.
    pub c0: f64,
    /// `2/dt` (1/s): the damping factor.
    pub c1: f64,
    /// `4/dt` (1/s).
    pub c2: f64,
}

impl Newmark {
    /// The constants for step `dt` (s).
    #[inline]
    pub fn new(dt: f64) -> Self {
        Self { c0: 4.0 / (dt * dt), c1: 2.0 / dt, c2: 4.0 / dt }
    }

    /// End-of-step rate `v₁ = (2/dt)(u₁ − u₀) − v₀`.
    #[inline]
    pub fn velocity(&self, u1: f64, u0: f64, v0: f64) -> f64 {
        self.c1 * (u1 - u0) - v0
    }

    /// End-of-step acceleration `a₁ = (4/dt²)(u₁ − u₀) − (4/dt) v₀ − a₀`.
    #[inline]
    pub fn acceleration(&self, u1: f64, u0: f64, v0: f64, a0: f64) -> f64 {
        self.c0 * (u1 - u0) - self.c2 * v0 - a0
    }

    /// The committed state's share of the effective load, per unit mass: `c0 u + c2 v + a`.
    #[inline]
    pub fn inertia_history(&self, u: f64, v: f64, a: f64) -> f64 {
        self.c0 * u + self.c2 * v + a
    }

    /// The same per unit damping: `c1 u + v`.
    #[inline]
    pub fn damping_history(&self, u: f64, v: f64) -> f64 {
        self.c1 * u + v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_fall_is_integrated_exactly() {
        // Constant acceleration g from rest: the average-acceleration rule is exact for a
        // quadratic displacement, u = g t²/2, v = g t.
        let (g, dt) = (9.81, 0.01);
        let rule = Newmark::new(dt);
        let (mut u, mut v, mut a) = (0.0, 0.0, g);
        for k in 1..=100 {
            let t = k as f64 * dt;
            let u1 = 0.5 * g * t * t;
            let v1 = rule.velocity(u1, u, v);
            let a1 = rule.acceleration(u1, u, v, a);
            (u, v, a) = (u1, v1, a1);
            assert!((v - g * t).abs() < 1e-9 * g * t, "v at {t}");
            assert!((a - g).abs() < 1e-6 * g, "a at {t}");
        }
    }
}

//! Exact static influence lines of a deck's outputs along wheel tracks, for the screening.
//!
//! Along a line of constant `y` every interpolation weight of the deck is a cubic in the
//! element coordinate (Hermite bending, linear twist), so each output's influence line is a
//! piecewise cubic with breaks at the node lines. A track stores, per element, the cubic of
//! every output in Newton form on ξ = 0, ⅓, ⅔, 1 (as the coupled solver does), and the largest
//! value each output's line reaches anywhere along the track (the screening's bound).

use crate::Deck;
use crate::deck::Probe;

/// The outputs of a deck at a set of locations, in the coupled solver's order: per location,
/// every girder then the section (their mean); a line beam's section alone.
pub struct StaticLines {
    span: f64,
    /// Per location × girder (or the beam's section): the probe's influence vector `K⁻¹cᵀ`,
    /// laid out `il[dof * probes + probe]`.
    il: Vec<f64>,
    probes: usize,
    girders: usize,
    outputs: usize,
    /// Elements along the span: (start, length).
    elements: Vec<(f64, f64)>,
    tracks: Vec<Track>,
}

/// One wheel track's piecewise cubics: `coef[(elem * 4 + term) * outputs + output]`.
struct Track {
    y: f64,
    coef: Vec<f64>,
    max: Vec<f64>,
    /// Each output's largest value over runs of `2^level` elements from each element (a
    /// sparse table): `runs[level][elem * outputs + output]`, level 0 the elements themselves.
    /// The largest value over any run of elements is then the larger of two entries.
    runs: Vec<Vec<f64>>,
}

impl StaticLines {
    /// The lines of `deck`'s outputs at `fractions` of its length.
    pub fn new(deck: &dyn Deck, fractions: &[f64]) -> Self {
        let span = deck.length();
        let girders = deck.girders().to_vec();
        let mut probes = Vec::new();
        for &f in fractions {
            let x = f * span;
            if girders.is_empty() {
                probes.push(Probe::combine(&[(deck.shape_at(x, 0.0), 1.0)]));
            } else {
                for &y in &girders {
                    probes.push(Probe::combine(&[(deck.shape_at(x, y), 1.0)]));
                }
            }
        }
        let np = probes.len();
        let mut il = vec![0.0; deck.n_dofs() * np];
        for (p, probe) in probes.iter().enumerate() {
            for (d, v) in deck.influence(probe).into_iter().enumerate() {
                il[d * np + p] = v;
            }
        }
        let mut elements = Vec::new();
        let mut x = 0.0;
        loop {
            let (e, x0, h) = deck.element_at(x);
            debug_assert_eq!(e, elements.len(), "elements are numbered along the span");
            elements.push((x0, h));
            if x0 + h >= span * (1.0 - 1e-12) {
                break;
            }
            x = x0 + 0.5 * h + 0.5 * h * (1.0 + 1e-9);
        }
        let outputs = if girders.is_empty() { np } else { np + fractions.len() };
        Self { span, il, probes: np, girders: girders.len(), outputs, elements, tracks: Vec::new() }
    }

    /// Number of outputs (the coupled solver's `outputs()` for the same fractions).
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The track at lateral position `y` (m), built on first use; its index.
    pub fn track(&mut self, deck: &dyn Deck, y: f64) -> usize {
        if let Some(i) = self.tracks.iter().position(|t| t.y == y) {
            return i;
        }
        let (np, no, ng) = (self.probes, self.outputs, self.girders);
        let ne = self.elements.len();
        let mut coef = vec![0.0; ne * 4 * no];
        let mut f = vec![0.0; 4 * np];
        let mut g = vec![0.0; 4 * no];
        for (e, &(x0, h)) in self.elements.iter().enumerate() {
            f.fill(0.0);
            for q in 0..4 {
                let sh = deck.shape_at(x0 + h * q as f64 / 3.0, y);
                let fq = &mut f[q * np..(q + 1) * np];
                for a in 0..sh.len {
                    let row = &self.il[sh.dofs[a] * np..(sh.dofs[a] + 1) * np];
                    for (v, r) in fq.iter_mut().zip(row) {
                        *v += sh.n[a] * r;
                    }
                }
            }
            // The outputs at the four points: probes as they are on a beam; on a grillage
            // each location's girders then their mean.
            for q in 0..4 {
                let (fq, gq) = (&f[q * np..(q + 1) * np], &mut g[q * no..(q + 1) * no]);
                if ng == 0 {
                    gq.copy_from_slice(fq);
                } else {
                    for (loc, chunk) in fq.chunks_exact(ng).enumerate() {
                        let o = loc * (ng + 1);
                        gq[o..o + ng].copy_from_slice(chunk);
                        gq[o + ng] = chunk.iter().sum::<f64>() / ng as f64;
                    }
                }
            }
            let base = e * 4 * no;
            for k in 0..no {
                let (f0, f1, f2, f3) = (g[k], g[no + k], g[2 * no + k], g[3 * no + k]);
                coef[base + k] = f0;
                coef[base + no + k] = f1 - f0;
                coef[base + 2 * no + k] = (f2 - 2.0 * f1 + f0) / 2.0;
                coef[base + 3 * no + k] = (f3 - 3.0 * f2 + 3.0 * f1 - f0) / 6.0;
            }
        }
        let mut emax = vec![0.0; ne * no];
        for e in 0..ne {
            for k in 0..no {
                let c = |t: usize| coef[(e * 4 + t) * no + k];
                emax[e * no + k] = cubic_max(c(0), c(1), c(2), c(3));
            }
        }
        let max = (0..no).map(|k| (0..ne).map(|e| emax[e * no + k]).fold(0.0, f64::max)).collect();
        let mut runs = vec![emax];
        let mut len = 1;
        while 2 * len <= ne {
            let prev = runs.last().expect("level 0");
            let next: Vec<f64> =
                (0..(ne + 1 - 2 * len) * no).map(|i| prev[i].max(prev[i + len * no])).collect();
            runs.push(next);
            len *= 2;
        }
        self.tracks.push(Track { y, coef, max, runs });
        self.tracks.len() - 1
    }

    /// The largest value of each output's line along `track` (never below 0: off the deck a
    /// wheel gives nothing), with a relative margin for round-off so that it bounds.
    pub fn max(&self, track: usize) -> &[f64] {
        &self.tracks[track].max
    }

    /// Add `load` (N) at `x` (m) on `track` to every output: `out[o] += load · line_o(x)`.
    /// Off the span nothing is added.
    #[inline]
    pub fn add(&self, track: usize, x: f64, load: f64, out: &mut [f64]) {
        let Some((s, c)) = self.cubic_at(track, x) else { return };
        let no = self.outputs;
        let (s1, s2) = (s - 1.0, s - 2.0);
        let (a0, rest) = c.split_at(no);
        let (a1, rest) = rest.split_at(no);
        let (a2, a3) = rest.split_at(no);
        for k in 0..no {
            out[k] += load * (a0[k] + s * (a1[k] + s1 * (a2[k] + s2 * a3[k])));
        }
    }

    /// For a wheel of `load` N sweeping `[x0, x1]` (m) on `track`: add to `bound[k]`, for each
    /// output `k` of `outputs`, `load` times the largest value of its line over the elements the
    /// sweep touches (never below 0: off the span nothing).
    pub fn add_bound(
        &self,
        track: usize,
        x0: f64,
        x1: f64,
        load: f64,
        outputs: &[usize],
        bound: &mut [f64],
    ) {
        let (lo, hi) = (x0.max(0.0), x1.min(self.span));
        // A wheel standing still (lo = hi) still loads its element: its bound is that
        // element's, not nothing (a vehicle halted on the deck beside a moving one).
        if lo > hi || lo.is_nan() || hi.is_nan() {
            return;
        }
        let (e0, e1) = (self.element(lo), self.element(hi));
        let no = self.outputs;
        // The run e0 ..= e1 as two overlapping runs of 2^level elements (max is exact, so
        // the overlap changes nothing).
        let level = (usize::BITS - 1 - (e1 - e0 + 1).leading_zeros()) as usize;
        let table = &self.tracks[track].runs[level];
        let (a, b) = (e0 * no, (e1 + 1 - (1 << level)) * no);
        for &k in outputs {
            let m = table[a + k].max(table[b + k]).max(0.0);
            bound[k] += load * m;
        }
    }

    /// [`StaticLines::add`] for the outputs `outputs` alone.
    #[inline]
    pub fn add_some(&self, track: usize, x: f64, load: f64, outputs: &[usize], out: &mut [f64]) {
        let Some((s, c)) = self.cubic_at(track, x) else { return };
        let no = self.outputs;
        let (s1, s2) = (s - 1.0, s - 2.0);
        for &k in outputs {
            let (a0, a1, a2, a3) = (c[k], c[no + k], c[2 * no + k], c[3 * no + k]);
            out[k] += load * (a0 + s * (a1 + s1 * (a2 + s2 * a3)));
        }
    }

    /// Where `x` falls on `track`: the Newton coordinate `s ∈ [0, 3]` in its element and the
    /// element's coefficients (`a0…a3`, each a run of `outputs`); `None` off the span.
    #[inline]
    fn cubic_at(&self, track: usize, x: f64) -> Option<(f64, &[f64])> {
        if !(x > 0.0 && x < self.span) {
            return None;
        }
        let e = self.element(x);
        let (x0, h) = self.elements[e];
        let no = self.outputs;
        let s = 3.0 * ((x - x0) / h).clamp(0.0, 1.0);
        Some((s, &self.tracks[track].coef[e * 4 * no..(e + 1) * 4 * no]))
    }

    /// The element holding `x` (by bisection on the starts).
    #[inline]
    fn element(&self, x: f64) -> usize {
        self.elements.partition_point(|&(x0, _)| x0 <= x).saturating_sub(1)
    }
}

/// Largest value on `s ∈ [0, 3]` of the Newton-form cubic `a0 + s(a1 + (s−1)(a2 + (s−2)a3))`
/// (at an end or a stationary point), raised by a relative 1e-9 and never below 0.
fn cubic_max(a0: f64, a1: f64, a2: f64, a3: f64) -> f64 {
    let p = |s: f64| a0 + s * (a1 + (s - 1.0) * (a2 + (s - 2.0) * a3));
    // Power form: a0 + c1 s + c2 s² + a3 s³; p' = c1 + 2 c2 s + 3 a3 s².
    let (c1, c2) = (a1 - a2 + 2.0 * a3, a2 - 3.0 * a3);
    let mut best = p(0.0).max(p(3.0));
    let (qa, qb, qc) = (3.0 * a3, 2.0 * c2, c1);
    let mut roots = [f64::NAN; 2];
    if qa.abs() > 1e-300 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let r = disc.sqrt();
            roots = [(-qb + r) / (2.0 * qa), (-qb - r) / (2.0 * qa)];
        }
    } else if qb.abs() > 1e-300 {
        roots[0] = -qc / qb;
    }
    for s in roots {
        if (0.0..=3.0).contains(&s) {
            best = best.max(p(s));
        }
    }
    (best + 1e-9 * best.abs()).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wheel_standing_still_is_bounded_by_its_element() {
        // Five girders: every output's bound over a zero-length sweep at x must be at least
        // the line's value at x (it was 0 when the sweep's length was 0).
        let deck =
            crate::grillage::GrillageParams { modes: 4, ..Default::default() }.build().unwrap();
        let mut lines = StaticLines::new(&deck, &[0.25, 0.5]);
        let t = lines.track(&deck, 1.0);
        let all: Vec<usize> = (0..lines.outputs()).collect();
        for x in [0.3, 7.5, 15.0, 22.1, 29.9] {
            let mut value = vec![0.0; lines.outputs()];
            lines.add(t, x, 1.0, &mut value);
            let mut bound = vec![0.0; lines.outputs()];
            lines.add_bound(t, x, x, 1.0, &all, &mut bound);
            for k in 0..lines.outputs() {
                assert!(bound[k] >= value[k] && bound[k] > 0.0, "x {x} output {k}: {bound:?}");
            }
        }
    }

    #[test]
    fn cubic_max_finds_the_interior_peak() {
        // p(s) = 1 − (s − 1.5)² = −1.25 + 3s − s²: a0 = −1.25, a1 = 2, a2 = −1, a3 = 0.
        let m = cubic_max(-1.25, 2.0, -1.0, 0.0);
        assert!((m - 1.0).abs() < 1e-8, "{m}");
        // A line falling from 2 to −1: the start.
        let m = cubic_max(2.0, -1.0, 0.0, 0.0);
        assert!((m - 2.0).abs() < 1e-8, "{m}");
    }
}

//! The cellular automaton itself: lanes of cells, multi-cell vehicles, symmetric STCA lane
//! changes and the Nagel–Schreckenberg update, all in parallel (every decision of a step is
//! taken on the state at its start).
//!
//! Random numbers are drawn in a fixed order (vehicles in order of entry, a fixed count per
//! vehicle and step), so a run is a pure function of its initial state and its generator.

use rand::{Rng, RngExt};

/// A vehicle in the automaton.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CaVehicle {
    /// Unique within a run, increasing in order of entry.
    pub id: u64,
    /// Index of its class in the caller's mix.
    pub class: usize,
    /// Cells covered (≥ 1); the vehicle covers `front - cells + 1 ..= front`.
    pub cells: u32,
    /// Lane, 0 the slow lane.
    pub lane: usize,
    /// Cell of its front (on a ring, `0 .. cells`).
    pub front: usize,
    /// Cells travelled since it entered plus its entry cell: never wraps, so positions between
    /// updates are continuous even on a ring.
    pub odometer: u64,
    /// Speed, cells per step.
    pub speed: u32,
}

/// No lane chosen.
const STAY: usize = usize::MAX;
/// Two lane-changers claim the same cell.
const CONFLICT: u32 = u32::MAX;

/// Wrap a cell onto a road of `cells` cells: modulo on a ring, `None` off an open road.
#[inline]
fn wrap(cells: usize, ring: bool, cell: i64) -> Option<usize> {
    let n = cells as i64;
    if ring {
        // Callers stay within a few vehicle lengths of the road: one fold (no division)
        // suffices, with the division kept for anything farther.
        let c = if cell < 0 {
            cell + n
        } else if cell >= n {
            cell - n
        } else {
            cell
        };
        Some(if (0..n).contains(&c) { c as usize } else { cell.rem_euclid(n) as usize })
    } else if (0..n).contains(&cell) {
        Some(cell as usize)
    } else {
        None
    }
}

/// The cells on a road of `cells` cells covered by a vehicle of `len` cells with its front in
/// `front`, front first (on an open road, only those on the road).
#[inline]
fn covered(cells: usize, ring: bool, front: usize, len: u32) -> impl Iterator<Item = usize> {
    (0..i64::from(len)).filter_map(move |k| wrap(cells, ring, front as i64 - k))
}

/// Cells read or written at once as one little-endian word.
const WORD: usize = 8;
/// A 1 in every byte of a word.
const ONES: u64 = 0x0101_0101_0101_0101;

/// The word of cells `i .. i + 8` of an occupancy row (cell `i` its lowest byte).
#[inline]
fn word(row: &[u8], i: usize) -> u64 {
    u64::from_le_bytes(row[i..i + WORD].try_into().expect("eight cells"))
}

/// The lowest `len` (1 to 8) bytes of a word set.
#[inline]
fn low_bytes(len: usize) -> u64 {
    u64::MAX >> (8 * (WORD - len))
}

/// The automaton: lanes of `cells` cells, open (vehicles leave past the last cell) or a ring.
///
/// Occupancy is kept per lane as a row of bytes padded with `pad` cells on each side, so that
/// every look-up of a step (at most a vehicle and two updates' travel off its cells) is a
/// plain index: on an open road the padding is always empty (off the road no one blocks), on
/// a ring it mirrors the cells across the seam. Only the cells of vehicles that move or change
/// lane are rewritten in an update.
#[derive(Clone, Debug)]
pub struct Automaton {
    cells: usize,
    ring: bool,
    max_speed: Vec<u32>,
    slowdown: f64,
    lane_change: f64,
    /// Probability of the optional keep-slow-lane move (0: symmetric rules only).
    keep_slow: f64,
    /// Cells where lane changes are not allowed (the bridge and its approach).
    frozen: Vec<bool>,
    vehicles: Vec<CaVehicle>,
    /// Padding of each occupancy row, cells before cell 0 and after the last.
    pad: usize,
    /// Longest vehicle inserted so far, cells (the padding is sized for it).
    longest: u32,
    /// `lane * (cells + 2 pad) + pad + cell` → 1 if a vehicle covers that cell, else 0.
    occupancy: Vec<u8>,
    /// Frozen cells before each padded position (`frozen_before[pad + cell]`, one more entry
    /// than a row): whether a vehicle covers a frozen cell is one subtraction.
    frozen_before: Vec<u32>,
    claims: Vec<u32>,
    target: Vec<usize>,
    slow_draw: Vec<f64>,
    /// Per vehicle, its speed for this update (first as if no one changed lane).
    speed: Vec<u32>,
    next_id: u64,
    lane_changes: u64,
    exited: u64,
}

/// What one update did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepReport {
    /// Sum of the vehicles' speeds in this update, cells (the flow through the whole road).
    pub moved: u64,
    /// Lane changes made.
    pub lane_changes: u64,
    /// Vehicles that left an open road.
    pub exited: u64,
}

impl Automaton {
    /// An empty road of `cells` cells per lane with one maximum speed (cells per step) per lane,
    /// slowdown probability `slowdown` and lane-change probability `lane_change`.
    pub fn new(
        cells: usize,
        ring: bool,
        max_speed: &[u32],
        slowdown: f64,
        lane_change: f64,
    ) -> Self {
        let lanes = max_speed.len();
        assert!(lanes >= 1 && cells >= 1, "an automaton needs a lane and a cell");
        let mut ca = Self {
            cells,
            ring,
            max_speed: max_speed.to_vec(),
            slowdown,
            lane_change,
            keep_slow: 0.0,
            frozen: vec![false; cells],
            vehicles: Vec::new(),
            pad: 0,
            longest: 1,
            occupancy: Vec::new(),
            frozen_before: Vec::new(),
            claims: vec![0; lanes * cells],
            target: Vec::new(),
            slow_draw: Vec::new(),
            speed: Vec::new(),
            next_id: 0,
            lane_changes: 0,
            exited: 0,
        };
        ca.layout();
        ca
    }

    /// Switch on the keep-slow-lane rule: each update, a vehicle that is not blocked moves back
    /// to its slower neighbour (lane − 1) with probability `keep_slow` when it would not be
    /// blocked there and the safety gap behind is free. 0 (the default) keeps the paper's
    /// symmetric rules.
    pub fn set_keep_slow(&mut self, keep_slow: f64) {
        self.keep_slow = keep_slow;
    }

    /// Forbid lane changes to any vehicle that covers one of the given cells.
    pub fn freeze_cells(&mut self, cells: impl IntoIterator<Item = usize>) {
        for c in cells {
            if c < self.cells {
                self.frozen[c] = true;
            }
        }
        self.count_frozen();
    }

    /// Cells per lane.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Number of lanes.
    pub fn lanes(&self) -> usize {
        self.max_speed.len()
    }

    /// Maximum speed of a lane, cells per step.
    pub fn max_speed(&self, lane: usize) -> u32 {
        self.max_speed[lane]
    }

    /// The vehicles, in order of entry.
    pub fn vehicles(&self) -> &[CaVehicle] {
        &self.vehicles
    }

    /// Lane changes so far.
    pub fn lane_changes(&self) -> u64 {
        self.lane_changes
    }

    /// Vehicles that have left an open road so far.
    pub fn exited(&self) -> u64 {
        self.exited
    }

    /// Vehicles that have entered so far.
    pub fn entered(&self) -> u64 {
        self.next_id
    }

    /// Cells of an occupancy row, padding included.
    #[inline]
    fn stride(&self) -> usize {
        self.cells + 2 * self.pad
    }

    /// Size the padding for the longest vehicle and the fastest lane, and rebuild the
    /// occupancy and the frozen counts. Every look-up stays within `pad` cells of the road: a
    /// vehicle's rear is at most `longest` cells behind its front, which on an open road is at
    /// most `longest` cells past the end, and the gaps look at most a top speed farther.
    fn layout(&mut self) {
        let vmax = self.max_speed.iter().copied().max().unwrap_or(1) as usize;
        // Eight more cells than the look-ups need: a word of eight cells read or written at any
        // looked-up cell stays within the row.
        self.pad = self.longest as usize + 2 * vmax + 2 + WORD;
        self.occupancy = vec![0; self.lanes() * self.stride()];
        for i in 0..self.vehicles.len() {
            let v = &self.vehicles[i];
            let (lane, rear, front) = (v.lane, Self::rear(v), v.front as i64);
            self.paint(lane, rear, front, 1);
        }
        self.count_frozen();
    }

    /// Recount [`Automaton::frozen_before`] (padding mirrored on a ring, free on an open road).
    fn count_frozen(&mut self) {
        let (n, pad) = (self.cells as i64, self.pad as i64);
        self.frozen_before.clear();
        self.frozen_before.push(0);
        let mut count = 0;
        for i in -pad..n + pad {
            if let Some(c) = self.wrap(i)
                && self.frozen[c]
            {
                count += 1;
            }
            self.frozen_before.push(count);
        }
    }

    /// Mark cells `rear ..= front` of `lane` as occupied (`value` 1) or free (0): on an open
    /// road only those on the road, on a ring every image of each cell in the padded row.
    fn paint(&mut self, lane: usize, rear: i64, front: i64, value: u8) {
        let (n, pad) = (self.cells as i64, self.pad as i64);
        let stride = self.stride();
        let row = &mut self.occupancy[lane * stride..(lane + 1) * stride];
        if self.ring {
            for cell in rear..=front {
                let mut j = wrap(n as usize, true, cell).expect("a ring wraps") as i64;
                while j - n >= -pad {
                    j -= n;
                }
                while j < n + pad {
                    row[(j + pad) as usize] = value;
                    j += n;
                }
            }
        } else {
            let (lo, hi) = (rear.max(0), front.min(n - 1));
            if lo <= hi {
                let (start, len) = ((lo + pad) as usize, (hi - lo + 1) as usize);
                if len <= WORD {
                    // A vehicle's few cells in one read-modify-write of a word.
                    let w = word(row, start);
                    let mask = low_bytes(len);
                    let w = if value != 0 { w | (mask & ONES) } else { w & !mask };
                    row[start..start + WORD].copy_from_slice(&w.to_le_bytes());
                } else {
                    row[start..start + len].fill(value);
                }
            }
        }
    }

    /// The occupancy row of `lane` and the padded index of cell `cell` (which may lie up to
    /// `pad` cells off the road).
    #[inline]
    fn row(&self, lane: usize, cell: i64) -> (&[u8], usize) {
        let s = self.stride();
        (&self.occupancy[lane * s..(lane + 1) * s], (cell + self.pad as i64) as usize)
    }

    /// Wrap a cell onto the road (ring) or `None` off it (open).
    #[inline]
    fn wrap(&self, cell: i64) -> Option<usize> {
        wrap(self.cells, self.ring, cell)
    }

    /// Empty cells ahead of `front` in `lane`, counting at most `limit`.
    #[inline]
    fn gap_ahead(&self, lane: usize, front: usize, limit: u32) -> u32 {
        let (row, i) = self.row(lane, front as i64 + 1);
        if limit as usize <= WORD {
            // Cells are 0 or 1: the first occupied one is the lowest set byte of the word.
            (word(row, i).trailing_zeros() / 8).min(limit)
        } else {
            let ahead = &row[i..i + limit as usize];
            ahead.iter().position(|&o| o != 0).map_or(limit, |g| g as u32)
        }
    }

    /// Empty cells behind `rear` in `lane`, counting at most `limit`.
    #[inline]
    fn gap_behind(&self, lane: usize, rear: i64, limit: u32) -> u32 {
        let (row, i) = self.row(lane, rear);
        if limit as usize <= WORD {
            // The eight cells just behind: the nearest occupied one is the highest set byte.
            (word(row, i - WORD).leading_zeros() / 8).min(limit)
        } else {
            let behind = &row[i - limit as usize..i];
            behind.iter().rev().position(|&o| o != 0).map_or(limit, |g| g as u32)
        }
    }

    /// True if cells `rear ..= front` of `lane` are all empty.
    #[inline]
    fn span_free(&self, lane: usize, rear: i64, front: usize) -> bool {
        let (row, i) = self.row(lane, rear);
        let len = (front as i64 - rear) as usize + 1;
        if len <= WORD {
            word(row, i) & low_bytes(len) == 0
        } else {
            row[i..i + len].iter().all(|&o| o == 0)
        }
    }

    /// Rear cell (may be negative on an open road for a vehicle still entering, or wrap on a
    /// ring: look-ups go through the padded rows).
    fn rear(v: &CaVehicle) -> i64 {
        v.front as i64 - v.cells as i64 + 1
    }

    /// The cells vehicle `v` covers in its lane.
    fn covered(&self, v: &CaVehicle) -> impl Iterator<Item = usize> + use<> {
        covered(self.cells, self.ring, v.front, v.cells)
    }

    /// Place a vehicle with its front at `front` if its cells are free; returns its id.
    /// `speed` is capped by the lane's maximum and by the gap ahead, so that a vehicle never
    /// starts faster than it could safely go.
    pub fn insert(
        &mut self,
        lane: usize,
        front: usize,
        cells: u32,
        speed: u32,
        class: usize,
    ) -> Option<u64> {
        assert!(lane < self.lanes() && cells >= 1);
        if front >= self.cells || (self.ring && cells as usize > self.cells) {
            return None;
        }
        let rear = front as i64 - cells as i64 + 1;
        if !self.ring && rear < 0 {
            return None;
        }
        if cells > self.longest {
            self.longest = cells;
            self.layout();
        }
        if !self.span_free(lane, rear, front) {
            return None;
        }
        let cap = self.max_speed[lane];
        let speed = speed.min(cap).min(self.gap_ahead(lane, front, cap));
        let id = self.next_id;
        self.next_id += 1;
        self.vehicles.push(CaVehicle {
            id,
            class,
            cells,
            lane,
            front,
            odometer: front as u64,
            speed,
        });
        self.paint(lane, rear, front as i64, 1);
        Some(id)
    }

    /// Whether a vehicle covers a cell where lane changes are forbidden.
    #[inline]
    fn is_frozen(&self, v: &CaVehicle) -> bool {
        let pad = self.pad as i64;
        let hi = (v.front as i64 + 1 + pad) as usize;
        let lo = (Self::rear(v) + pad) as usize;
        self.frozen_before[hi] > self.frozen_before[lo]
    }

    /// The lane vehicle `i`, blocked in its own lane (`own_next` empty cells ahead there, less
    /// than it wants), wants and may take, or [`STAY`]. `tie` breaks an exact tie between the
    /// two neighbours of a middle lane.
    fn choose_lane(&self, i: usize, own_next: u32, tie: f64) -> usize {
        let v = &self.vehicles[i];
        let rear = Self::rear(v);
        let mut best = STAY;
        let mut best_next = own_next;
        let candidates = [v.lane.checked_sub(1), Some(v.lane + 1).filter(|&l| l < self.lanes())];
        for t in candidates.into_iter().flatten() {
            let t_max = self.max_speed[t];
            if !self.span_free(t, rear, v.front) {
                continue;
            }
            // Safety: the follower there, even at the lane's top speed, cannot reach us.
            if self.gap_behind(t, rear, t_max) < t_max {
                continue;
            }
            // Advantage: the speed reachable next step there exceeds the one in our lane.
            let next = self.gap_ahead(t, v.front, (v.speed + 1).min(t_max));
            if next <= own_next {
                continue;
            }
            let better = if best == STAY || next > best_next {
                true
            } else if next < best_next {
                false
            } else {
                // Equal prospects on both sides (`t` is the upper neighbour, `best` the lower):
                // a fair coin. Heads takes the neighbour with the higher vmax, so that mirrored
                // lanes make mirrored choices with the same draws; between equal limits, heads
                // takes the upper lane.
                (tie >= 0.5) == (t_max >= self.max_speed[best])
            };
            if better {
                best = t;
                best_next = next;
            }
        }
        best
    }

    /// The slower neighbour lane if vehicle `i`, not blocked in its own lane and not on a
    /// frozen cell, may return there under the keep-slow rule, else [`STAY`].
    fn return_lane(&self, i: usize) -> usize {
        let v = &self.vehicles[i];
        let t = v.lane - 1;
        let t_max = self.max_speed[t];
        let rear = Self::rear(v);
        let want = (v.speed + 1).min(t_max);
        if self.span_free(t, rear, v.front)
            && self.gap_behind(t, rear, t_max) >= t_max
            && self.gap_ahead(t, v.front, want) >= want
        {
            t
        } else {
            STAY
        }
    }

    /// One update of every vehicle: lane changes, then Nagel–Schreckenberg, then motion.
    pub fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) -> StepReport {
        let n = self.vehicles.len();
        let lanes = self.lanes();
        self.target.clear();
        self.slow_draw.clear();
        self.speed.clear();
        // Draws in a fixed order and number per vehicle: (change, tie) when there are several
        // lanes, a keep-slow draw when that rule is on, then the slowdown draw. The decisions
        // depend on the draws only through comparisons, so work whose outcome a draw already
        // settles is skipped (the draws themselves never are).
        for i in 0..n {
            let v = &self.vehicles[i];
            let desired = (v.speed + 1).min(self.max_speed[v.lane]);
            let own_next = self.gap_ahead(v.lane, v.front, desired);
            let mut target = STAY;
            if lanes > 1 {
                let change: f64 = rng.random();
                let tie: f64 = rng.random();
                let back: f64 = if self.keep_slow > 0.0 { rng.random() } else { 1.0 };
                let blocked = own_next < desired;
                // Incentive to change: blocked in its own lane (and not on a frozen cell).
                if self.lane_change > 0.0
                    && blocked
                    && change < self.lane_change
                    && !self.is_frozen(v)
                {
                    target = self.choose_lane(i, own_next, tie);
                }
                if target == STAY
                    && back < self.keep_slow
                    && !blocked
                    && v.lane > 0
                    && !self.is_frozen(v)
                {
                    target = self.return_lane(i);
                }
            }
            self.target.push(target);
            let slow: f64 = rng.random();
            self.slow_draw.push(slow);
            // Nagel–Schreckenberg as if no one changes lane (redone below if someone does).
            let mut speed = desired.min(own_next);
            if speed > 0 && slow < self.slowdown {
                speed -= 1;
            }
            self.speed.push(speed);
        }
        let changes = if lanes > 1 && self.target.iter().any(|&t| t != STAY) {
            self.apply_lane_changes()
        } else {
            0
        };
        if changes > 0 {
            // Nagel–Schreckenberg on the state after the lane changes, all vehicles at once.
            for i in 0..n {
                let v = &self.vehicles[i];
                let vmax = self.max_speed[v.lane];
                let mut speed = (v.speed + 1).min(vmax);
                speed = speed.min(self.gap_ahead(v.lane, v.front, speed));
                if speed > 0 && self.slow_draw[i] < self.slowdown {
                    speed -= 1;
                }
                self.speed[i] = speed;
            }
        }
        // Free the cells of the vehicles that move, then move them and mark their new cells
        // (all frees first: a vehicle may move into cells another one leaves).
        for i in 0..n {
            if self.speed[i] > 0 {
                let v = &self.vehicles[i];
                let (lane, rear, front) = (v.lane, Self::rear(v), v.front as i64);
                self.paint(lane, rear, front, 0);
            }
        }
        let mut moved = 0;
        for i in 0..n {
            let s = self.speed[i];
            let v = &mut self.vehicles[i];
            v.speed = s;
            if s == 0 {
                continue;
            }
            v.odometer += u64::from(s);
            v.front += s as usize;
            // A vehicle moves less than a lap per update: a subtraction wraps it.
            if self.ring && v.front >= self.cells {
                v.front -= self.cells;
            }
            moved += u64::from(s);
            let (lane, rear, front) = (v.lane, Self::rear(v), v.front as i64);
            self.paint(lane, rear, front, 1);
        }
        let mut exited = 0;
        if !self.ring {
            // Those gone past the end cover no cell of the road: nothing to free.
            let cells = self.cells as i64;
            let before = self.vehicles.len();
            self.vehicles.retain(|v| Self::rear(v) < cells);
            exited = (before - self.vehicles.len()) as u64;
            self.exited += exited;
        }
        StepReport { moved, lane_changes: changes, exited }
    }

    /// Carry out the chosen lane changes, refusing both of any two that claim the same cell
    /// (vehicles from either side of a middle lane): the refusal treats both directions alike.
    fn apply_lane_changes(&mut self) -> u64 {
        let cells = self.cells;
        for (i, v) in self.vehicles.iter().enumerate() {
            let t = self.target[i];
            if t == STAY {
                continue;
            }
            for c in covered(cells, self.ring, v.front, v.cells) {
                let slot = &mut self.claims[t * cells + c];
                *slot = if *slot == 0 { i as u32 + 1 } else { CONFLICT };
            }
        }
        let mut changed = Vec::new();
        for i in 0..self.vehicles.len() {
            let t = self.target[i];
            if t == STAY {
                continue;
            }
            let v = &self.vehicles[i];
            if self.covered(v).all(|c| self.claims[t * cells + c] != CONFLICT) {
                changed.push((i, v.lane));
            }
        }
        // Clear the claims (only the cells touched).
        for i in 0..self.vehicles.len() {
            let t = self.target[i];
            if t == STAY {
                continue;
            }
            let v = &self.vehicles[i];
            for c in covered(cells, self.ring, v.front, v.cells) {
                self.claims[t * cells + c] = 0;
            }
        }
        // Move the changers' cells: a changer's target cells were free at the start of the
        // update and claimed by it alone, so frees and marks do not interfere.
        for &(i, from) in &changed {
            let v = &self.vehicles[i];
            let (rear, front, to) = (Self::rear(v), v.front as i64, self.target[i]);
            self.paint(from, rear, front, 0);
            self.paint(to, rear, front, 1);
            self.vehicles[i].lane = to;
        }
        let changes = changed.len() as u64;
        self.lane_changes += changes;
        changes
    }

    /// True if no two vehicles share a cell, every vehicle is within its lane's speed limit and
    /// the occupancy rows hold exactly the vehicles' cells (a check for tests and debugging).
    pub fn is_consistent(&self) -> bool {
        let mut seen = vec![false; self.lanes() * self.cells];
        for v in &self.vehicles {
            if v.lane >= self.lanes() || v.speed > self.max_speed[v.lane] {
                return false;
            }
            for c in self.covered(v) {
                let s = &mut seen[v.lane * self.cells + c];
                if *s {
                    return false;
                }
                *s = true;
            }
        }
        let pad = self.pad as i64;
        (0..self.lanes()).all(|lane| {
            (-pad..self.cells as i64 + pad).all(|cell| {
                let (row, i) = self.row(lane, cell);
                let want = self.wrap(cell).is_some_and(|c| seen[lane * self.cells + c]);
                (row[i] != 0) == want
            })
        })
    }
}

#[cfg(test)]
mod tests {
    //! The optimised automaton against the reference implementation of the rules
    //! (`ca_ref.rs`, the code before the speed-up): after every update the same vehicles in the
    //! same states, the same report and the generator at the same point of its stream.

    use rand::rngs::ChaCha8Rng;
    use rand::{Rng, RngExt, SeedableRng};

    use super::Automaton;
    use crate::traffic::ca_ref::RefAutomaton;

    #[derive(Clone)]
    struct Case {
        name: &'static str,
        cells: usize,
        ring: bool,
        max_speed: Vec<u32>,
        slowdown: f64,
        lane_change: f64,
        keep_slow: f64,
        frozen: std::ops::Range<usize>,
        /// Vehicle lengths drawn from, cells.
        lengths: Vec<u32>,
        /// Ring: vehicles placed per lane; open road: probability per lane and update that a
        /// vehicle tries to enter.
        load: f64,
    }

    fn compare(case: &Case, seed: u64, steps: usize) -> (u64, u64) {
        let mut a =
            Automaton::new(case.cells, case.ring, &case.max_speed, case.slowdown, case.lane_change);
        let mut b = RefAutomaton::new(
            case.cells,
            case.ring,
            &case.max_speed,
            case.slowdown,
            case.lane_change,
        );
        a.set_keep_slow(case.keep_slow);
        b.set_keep_slow(case.keep_slow);
        a.freeze_cells(case.frozen.clone());
        b.freeze_cells(case.frozen.clone());
        // `place` drives the placements and entries, `ra`/`rb` the automata.
        let mut place = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let mut ra = ChaCha8Rng::seed_from_u64(seed);
        let mut rb = ChaCha8Rng::seed_from_u64(seed);
        let lanes = case.max_speed.len();
        let try_insert = |a: &mut Automaton, b: &mut RefAutomaton, place: &mut ChaCha8Rng| {
            for lane in 0..lanes {
                let len = case.lengths[place.random_range(0..case.lengths.len())];
                let (front, speed) = if case.ring {
                    (place.random_range(0..case.cells), place.random_range(0..6))
                } else {
                    if place.random::<f64>() >= case.load {
                        continue;
                    }
                    (len as usize - 1, case.max_speed[lane])
                };
                let class = place.random_range(0..4);
                let ia = a.insert(lane, front, len, speed, class);
                let ib = b.insert(lane, front, len, speed, class);
                assert_eq!(ia, ib, "{}: insert", case.name);
            }
        };
        if case.ring {
            for _ in 0..(case.load * case.cells as f64) as usize {
                try_insert(&mut a, &mut b, &mut place);
            }
        }
        for k in 0..steps {
            let sa = a.step(&mut ra);
            let sb = b.step(&mut rb);
            assert_eq!(sa, sb, "{} seed {seed}: report of update {k}", case.name);
            assert_eq!(a.vehicles(), b.vehicles(), "{} seed {seed}: update {k}", case.name);
            assert!(a.is_consistent(), "{} seed {seed}: update {k}", case.name);
            if !case.ring {
                try_insert(&mut a, &mut b, &mut place);
            }
        }
        assert_eq!((a.entered(), a.exited()), (b.entered(), b.exited()), "{}", case.name);
        // Both generators at the same point of their streams: the same number of draws.
        assert_eq!(ra.next_u64(), rb.next_u64(), "{} seed {seed}: draws differ", case.name);
        (a.lane_changes(), a.entered())
    }

    fn cases() -> Vec<Case> {
        let base = Case {
            name: "",
            cells: 300,
            ring: true,
            max_speed: vec![3, 4, 5],
            slowdown: 0.25,
            lane_change: 0.5,
            keep_slow: 0.0,
            frozen: 0..0,
            lengths: vec![1, 2, 3, 4],
            load: 0.12,
        };
        vec![
            Case { name: "ring, symmetric rules", ..base.clone() },
            Case {
                name: "ring, keep-slow, frozen",
                keep_slow: 0.3,
                frozen: 100..140,
                ..base.clone()
            },
            Case {
                name: "ring, equal limits, always change",
                cells: 80,
                max_speed: vec![5, 5],
                lane_change: 1.0,
                lengths: vec![1],
                load: 0.3,
                ..base.clone()
            },
            Case { name: "ring, one lane", max_speed: vec![5], load: 0.2, ..base.clone() },
            Case {
                name: "ring shorter than the padding",
                cells: 12,
                max_speed: vec![2, 3, 4],
                lengths: vec![1, 2, 3],
                keep_slow: 0.5,
                frozen: 3..5,
                load: 0.3,
                ..base.clone()
            },
            Case {
                name: "open road, frozen",
                ring: false,
                cells: 271,
                frozen: 200..215,
                load: 0.3,
                ..base.clone()
            },
            Case {
                name: "open road, keep-slow, long vehicles",
                ring: false,
                cells: 271,
                lane_change: 0.8,
                keep_slow: 0.5,
                lengths: vec![1, 2, 6],
                load: 0.4,
                frozen: 20..40,
                ..base.clone()
            },
            Case {
                name: "open road, four lanes",
                ring: false,
                cells: 150,
                max_speed: vec![5, 4, 4, 3],
                load: 0.5,
                ..base.clone()
            },
            Case {
                name: "open road, one lane",
                ring: false,
                max_speed: vec![4],
                load: 0.5,
                ..base.clone()
            },
            Case {
                name: "open road, keep-slow alone",
                ring: false,
                lane_change: 0.0,
                keep_slow: 0.7,
                load: 0.5,
                ..base.clone()
            },
        ]
    }

    #[test]
    fn matches_the_reference_rules() {
        for case in cases() {
            let (mut changes, mut entered) = (0, 0);
            for seed in [1, 2, 3, 17] {
                let (c, e) = compare(&case, seed, 1500);
                changes += c;
                entered += e;
            }
            assert!(entered > 0, "{}: no vehicles", case.name);
            if case.max_speed.len() > 1 {
                assert!(changes > 0, "{}: no lane change exercised", case.name);
            }
        }
    }
}

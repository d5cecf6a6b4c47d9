//! The automaton exactly as it was before its speed-up (issue 11), kept as the reference the
//! optimised [`super::ca::Automaton`] must match bit for bit: same random draws in the same
//! order, same vehicles after every update (see the tests at the end of `ca.rs`).
//! Test-only; do not optimise.

use rand::{Rng, RngExt};

use super::ca::{CaVehicle, StepReport};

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

/// The automaton: lanes of `cells` cells, open (vehicles leave past the last cell) or a ring.
#[derive(Clone, Debug)]
pub(crate) struct RefAutomaton {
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
    /// `lane * cells + cell` → index + 1 of the vehicle there, 0 if empty.
    occupancy: Vec<u32>,
    claims: Vec<u32>,
    target: Vec<usize>,
    slow_draw: Vec<f64>,
    speed: Vec<u32>,
    next_id: u64,
    lane_changes: u64,
    exited: u64,
}

// Accessors the comparison does not use are kept as they were.
#[allow(dead_code)]
impl RefAutomaton {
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
        Self {
            cells,
            ring,
            max_speed: max_speed.to_vec(),
            slowdown,
            lane_change,
            keep_slow: 0.0,
            frozen: vec![false; cells],
            vehicles: Vec::new(),
            occupancy: vec![0; lanes * cells],
            claims: vec![0; lanes * cells],
            target: Vec::new(),
            slow_draw: Vec::new(),
            speed: Vec::new(),
            next_id: 0,
            lane_changes: 0,
            exited: 0,
        }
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

    /// Who is in `cell` of `lane` (index into [`RefAutomaton::vehicles`]); off an open road, no one.
    #[inline]
    fn at(&self, lane: usize, cell: i64) -> Option<usize> {
        let c = self.wrap(cell)?;
        match self.occupancy[lane * self.cells + c] {
            0 => None,
            k => Some(k as usize - 1),
        }
    }

    /// Wrap a cell onto the road (ring) or `None` off it (open).
    #[inline]
    fn wrap(&self, cell: i64) -> Option<usize> {
        wrap(self.cells, self.ring, cell)
    }

    /// Empty cells ahead of `front` in `lane`, counting at most `limit`.
    fn gap_ahead(&self, lane: usize, front: usize, limit: u32) -> u32 {
        let mut g = 0;
        while g < limit && self.at(lane, front as i64 + 1 + g as i64).is_none() {
            g += 1;
        }
        g
    }

    /// Empty cells behind `rear` in `lane`, counting at most `limit`.
    fn gap_behind(&self, lane: usize, rear: i64, limit: u32) -> u32 {
        let mut g = 0;
        while g < limit && self.at(lane, rear - 1 - g as i64).is_none() {
            g += 1;
        }
        g
    }

    /// True if cells `rear ..= front` of `lane` are all empty.
    fn span_free(&self, lane: usize, rear: i64, front: usize) -> bool {
        (rear..=front as i64).all(|c| self.at(lane, c).is_none())
    }

    /// Rear cell (may be negative on an open road for a vehicle still entering, or wrap on a
    /// ring: callers go through [`RefAutomaton::at`]).
    fn rear(v: &CaVehicle) -> i64 {
        v.front as i64 - v.cells as i64 + 1
    }

    /// The cells vehicle `v` covers in its lane.
    fn covered(&self, v: &CaVehicle) -> impl Iterator<Item = usize> + use<> {
        covered(self.cells, self.ring, v.front, v.cells)
    }

    fn rebuild_occupancy(&mut self) {
        self.occupancy.fill(0);
        for (i, v) in self.vehicles.iter().enumerate() {
            for c in covered(self.cells, self.ring, v.front, v.cells) {
                self.occupancy[v.lane * self.cells + c] = i as u32 + 1;
            }
        }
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
        let i = self.vehicles.len() as u32;
        for c in covered(self.cells, self.ring, front, cells) {
            self.occupancy[lane * self.cells + c] = i;
        }
        Some(id)
    }

    /// Whether a vehicle covers a cell where lane changes are forbidden.
    fn is_frozen(&self, v: &CaVehicle) -> bool {
        self.covered(v).any(|c| self.frozen[c])
    }

    /// The lane vehicle `i` wants and may take, or [`STAY`]. `tie` breaks an exact tie between
    /// the two neighbours of a middle lane.
    fn choose_lane(&self, i: usize, tie: f64) -> usize {
        let v = &self.vehicles[i];
        let own_max = self.max_speed[v.lane];
        let desired = (v.speed + 1).min(own_max);
        let own_next = self.gap_ahead(v.lane, v.front, desired);
        // Incentive: the vehicle is blocked in its own lane.
        if own_next >= desired || self.is_frozen(v) {
            return STAY;
        }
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

    /// The slower neighbour lane if vehicle `i`, not blocked in its own lane, may return there
    /// under the keep-slow rule, else [`STAY`].
    fn return_lane(&self, i: usize) -> usize {
        let v = &self.vehicles[i];
        if v.lane == 0 || self.is_frozen(v) {
            return STAY;
        }
        let desired = (v.speed + 1).min(self.max_speed[v.lane]);
        if self.gap_ahead(v.lane, v.front, desired) < desired {
            return STAY;
        }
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
        // Draws in a fixed order and number per vehicle: (change, tie) when there are several
        // lanes, a keep-slow draw when that rule is on, then the slowdown draw.
        for i in 0..n {
            let mut target = STAY;
            if lanes > 1 {
                let change: f64 = rng.random();
                let tie: f64 = rng.random();
                let back: f64 = if self.keep_slow > 0.0 { rng.random() } else { 1.0 };
                if self.lane_change > 0.0 {
                    let t = self.choose_lane(i, tie);
                    if t != STAY && change < self.lane_change {
                        target = t;
                    }
                }
                if target == STAY && back < self.keep_slow {
                    target = self.return_lane(i);
                }
            }
            self.target.push(target);
            self.slow_draw.push(rng.random());
        }
        let changes = if lanes > 1 { self.apply_lane_changes() } else { 0 };

        // Nagel–Schreckenberg on the state after the lane changes, all vehicles at once.
        let mut moved = 0;
        self.speed.clear();
        for i in 0..n {
            let v = &self.vehicles[i];
            let vmax = self.max_speed[v.lane];
            let mut speed = (v.speed + 1).min(vmax);
            speed = speed.min(self.gap_ahead(v.lane, v.front, speed));
            if speed > 0 && self.slow_draw[i] < self.slowdown {
                speed -= 1;
            }
            self.speed.push(speed);
        }
        for (v, &s) in self.vehicles.iter_mut().zip(&self.speed) {
            v.speed = s;
            v.odometer += u64::from(s);
            v.front += s as usize;
            // A vehicle moves less than a lap per update: a subtraction wraps it.
            if self.ring && v.front >= self.cells {
                v.front -= self.cells;
            }
            moved += u64::from(s);
        }
        let mut exited = 0;
        if !self.ring {
            let cells = self.cells as i64;
            let before = self.vehicles.len();
            self.vehicles.retain(|v| Self::rear(v) < cells);
            exited = (before - self.vehicles.len()) as u64;
            self.exited += exited;
        }
        self.rebuild_occupancy();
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
        let mut changes = 0;
        for i in 0..self.vehicles.len() {
            let t = self.target[i];
            if t == STAY {
                continue;
            }
            let v = &self.vehicles[i];
            if self.covered(v).all(|c| self.claims[t * cells + c] != CONFLICT) {
                self.vehicles[i].lane = t;
                changes += 1;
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
        if changes > 0 {
            self.rebuild_occupancy();
        }
        self.lane_changes += changes;
        changes
    }

    /// True if no two vehicles share a cell and every vehicle is within its lane's speed
    /// limit (a check for tests and debugging).
    pub fn is_consistent(&self) -> bool {
        let mut seen = vec![false; self.occupancy.len()];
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
        true
    }
}

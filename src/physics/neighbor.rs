//! Cell list for the Verlet neighbour list (docs/PHYSICS.md §2.3).
//!
//! [`CellList::pairs_within`] finds every pair (i < j) with |x_i − x_j| < r_i + r_j + skin,
//! sorted by (i, j). The sort makes the list a canonical function of the positions, so contact
//! forces are summed in the same order however and whenever the list was built: the list
//! decides what is *checked*, never what is *computed*.

use dragnet_team::Team;

/// Reusable buffers of the cell list, so that a rebuild does not allocate once warmed up.
#[derive(Debug, Default, Clone)]
pub struct CellList {
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    /// The positions and radii of `cell_items`, in its order: a row of three cells is one
    /// contiguous run of the search's candidates.
    cell_x: Vec<[f64; 2]>,
    cell_r: Vec<f64>,
    cell_of: Vec<u32>,
    scratch: Vec<u32>,
    /// Per block of [`SEARCH_BLOCK`] grains on the parallel path, joined in block order.
    blocks: Vec<SearchBlock>,
}

/// A block's candidates' scratch and its pairs.
type SearchBlock = (Vec<u32>, Vec<(u32, u32)>);

/// Grains per work item of the parallel search.
const SEARCH_BLOCK: usize = 1024;

/// The grid a search reads: cells per side, and the grains by cell and the cell of each grain.
struct Grid<'a> {
    d: [usize; 2],
    cell_start: &'a [u32],
    cell_items: &'a [u32],
    cell_x: &'a [[f64; 2]],
    cell_r: &'a [f64],
    cell_of: &'a [u32],
    /// The most grains in any three-by-three block of cells: the candidates of one grain.
    most_candidates: usize,
}

/// The most cells a grid may have per grain: a scene with far-flung grains gets bigger cells
/// instead of an enormous grid.
const MAX_CELLS_PER_GRAIN: usize = 4;

impl CellList {
    /// Appends to `out` every pair (i, j), i < j, with centre distance below
    /// r_i + r_j + skin, in increasing (i, j) order. `out` is cleared first.
    pub fn pairs_within(
        &mut self,
        x: &[[f64; 2]],
        radius: &[f64],
        skin: f64,
        out: &mut Vec<(u32, u32)>,
    ) {
        self.pairs_within_on(x, radius, skin, out, None);
    }

    /// [`Self::pairs_within`], the search for each grain's partners shared out over `team` in
    /// blocks of grains, joined in block order: the same list.
    pub fn pairs_within_on_team(
        &mut self,
        team: &Team,
        x: &[[f64; 2]],
        radius: &[f64],
        skin: f64,
        out: &mut Vec<(u32, u32)>,
    ) {
        self.pairs_within_on(x, radius, skin, out, Some(team));
    }

    fn pairs_within_on(
        &mut self,
        x: &[[f64; 2]],
        radius: &[f64],
        skin: f64,
        out: &mut Vec<(u32, u32)>,
        team: Option<&Team>,
    ) {
        out.clear();
        let n = x.len();
        if n < 2 {
            return;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut r_max: f64 = 0.0;
        for (p, &r) in x.iter().zip(radius) {
            // A blown-up run can hold NaN or infinite positions: they join no pair (every
            // comparison with NaN is false) and must not size the grid.
            if !(p[0].is_finite() && p[1].is_finite()) {
                continue;
            }
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
            r_max = r_max.max(r);
        }
        if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
            return;
        }
        let mut size = 2.0 * r_max + skin;
        let cap = (MAX_CELLS_PER_GRAIN * n + 64) as f64;
        let cells = |size: f64| -> [f64; 2] {
            [
                ((hi[0] - lo[0]) / size).floor() + 1.0,
                ((hi[1] - lo[1]) / size).floor() + 1.0,
            ]
        };
        // Far-flung (or blown-up, astronomically distant) grains: coarser cells, never an
        // enormous grid; at the limit one cell holds everything.
        // (Written so that a NaN product also coarsens.)
        while cells(size)[0] * cells(size)[1] > cap || (cells(size)[0] * cells(size)[1]).is_nan() {
            size *= 2.0;
            if !size.is_finite() {
                size = f64::MAX;
                break;
            }
        }
        let c = cells(size);
        let d = [
            (c[0] as usize).clamp(1, cap as usize),
            (c[1] as usize).clamp(1, cap as usize),
        ];
        let ncell = d[0] * d[1];
        // `as usize` saturates: NaN → 0, ±∞ → the edge cells.
        let cell_index = |p: &[f64; 2]| -> usize {
            let cx = (((p[0] - lo[0]) / size) as usize).min(d[0] - 1);
            let cy = (((p[1] - lo[1]) / size) as usize).min(d[1] - 1);
            cy * d[0] + cx
        };
        // Counting sort of grains into cells (CSR); grains stay in id order within a cell.
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.clear();
        for p in x {
            let c = cell_index(p);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.cell_start[..ncell]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.scratch[c as usize];
            self.cell_items[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.cell_x.clear();
        self.cell_x
            .extend(self.cell_items.iter().map(|&i| x[i as usize]));
        self.cell_r.clear();
        self.cell_r
            .extend(self.cell_items.iter().map(|&i| radius[i as usize]));
        let most_in_cell = (0..ncell)
            .map(|c| self.cell_start[c + 1] - self.cell_start[c])
            .max()
            .unwrap_or(0) as usize;
        let CellList {
            cell_start,
            cell_items,
            cell_x,
            cell_r,
            cell_of,
            scratch,
            blocks,
        } = self;
        let grid = Grid {
            d,
            cell_start,
            cell_items,
            cell_x,
            cell_r,
            cell_of,
            most_candidates: (9 * most_in_cell).min(n),
        };
        if let Some(team) = team.filter(|t| t.threads() > 1 && n > SEARCH_BLOCK) {
            blocks.resize_with(n.div_ceil(SEARCH_BLOCK), Default::default);
            team.each(blocks, |b, (candidates, pairs)| {
                pairs.clear();
                let lo = b * SEARCH_BLOCK;
                let hi = (lo + SEARCH_BLOCK).min(n);
                grid.search(lo..hi, x, radius, skin, candidates, pairs);
            });
            for (_, pairs) in blocks.iter() {
                out.extend_from_slice(pairs);
            }
        } else {
            grid.search(0..n, x, radius, skin, scratch, out);
        }
    }
}

impl Grid<'_> {
    /// Appends the pairs (i, j), i in `grains`, j > i, within reach, in (i, j) order;
    /// `candidates` is scratch.
    ///
    /// A grain's three-by-three block of cells is three runs of `cell_items` (a row's three
    /// cells are consecutive), read with the positions and radii beside them. Every entry of
    /// a run is tested and written to `candidates`, which advances only past one that is kept:
    /// no branch on the test, whose outcome a predictor cannot guess (half the entries have
    /// j < i, and about a third of the rest are within reach). The test is the brute-force
    /// one's expression, so the list is the same.
    fn search(
        &self,
        grains: std::ops::Range<usize>,
        x: &[[f64; 2]],
        radius: &[f64],
        skin: f64,
        candidates: &mut Vec<u32>,
        out: &mut Vec<(u32, u32)>,
    ) {
        let d = self.d;
        candidates.clear();
        candidates.resize(self.most_candidates, 0);
        for i in grains {
            let c = self.cell_of[i] as usize;
            let (cx, cy) = (c % d[0], c / d[0]);
            let (x_lo, x_hi) = (cx.saturating_sub(1), (cx + 1).min(d[0] - 1));
            let (y_lo, y_hi) = (cy.saturating_sub(1), (cy + 1).min(d[1] - 1));
            let (xi, ri) = (x[i], radius[i]);
            let mut kept = 0;
            for yy in y_lo..=y_hi {
                let s = self.cell_start[yy * d[0] + x_lo] as usize;
                let e = self.cell_start[yy * d[0] + x_hi + 1] as usize;
                for ((&j, xj), &rj) in self.cell_items[s..e]
                    .iter()
                    .zip(&self.cell_x[s..e])
                    .zip(&self.cell_r[s..e])
                {
                    let cut = ri + rj + skin;
                    let ddx = xi[0] - xj[0];
                    let ddy = xi[1] - xj[1];
                    let within = ddx * ddx + ddy * ddy < cut * cut;
                    candidates[kept] = j;
                    kept += usize::from(within & (j as usize > i));
                }
            }
            let found = &mut candidates[..kept];
            found.sort_unstable();
            out.extend(found.iter().map(|&j| (i as u32, j)));
        }
    }
}

/// The same pairs by brute force, O(N²): the reference for tests.
pub fn pairs_brute_force(x: &[[f64; 2]], radius: &[f64], skin: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let cut = radius[i] + radius[j] + skin;
            let dx = x[i][0] - x[j][0];
            let dy = x[i][1] - x[j][1];
            if dx * dx + dy * dy < cut * cut {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

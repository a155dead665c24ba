//! The exact Head Injury Criterion of a piecewise-linear acceleration.
//!
//! ```text
//! a(t)   piecewise linear through the samples (t_k, a_k), a in g, t in s
//! A(t)   = int_{t_0}^{t} a ds                        piecewise quadratic
//! H(t1, t2) = (t2 - t1) [ (A(t2) - A(t1)) / (t2 - t1) ]^2.5    if A(t2) > A(t1), else 0
//! HIC_L  = max H(t1, t2)  over  t_0 <= t1 < t2 <= t_{n-1},  t2 - t1 <= L
//!
//! dH/dt1 = m^1.5 (1.5 m - 2.5 a(t1)),  dH/dt2 = m^1.5 (2.5 a(t2) - 1.5 m),  m = mean of a
//! ```
//!
//! The feasible region is cut into cells (t1 in segment i, t2 in segment j). On each cell H is
//! smooth, so its maximum lies at one of
//!
//! ```text
//! interior:        a(t1) = a(t2) = 0.6 m           (a quadratic in the common level c)
//! edge t1 = t_i:   a(t2) (t2 - t1) = 0.6 (A(t2) - A(t1))   (a quadratic in t2)
//! edge t2 = t_j+1: a(t1) (t2 - t1) = 0.6 (A(t2) - A(t1))   (a quadratic in t1)
//! edge t2-t1 = L:  a(t1 + L) = a(t1)                (linear in t1)
//! the vertices of the cell and of its intersection with t2 - t1 = L
//! ```
//!
//! and every candidate is evaluated. An interior maximum needs a rising segment for t1 and a
//! falling one for t2 (on a flat segment the stationary point is a minimum along it), so only
//! such pairs are solved for it.
//!
//! # Which cells are solved: branch and bound
//!
//! Solving every cell within one window costs O(n k), k the number of segments in one window
//! (n^2 / 2 when the whole record fits in one window). Instead `exact_hic` searches the
//! cell index space with blocks: a span is a node of the binary tree over the segments, and a
//! block is either a diagonal span S (t1 < t2 both in S) or a pair of spans I before J (t1 in
//! I, t2 in J). A block is split into its children (S into S_lo, S_hi and the pair
//! (S_lo, S_hi); a pair by halving its wider span) until it is a single cell, which the solver
//! above settles. Depth first, most promising child first; a block is dropped as soon as an
//! upper bound of H over all its windows is at most the best window found so far:
//!
//! ```text
//! peak(S) = max a on S (the largest sample of the span), P(S) = int_S max(a, 0)
//!
//! diagonal S:  H <= min( D a_max^2.5, P a_max^1.5 ),  D = min(L, width S), a_max = peak(S)
//!              (the mean is at most the peak, the integral at most the positive area)
//!
//! pair I < J:  gap = start J - end I,  M = A(start J) - A(end I)
//!              t1 = end I - x, x in [0, |I|];  t2 = start J + y, y in [0, |J|];  s = x + y
//!              skipped if gap >= L (every window longer than the limit)
//!              int_t1^t2 a <= M + g_I(x) + g_J(y),  g_S(x) = min( peak(S) x, P(S) )
//!                  (a <= peak on S, and the integral over part of S is at most P(S))
//!              g_S concave piecewise linear: slope peak(S) up to x = P(S) / peak(S), then 0
//!                  (slope peak(S) throughout if peak(S) <= 0)
//!              N(s) = max over x + y = s of g_I(x) + g_J(y): the four pieces taken in order
//!                  of decreasing slope (concave, piecewise linear)
//!              H <= max over s in [0, min(|I| + |J|, L - gap)] of F(s) = (M + N(s))^2.5 / (gap + s)^1.5
//!              on a piece where M + N = N0 + p s, sign of dF/ds = sign of 2.5 p (gap + s) - 1.5 N,
//!                  whose own slope in s is p: for p > 0 F falls then rises, for p <= 0 F falls
//!                  (wherever M + N > 0; F = 0 elsewhere), so the maximum is at s = 0 or at a
//!                  breakpoint of N clipped to L - gap: at most five evaluations
//! ```
//!
//! Running integrals A and P make every bound O(1), the peaks are stored per tree node (O(n)
//! memory, built in O(n)). Why the result is exact: every cell (i, j) with t_j - t_(i+1) < L
//! (the cells the full search solves) lies in exactly one leaf of the tree of blocks, and it is
//! only left unsolved when a block holding it has a valid upper bound not above a window
//! already found; the leaves are solved by the same per-cell solver. The bounds are inflated by
//! a relative 1e-9 and an absolute allowance for the rounding of A and P (16 eps times their
//! largest magnitude), so rounding cannot prune the maximum.
//!
//! Cost: the bound of a single cell errs only by the variation of a within its two segments
//! (second order in their lengths), so near an isolated smooth maximum only a few cells
//! survive and the search visits a few blocks per level of the tree (545 blocks, 35 cells
//! for a 65536-sample half-sine). Ties cannot be pruned: a constant level longer than L makes every
//! window of exactly L a maximizer, O(n) cells (390 000 blocks, 111 000 cells at 65536
//! samples). Only blocks holding a window of length <= L are made, O(n k / m + n) of them of
//! m cells on each level, so the worst case is O(n k) blocks, that of the full search.
//!
//! `exact_hic_by_rows` is a simpler search (cells row by row with cruder bounds), the oracle
//! of the tests.

/// One HIC result: the value and the window that attains it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HicWindow {
    /// max of (t2 - t1) [mean a in g]^2.5 (dimensionless by convention, time in s).
    pub value: f64,
    /// Start of the maximizing window (s).
    pub t1: f64,
    /// End of the maximizing window (s).
    pub t2: f64,
}

/// A piecewise-linear function with its running integrals.
pub(crate) struct Interpolant<'a> {
    pub(crate) time: &'a [f64],
    pub(crate) value: &'a [f64],
    /// Integral of a from t_0 to t_k.
    pub(crate) integral: Vec<f64>,
    /// Integral of max(a, 0) from t_0 to t_k.
    positive_integral: Vec<f64>,
}

impl<'a> Interpolant<'a> {
    pub(crate) fn new(time: &'a [f64], value: &'a [f64]) -> Self {
        let n = time.len();
        let mut integral = Vec::with_capacity(n);
        let mut positive_integral = Vec::with_capacity(n);
        let (mut total, mut positive) = (0.0, 0.0);
        integral.push(0.0);
        positive_integral.push(0.0);
        for k in 0..n.saturating_sub(1) {
            let h = time[k + 1] - time[k];
            let (p, q) = (value[k], value[k + 1]);
            total += 0.5 * h * (p + q);
            positive += positive_area(h, p, q);
            integral.push(total);
            positive_integral.push(positive);
        }
        Self {
            time,
            value,
            integral,
            positive_integral,
        }
    }

    fn slope(&self, k: usize) -> f64 {
        (self.value[k + 1] - self.value[k]) / (self.time[k + 1] - self.time[k])
    }

    /// A(t) for t in segment k.
    fn integral_at(&self, k: usize, t: f64) -> f64 {
        let u = t - self.time[k];
        self.integral[k] + u * (self.value[k] + 0.5 * self.slope(k) * u)
    }

    /// H for t1 in segment i and t2 in segment j.
    fn hic_at(&self, i: usize, t1: f64, j: usize, t2: f64) -> f64 {
        let duration = t2 - t1;
        if duration <= 0.0 {
            return 0.0;
        }
        let rise = self.integral_at(j, t2) - self.integral_at(i, t1);
        if rise <= 0.0 {
            return 0.0;
        }
        duration * power_2_5(rise / duration)
    }
}

/// Integral of max(a, 0) over one linear segment from p to q of length h.
fn positive_area(h: f64, p: f64, q: f64) -> f64 {
    if p >= 0.0 && q >= 0.0 {
        0.5 * h * (p + q)
    } else if p <= 0.0 && q <= 0.0 {
        0.0
    } else {
        let (up, down) = if p > 0.0 { (p, -q) } else { (q, -p) };
        0.5 * h * up * up / (up + down)
    }
}

/// The real roots of c2 x^2 + c1 x + c0 = 0 (a linear equation when c2 is negligible).
pub(crate) fn quadratic_roots(c2: f64, c1: f64, c0: f64) -> [Option<f64>; 2] {
    let scale = c2.abs().max(c1.abs()).max(c0.abs());
    if scale == 0.0 || !scale.is_finite() {
        return [None, None];
    }
    if c2.abs() <= 1e-14 * scale {
        return [(c1 != 0.0).then(|| -c0 / c1), None];
    }
    let discriminant = c1 * c1 - 4.0 * c2 * c0;
    if discriminant < 0.0 {
        return [None, None];
    }
    let q = -0.5 * (c1 + c1.signum() * discriminant.sqrt());
    if q == 0.0 {
        return [Some(0.0), None];
    }
    [Some(q / c2), Some(c0 / q)]
}

/// The best window found so far.
struct Best {
    window: HicWindow,
}

impl Best {
    fn offer(&mut self, value: f64, t1: f64, t2: f64) {
        if value > self.window.value {
            self.window = HicWindow { value, t1, t2 };
        }
    }
}

/// The exact HIC over windows of length at most `limit` (s) of the piecewise-linear
/// interpolant of (`time`, `value`); `time` strictly increasing, at least 2 samples.
/// Returns value 0 with t1 = t2 = time[0] when no window has a positive mean.
pub(crate) fn exact_hic(time: &[f64], value: &[f64], limit: f64) -> HicWindow {
    let mut best = Best {
        window: HicWindow {
            value: 0.0,
            t1: time[0],
            t2: time[0],
        },
    };
    if time.len() < 2 {
        return best.window;
    }
    Search::new(time, value, limit).run(&mut best);
    best.window
}

/// The segments lo..=hi, node `node` of the implicit binary tree over all segments (root 1
/// on 0..=n-2, children 2 node and 2 node + 1 on the halves split at the midpoint).
#[derive(Debug, Clone, Copy)]
struct Span {
    node: usize,
    lo: usize,
    hi: usize,
}

impl Span {
    fn single(self) -> bool {
        self.lo == self.hi
    }

    fn halves(self) -> (Span, Span) {
        let mid = (self.lo + self.hi) / 2;
        (
            Span {
                node: 2 * self.node,
                lo: self.lo,
                hi: mid,
            },
            Span {
                node: 2 * self.node + 1,
                lo: mid + 1,
                hi: self.hi,
            },
        )
    }
}

/// The windows with t1 in the segments of `first` and t2 in those of `second`: either the
/// same span (diagonal, t1 < t2 both in it) or `first` wholly before `second`; `bound` is an
/// upper bound of H over them.
#[derive(Debug, Clone, Copy)]
struct Block {
    bound: f64,
    first: Span,
    second: Span,
}

/// The branch and bound over blocks of cells.
struct Search<'a> {
    f: Interpolant<'a>,
    limit: f64,
    /// Per tree node: the largest sample value a_lo..=a_hi+1, the largest a on its segments.
    peak: Vec<f64>,
    /// Absolute allowance for the rounding of differences of the running integrals.
    rounding: f64,
}

impl<'a> Search<'a> {
    fn new(time: &'a [f64], value: &'a [f64], limit: f64) -> Self {
        let f = Interpolant::new(time, value);
        let segments = time.len() - 1;
        let mut peak = vec![f64::NEG_INFINITY; 4 * segments];
        fill_peaks(&mut peak, value, 1, 0, segments - 1);
        let largest = f.integral.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let rounding = 16.0 * f64::EPSILON * (largest + f.positive_integral[segments]);
        Self {
            f,
            limit,
            peak,
            rounding,
        }
    }

    fn width(&self, s: Span) -> f64 {
        self.f.time[s.hi + 1] - self.f.time[s.lo]
    }

    fn positive(&self, s: Span) -> f64 {
        self.f.positive_integral[s.hi + 1] - self.f.positive_integral[s.lo] + self.rounding
    }

    /// Upper bound of H over t1 < t2 both in `s`: the mean is at most the peak, the window at
    /// most min(L, width) long and its integral at most the positive area.
    fn diagonal_bound(&self, s: Span) -> f64 {
        upper_bound(
            self.peak[s.node],
            self.limit.min(self.width(s)),
            self.positive(s),
        )
    }

    /// Upper bound of H over t1 in `a`, t2 in `b` (`a` before `b`), or None when every such
    /// window is longer than the limit.
    fn pair_bound(&self, a: Span, b: Span) -> Option<f64> {
        let t = self.f.time;
        let gap = t[b.lo] - t[a.hi + 1];
        if gap >= self.limit {
            return None;
        }
        let middle = if a.hi + 1 == b.lo {
            0.0
        } else {
            self.f.integral[b.lo] - self.f.integral[a.hi + 1] + self.rounding
        };
        // t1 = end of a - x, t2 = start of b + y: int_t1^t2 a <= middle + g_a(x) + g_b(y),
        // g(x) = min(peak x, P) concave piecewise linear; its greatest value for x + y = s
        // takes the pieces in order of decreasing slope.
        let mut pieces = [(0.0, 0.0); 4];
        for (k, span) in [a, b].into_iter().enumerate() {
            let (peak, width) = (self.peak[span.node], self.width(span));
            let rising = if peak > 0.0 {
                (self.positive(span) / peak).min(width)
            } else {
                width
            };
            pieces[2 * k] = (peak, rising);
            pieces[2 * k + 1] = (0.0, width - rising);
        }
        pieces.sort_unstable_by(|p, q| q.0.total_cmp(&p.0));
        let reach = self.limit - gap;
        let h = |s: f64, rise: f64| {
            let duration = gap + s;
            if duration > 0.0 && rise > 0.0 {
                power_2_5(rise) / power_1_5(duration)
            } else {
                0.0
            }
        };
        let mut bound = if gap > 0.0 { h(0.0, middle) } else { 0.0 };
        let (mut s, mut rise) = (0.0, middle);
        for (slope, length) in pieces {
            if s >= reach {
                break;
            }
            let step = length.min(reach - s);
            s += step;
            rise += slope * step;
            bound = bound.max(h(s, rise));
        }
        Some(bound * SLACK)
    }

    fn run(&self, best: &mut Best) {
        let segments = self.f.time.len() - 1;
        let root = Span {
            node: 1,
            lo: 0,
            hi: segments - 1,
        };
        let mut stack = vec![Block {
            bound: self.diagonal_bound(root),
            first: root,
            second: root,
        }];
        let mut children: Vec<Block> = Vec::with_capacity(3);
        while let Some(block) = stack.pop() {
            if block.bound <= best.window.value {
                continue;
            }
            let (a, b) = (block.first, block.second);
            children.clear();
            if a.node == b.node {
                if a.single() {
                    cell(&self.f, a.lo, a.lo, self.limit, best);
                    continue;
                }
                let (l, r) = a.halves();
                for s in [l, r] {
                    children.push(Block {
                        bound: self.diagonal_bound(s),
                        first: s,
                        second: s,
                    });
                }
                self.push_pair(&mut children, l, r);
            } else if a.single() && b.single() {
                cell(&self.f, a.lo, b.lo, self.limit, best);
                continue;
            } else if !a.single() && (b.single() || self.width(a) >= self.width(b)) {
                let (l, r) = a.halves();
                self.push_pair(&mut children, l, b);
                self.push_pair(&mut children, r, b);
            } else {
                let (l, r) = b.halves();
                self.push_pair(&mut children, a, l);
                self.push_pair(&mut children, a, r);
            }
            let floor = best.window.value;
            children.retain(|c| c.bound > floor);
            // The most promising child on top of the stack.
            children.sort_by(|x, y| x.bound.total_cmp(&y.bound));
            stack.extend_from_slice(&children);
        }
    }

    fn push_pair(&self, children: &mut Vec<Block>, a: Span, b: Span) {
        if let Some(bound) = self.pair_bound(a, b) {
            children.push(Block {
                bound,
                first: a,
                second: b,
            });
        }
    }
}

/// peak[node] = max of value[lo..=hi + 1] for every node of the tree below `node`.
fn fill_peaks(peak: &mut [f64], value: &[f64], node: usize, lo: usize, hi: usize) -> f64 {
    let top = if lo == hi {
        value[lo].max(value[lo + 1])
    } else {
        let mid = (lo + hi) / 2;
        let left = fill_peaks(peak, value, 2 * node, lo, mid);
        left.max(fill_peaks(peak, value, 2 * node + 1, mid + 1, hi))
    };
    peak[node] = top;
    top
}

/// A simpler exact search, row by row over every cell within one window (O(n k), k the
/// number of segments in one window): the oracle of the tests and benches only.
/// Same contract as `exact_hic`.
#[doc(hidden)]
pub fn exact_hic_by_rows(time: &[f64], value: &[f64], limit: f64) -> HicWindow {
    let n = time.len();
    let mut best = Best {
        window: HicWindow {
            value: 0.0,
            t1: time[0],
            t2: time[0],
        },
    };
    if n < 2 {
        return best.window;
    }
    let f = Interpolant::new(time, value);
    let segments = n - 1;
    // Row i: t1 in segment i; t2 in segments i..=last[i] (t_j < t_{i+1} + L).
    let mut last = vec![0usize; segments];
    let mut row_bound = vec![0.0f64; segments];
    let mut j = 0usize;
    // Monotone deque of node indices for the running maximum over nodes i..=last[i] + 1.
    let mut deque: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    let mut pushed = 0usize; // nodes 0..pushed have entered the deque
    for i in 0..segments {
        j = j.max(i);
        while j + 1 < segments && time[j + 1] < time[i + 1] + limit {
            j += 1;
        }
        last[i] = j;
        while pushed <= j + 1 {
            while deque.back().is_some_and(|&b| value[b] <= value[pushed]) {
                deque.pop_back();
            }
            deque.push_back(pushed);
            pushed += 1;
        }
        while deque.front().is_some_and(|&f| f < i) {
            deque.pop_front();
        }
        let peak = deque.front().map_or(0.0, |&k| value[k]);
        row_bound[i] = upper_bound(
            peak,
            limit.min(time[j + 1] - time[i]),
            f.positive_integral[j + 1] - f.positive_integral[i],
        );
    }
    let mut rows: Vec<usize> = (0..segments).filter(|&i| row_bound[i] > 0.0).collect();
    rows.sort_by(|&a, &b| row_bound[b].total_cmp(&row_bound[a]));
    for i in rows {
        if row_bound[i] <= best.window.value {
            break;
        }
        let mut peak = value[i].max(value[i + 1]);
        let row_positive = f.positive_integral[last[i] + 1] - f.positive_integral[i];
        for j in i..=last[i] {
            let shortest = time[j] - time[i + 1];
            // H = rise^2.5 / D^1.5 <= P^2.5 / D_min^1.5, and P only grows along the row: once
            // the whole row's P cannot win at this D_min, no later cell can.
            if shortest > 0.0
                && power_2_5(row_positive) * SLACK <= best.window.value * power_1_5(shortest)
            {
                break;
            }
            peak = peak.max(value[j + 1]);
            let positive = f.positive_integral[j + 1] - f.positive_integral[i];
            let mut bound = upper_bound(peak, limit.min(time[j + 1] - time[i]), positive);
            if shortest > 0.0 {
                bound = bound.min(power_2_5(positive) / power_1_5(shortest) * SLACK);
            }
            if bound > best.window.value {
                cell(&f, i, j, limit, &mut best);
            }
        }
    }
    best.window
}

/// A little slack on every bound so that rounding never prunes the true maximum.
const SLACK: f64 = 1.0 + 1e-9;

/// x^2.5 for x >= 0.
fn power_2_5(x: f64) -> f64 {
    x * x * x.sqrt()
}

/// x^1.5 for x >= 0.
fn power_1_5(x: f64) -> f64 {
    x * x.sqrt()
}

fn upper_bound(peak: f64, longest: f64, positive: f64) -> f64 {
    if peak <= 0.0 || positive <= 0.0 {
        return 0.0;
    }
    (longest * power_2_5(peak)).min(positive * power_1_5(peak)) * SLACK
}

/// Every candidate of the cell t1 in segment i, t2 in segment j (j >= i).
fn cell(f: &Interpolant<'_>, i: usize, j: usize, limit: f64, best: &mut Best) {
    let t = f.time;
    let (ti, ti1, tj, tj1) = (t[i], t[i + 1], t[j], t[j + 1]);
    let (ai, aj) = (f.value[i], f.value[j]);
    let (si, sj) = (f.slope(i), f.slope(j));
    let mut offer = |t1: f64, t2: f64| {
        let t1 = t1.clamp(ti, ti1);
        let mut t2 = t2.clamp(tj, tj1);
        if t2 - t1 > limit {
            t2 = t1 + limit;
            if t2 < tj {
                return;
            }
        }
        if t2 > t1 {
            best.offer(f.hic_at(i, t1, j, t2), t1, t2);
        }
    };
    // Vertex (t_i, t_{j+1}); the other vertices are this one of neighbouring cells.
    if tj1 - ti <= limit {
        offer(ti, tj1);
    }
    // Edge t1 = t_i, t2 = t_j + u.
    {
        let d = tj - ti;
        let rise = f.integral[j] - f.integral[i];
        let roots = quadratic_roots(0.7 * sj, 0.4 * aj + sj * d, aj * d - 0.6 * rise);
        for u in roots.into_iter().flatten() {
            if (0.0..=tj1 - tj).contains(&u) && d + u <= limit {
                offer(ti, tj + u);
            }
        }
    }
    // Edge t2 = t_{j+1}, t1 = t_i + u.
    {
        let d = tj1 - ti;
        let rise = f.integral[j + 1] - f.integral[i];
        let roots = quadratic_roots(-0.7 * si, si * d - 0.4 * ai, ai * d - 0.6 * rise);
        for u in roots.into_iter().flatten() {
            if (0.0..=ti1 - ti).contains(&u) && d - u <= limit {
                offer(ti + u, tj1);
            }
        }
    }
    // Edge t2 - t1 = L: t1 in [lo, hi], a(t1 + L) - a(t1) linear in t1.
    let lo = ti.max(tj - limit);
    let hi = ti1.min(tj1 - limit);
    if lo <= hi {
        offer(lo, lo + limit);
        offer(hi, hi + limit);
        if sj != si {
            let root = (ai - si * ti - aj - sj * (limit - tj)) / (sj - si);
            if (lo..=hi).contains(&root) {
                offer(root, root + limit);
            }
        }
    }
    // Interior: a(t1) = a(t2) = c = 0.6 m, t1 on a rising and t2 on a falling segment.
    if si > 0.0 && sj < 0.0 && j > i {
        let p = 1.0 / sj - 1.0 / si;
        let k = f.integral[j] - f.integral[i] - aj * aj / (2.0 * sj) + ai * ai / (2.0 * si);
        let m = tj - ti - aj / sj + ai / si;
        for c in quadratic_roots(-0.7 * p, -m, 0.6 * k).into_iter().flatten() {
            let t1 = ti + (c - ai) / si;
            let t2 = tj + (c - aj) / sj;
            if (ti..=ti1).contains(&t1) && (tj..=tj1).contains(&t2) && t2 - t1 <= limit {
                offer(t1, t2);
            }
        }
    }
}

/// The exact integral of max(a, 0)^2.5 over the piecewise-linear interpolant.
pub(crate) fn gadd(time: &[f64], value: &[f64]) -> f64 {
    let mut total = 0.0;
    for k in 0..time.len().saturating_sub(1) {
        let h = time[k + 1] - time[k];
        let (mut p, mut q) = (value[k], value[k + 1]);
        let mut width = h;
        if p <= 0.0 && q <= 0.0 {
            continue;
        }
        if p < 0.0 || q < 0.0 {
            // Keep the positive part: from the zero crossing to the positive end.
            let (up, down) = if p > 0.0 { (p, -q) } else { (q, -p) };
            width = h * up / (up + down);
            (p, q) = (0.0, up);
        }
        let top = p.max(q);
        if (q - p).abs() > 1e-3 * top {
            total += width * (q.powf(3.5) - p.powf(3.5)) / (3.5 * (q - p));
        } else {
            // Nearly constant: Gauss-Legendre, exact to rounding for this smooth integrand.
            total += super::quadrature::gauss_legendre(|x| (p + (q - p) * x).powf(2.5), 0.0, 1.0)
                * width;
        }
    }
    total
}

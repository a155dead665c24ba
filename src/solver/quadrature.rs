//! The branch-cut integral, discretised once per scenario.
//!
//! ```text
//! G_cut(tau) = -(1/pi) int_0^inf Im[M/D](s e^{+i pi}) e^{-s tau} ds
//!            = int h(x) e^{-e^x tau} dx,     h(x) = -(1/pi) Im[M/D](-e^x) e^x
//!           ~= sum_j c_j e^{-s_j tau},       s_j = e^{x_j},  c_j = w_j h(x_j)
//! ```
//!
//! The nodes come from adaptive 15-point Gauss-Kronrod panels in x = ln s, refined until the
//! estimated error of int h dx is below a tolerance relative to the size of G. For Re(z) >= 0,
//! |e^{-z}| <= 1, so e^{-s tau} is bounded by 1 in the strip |Im x| <= pi/2 for every tau >= 0:
//! a rule that integrates h accurately integrates h e^{-s tau} accurately too, and one set of
//! nodes serves every time point. Panels start split at ln b1, ln b2 and graded geometrically
//! towards every near-lip zero (principal or second sheet), where h has a spike as narrow as the
//! zero's distance from the lip. Afterwards, panels whose 7-point Gauss rule is within a share
//! of half the tolerance keep only those 7 nodes (charged |K15 - G7| and at least 1e-6 of the
//! panel's mass, a bound on G7's error for any integrand bounded by |h| in the strip), and the
//! far tails are trimmed from each end while the dropped weight stays below 5e-15 of the
//! force's size (|e^{-s tau}| <= 1 makes that a bound on the change of G).

use super::error::SolveError;
use super::transform::Transform;

#[allow(clippy::excessive_precision)] // the published 33-digit values
/// Kronrod nodes (the odd ones, from the end, are the 7-point Gauss nodes) on [-1, 1].
const KRONROD_NODES: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
#[allow(clippy::excessive_precision)]
const KRONROD_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
/// 7-point Gauss weights for KRONROD_NODES[1], [3], [5], [7].
#[allow(clippy::excessive_precision)]
const GAUSS_WEIGHTS: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
];

/// One Gauss-Kronrod panel: its nodes' contributions (ascending in x) and error estimates.
#[derive(Debug, Clone)]
struct Panel {
    lo: f64,
    hi: f64,
    /// (s = e^x, Kronrod weight times h(x)).
    nodes: [(f64, f64); 15],
    /// (s, Gauss weight times h(x)) at the 7 Gauss nodes among them.
    gauss_nodes: [(f64, f64); 7],
    absolute: f64,
    /// QUADPACK's estimate of the Kronrod rule's error.
    error: f64,
    /// |Kronrod - Gauss|: bounds the Gauss rule's error together with `error`.
    gauss_gap: f64,
}

#[cfg(test)]
impl Panel {
    /// The panel's Kronrod sum (the rule itself keeps only the nodes).
    fn integral(&self) -> f64 {
        self.nodes.iter().map(|n| n.1).sum()
    }
}

/// Abscissas in a batch: the panel's 15 and a 16th (a copy of the centre), so that the batch
/// divides into vector lanes.
const BATCH: usize = 16;
/// The integrand at the abscissas x of a panel, all at once (so that its loop vectorises),
/// into the second array, and e^x into the third.
type Integrand<'a> = dyn Fn(&[f64; BATCH], &mut [f64; BATCH], &mut [f64; BATCH]) + 'a;

fn panel(h: &Integrand<'_>, lo: f64, hi: f64) -> Panel {
    let centre = 0.5 * (lo + hi);
    let half = 0.5 * (hi - lo);
    let mut nodes = [(0.0, 0.0); 15];
    let mut gauss_nodes = [(0.0, 0.0); 7];
    let mut weights = [0.0; 15];
    let mut abscissas = [centre; BATCH];
    let mut values = [0.0; BATCH];
    let mut exponentials = [0.0; BATCH];
    let mut gauss = 0.0;
    // Ascending abscissas: -x_0 .. -x_6, 0, x_6 .. x_0 (x_i from the end of KRONROD_NODES).
    let side = |k: usize| if k < 7 { (k, -1.0) } else { (14 - k, 1.0) };
    for (k, x) in abscissas[..15].iter_mut().enumerate() {
        let (i, sign) = side(k);
        *x = centre + sign * half * KRONROD_NODES[i];
    }
    h(&abscissas, &mut values, &mut exponentials);
    let mut g = 0;
    for k in 0..15 {
        let (i, _) = side(k);
        let s = exponentials[k];
        let value = values[k];
        let weight = KRONROD_WEIGHTS[i] * half;
        nodes[k] = (s, weight * value);
        weights[k] = weight;
        if i % 2 == 1 {
            let contribution = GAUSS_WEIGHTS[i / 2] * half * value;
            gauss_nodes[g] = (s, contribution);
            gauss += contribution;
            g += 1;
        }
    }
    let kronrod: f64 = nodes.iter().map(|n| n.1).sum();
    let absolute: f64 = nodes.iter().map(|n| n.1.abs()).sum();
    // QUADPACK's error estimate for the 15-point rule.
    let mean = kronrod / (2.0 * half);
    let spread: f64 = weights
        .iter()
        .zip(&values)
        .map(|(w, v)| w * (v - mean).abs())
        .sum();
    let raw = (kronrod - gauss).abs();
    let error = if spread > 0.0 && raw > 0.0 {
        // (200 raw / spread)^1.5 as x sqrt(x): cheaper than powf, on every panel.
        let ratio = 200.0 * raw / spread;
        spread * (ratio * ratio.sqrt()).min(1.0)
    } else {
        raw
    };
    let rounding = f64::EPSILON * 50.0 * absolute;
    Panel {
        lo,
        hi,
        nodes,
        gauss_nodes,
        absolute,
        error: error.max(rounding),
        // The gap is measured on h alone; the rule must also serve h e^{-s tau}. Over a panel of
        // width 2 the 7-point rule's error on any function bounded by |h| in the strip
        // |Im x| < pi/2 is below about 3e-8 of the panel's mass (Bernstein ellipse, rho ~ 3.4),
        // so that floor (with a margin) is charged as well.
        gauss_gap: raw.max(rounding).max(1e-6 * absolute),
    }
}

/// The discretised cut: nodes s_j (ascending) and coefficients c_j.
#[derive(Debug, Clone, Default)]
pub(crate) struct CutRule {
    pub s: Vec<f64>,
    pub c: Vec<f64>,
    /// The windows, whose nodes' coefficients are not w h(s), which the derivatives must know.
    pub windows: Vec<Window>,
}

/// Zeros closer than this to the lip (in u = ln q) are handled by a [`Window`].
pub(crate) const WINDOW_DISTANCE: f64 = 1e-6;
/// Half-width of the window around such a zero, relative to |q_k| (5000 times the largest
/// distance from the lip that gets a window, so the spike's core is inside; narrower where
/// another feature is near, see [`Window::new`]). Outside the window D is
/// evaluated in double precision with a relative error of order 1e-16 / (distance from the
/// zero), so the quadrature's error there falls as the window widens, while the error of the
/// window's own rules grows with it. Measured on `tests/data/near_lip_cases.json` (largest
/// error of F, relative to the peak): a single node 1e-7 wide 5e-10; the
/// Gauss rule with the trapezoid on the ends for the rest, at 1e-3 3e-13 (at 1e-2 2e-11); with
/// [`REGULAR_RULE`] instead, at 3e-3 1e-13, at 5e-3 6e-14, at 1e-2 6e-14 (but the impulse
/// 1e-13).
const WINDOW_HALF_WIDTH: f64 = 5e-3;
/// The rule for what h has besides the pole term over a window, on [-1, 1]: the integral of
/// the cubic through z = -2, -1, 1, 2, nodes outside the window where the rounding of D is
/// least (error of order W^5, against W^3 for the trapezoid on the ends).
const REGULAR_RULE: [(f64, f64); 4] = [
    (-2.0, -2.0 / 9.0),
    (-1.0, 11.0 / 9.0),
    (1.0, 11.0 / 9.0),
    (2.0, -2.0 / 9.0),
];
/// Nodes of a window's rule.
const WINDOW_NODES: usize = 6;
#[allow(clippy::excessive_precision)]
/// The 6-point Gauss-Legendre rule on [-1, 1].
const WINDOW_GAUSS: [(f64, f64); WINDOW_NODES] = [
    (
        -0.932_469_514_203_152_027_812_301_6,
        0.171_324_492_379_170_345_040_296_1,
    ),
    (
        -0.661_209_386_466_264_513_661_399_6,
        0.360_761_573_048_138_607_569_833_5,
    ),
    (
        -0.238_619_186_083_196_908_630_501_7,
        0.467_913_934_572_691_047_389_870_3,
    ),
    (
        0.238_619_186_083_196_908_630_501_7,
        0.467_913_934_572_691_047_389_870_3,
    ),
    (
        0.661_209_386_466_264_513_661_399_6,
        0.360_761_573_048_138_607_569_833_5,
    ),
    (
        0.932_469_514_203_152_027_812_301_6,
        0.171_324_492_379_170_345_040_296_1,
    ),
];

/// The arithmetic a window's rule is written in: complex numbers for the rule, their dual
/// numbers for its derivatives.
pub(crate) trait WindowNumber:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Add<f64, Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Mul<f64, Output = Self>
    + std::ops::Div<Output = Self>
{
    fn ln(self) -> Self;
}

impl WindowNumber for num_complex::Complex64 {
    fn ln(self) -> Self {
        num_complex::Complex64::ln(self)
    }
}

/// A zero of D at distance d < `WINDOW_DISTANCE` from the lip: its spike is narrower than
/// double precision can resolve (D is computed there with a relative error of order
/// 1e-16 / d), so the integrand is left out of |s - s*| < W (s* = |q_k|, W = w s*) and the
/// window gets a rule of its own, [`WINDOW_NODES`] nodes s_j = s* + W z_j (z_j, g_j
/// Gauss-Legendre) that integrate the pole term's spike exactly against the polynomial
/// interpolant of e^{-s tau} through them. (A single node carrying the spike's mass, as first
/// built, leaves the first moment out, so it had to stay narrow, where the rounding beside it
/// left 5e-10 of the peak.) With the pole term p(s) = (1/pi) Im[R / (s + q_k)] (F ~
/// R / (q - q_k) near q_k = -s* cos d + i eta; eta > 0 on the principal sheet, < 0 beyond)
/// and beta = (s* + q_k) / W, its Legendre moments are
///
/// ```text
/// mu_n = int_window P_n((s - s*) / W) p(s) ds = -(2/pi) Im[R Q_n(-beta)]
/// Q_0(z) = (1/2) ln((z + 1) / (z - 1)),  Q_1 = z Q_0 - 1,
/// (n + 1) Q_{n+1} = (2n + 1) z Q_n - n Q_{n-1}
/// c_j = g_j sum_{n < 6} (2n + 1) / 2 mu_n P_n(z_j)
/// ```
///
/// (Q_n, the Legendre functions of the second kind, by forward recurrence: stable for |z| < 1.)
/// What h has besides the pole term, smooth on the window's scale, is added by four more nodes
/// ([`REGULAR_RULE`]) at s* + W (-2, -1, 1, 2): outside the window, where the rounding of D is
/// least (the Gauss nodes come within 0.24 W of the zero, where h - p cancels 17 times worse).
/// The pole term's error is that of interpolating e^{-s tau} at 6 points over 2W, at most
/// (W tau)^6 / (6! 2^5) of the spike's mass, which the decay e^{-s* tau} bounds by 5e-3 w^6.
/// The spike's tails beyond the window stay in the quadrature, so the moments use the zero's
/// own eta, even when it is below what the contour resolves.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    /// The zero, as u = ln q on its sheet.
    pub u: num_complex::Complex64,
    /// s* = |q_k|, the window's centre in s.
    pub centre_s: f64,
    /// W, the window's half-width in s.
    pub half_s: f64,
    /// The pole term's rule: the nodes s_j (ascending) and their c_j.
    pub nodes: [(f64, f64); WINDOW_NODES],
    residue: num_complex::Complex64,
    /// s* + q_k, from the zero's distance to the lip (no cancellation); the sign of its Im
    /// picks the branch of the window's logarithms.
    pub offset: num_complex::Complex64,
}

/// The pole term's Legendre sums of a window: node j's share is (1/pi) Im of the j-th, for a
/// zero q_k with residue R, `offset` = s* + q_k and half-width `half_s` (see [`Window`]).
pub(crate) fn window_pole_sums<T: WindowNumber>(
    residue: T,
    offset: T,
    half_s: f64,
) -> [T; WINDOW_NODES] {
    let z = offset * (-1.0 / half_s);
    let mut second_kind = [z; WINDOW_NODES];
    second_kind[0] = ((z + 1.0) / (z + -1.0)).ln() * 0.5;
    second_kind[1] = z * second_kind[0] + -1.0;
    for n in 1..WINDOW_NODES - 1 {
        second_kind[n + 1] = (z * second_kind[n] * (2 * n + 1) as f64
            - second_kind[n - 1] * n as f64)
            * (1.0 / (n + 1) as f64);
    }
    WINDOW_GAUSS.map(|(node, weight)| {
        let (mut previous, mut legendre) = (0.0, 1.0);
        let mut sum = second_kind[0] * weight * -1.0;
        for (n, q) in second_kind.iter().enumerate().skip(1) {
            (previous, legendre) = (
                legendre,
                ((2 * n - 1) as f64 * node * legendre - (n - 1) as f64 * previous) / n as f64,
            );
            sum = sum + *q * (-((2 * n + 1) as f64) * legendre * weight);
        }
        residue * sum
    })
}

impl Window {
    /// The window of the zero at u = ln q_k, with the residue R of M/D there (in q), where the
    /// nearest other feature of the integrand (another zero near the lip, a split) is `room`
    /// away in ln s: the window and its outer nodes stay within half of that, h - p being
    /// smooth only between features (but never narrower than ten times the zero's distance
    /// from the lip, or 1e-7).
    pub fn new(u: num_complex::Complex64, residue: num_complex::Complex64, room: f64) -> Self {
        let centre_s = u.re.exp();
        let distance = std::f64::consts::PI - u.im;
        // A zero on the lip itself (within rounding) is no pole, like one beyond it: its
        // spike's mass must then come from the far side, as the logarithm's branch decides.
        let eta = if distance == 0.0 {
            -1e-300 * centre_s
        } else {
            centre_s * distance.sin()
        };
        let half_width = WINDOW_HALF_WIDTH
            .min(0.25 * room)
            .max(1e-7)
            .max(10.0 * distance.abs());
        let half_s = centre_s * half_width;
        // s* + q_k = s* (1 - cos d) + i eta.
        let offset =
            num_complex::Complex64::new(2.0 * centre_s * (0.5 * distance).sin().powi(2), eta);
        let sums = window_pole_sums(residue, offset, half_s);
        let mut nodes = [(0.0, 0.0); WINDOW_NODES];
        for ((node, (z, _)), sum) in nodes.iter_mut().zip(WINDOW_GAUSS).zip(sums) {
            *node = (centre_s + half_s * z, sum.im / std::f64::consts::PI);
        }
        Self {
            u,
            centre_s,
            half_s,
            nodes,
            residue,
            offset,
        }
    }

    /// The window's centre in x = ln s.
    pub fn centre(&self) -> f64 {
        self.u.re
    }

    /// The window's ends in x = ln s.
    pub fn ends(&self) -> (f64, f64) {
        let relative = self.half_s / self.centre_s;
        (
            self.u.re + (-relative).ln_1p(),
            self.u.re + relative.ln_1p(),
        )
    }

    /// Half-width in x, for the grading of the panels beside the window.
    fn half_width(&self) -> f64 {
        self.half_s / self.centre_s
    }

    /// The pole term's share of the density in s: (1/pi) Im[R / (s + q_k)].
    fn pole_density(&self, s: f64) -> f64 {
        let zero = self.offset - self.centre_s;
        (self.residue / (zero + s)).im / std::f64::consts::PI
    }

    /// The regular part's rule: its nodes s* + W (-2, -1, 1, 2), all outside the window, each
    /// with its weight (in s).
    pub fn regular_nodes(&self) -> [(f64, f64); 4] {
        REGULAR_RULE.map(|(z, weight)| (self.centre_s + z * self.half_s, weight * self.half_s))
    }

    /// The regular part's nodes with their c: weight (h - p)(s), h the density in s.
    fn regular_part(&self, transform: &Transform) -> [(f64, f64); 4] {
        self.regular_nodes().map(|(s, weight)| {
            let h = transform.cut_density_log(s.ln()) / s;
            (s, weight * (h - self.pole_density(s)))
        })
    }
}

/// Largest ln s used: beyond it P(q) ~ s^3 would approach overflow.
const X_LIMIT: f64 = 200.0;

/// Builds the rule. `scale` is the size of G (for the tolerance); `features` are (ln s, width)
/// of near-lip zeros; `splits` extra panel boundaries.
pub(crate) fn cut_rule(
    transform: &Transform,
    scale: f64,
    features: &[(f64, f64)],
    splits: &[f64],
    windows: &[Window],
) -> Result<CutRule, SolveError> {
    let ends: Vec<(f64, f64)> = windows.iter().map(Window::ends).collect();
    let outside_windows = |x: f64| !ends.iter().any(|&(lo, hi)| x > lo && x < hi);
    let h = |x: f64| {
        if outside_windows(x) {
            transform.cut_density_log(x)
        } else {
            0.0
        }
    };
    let h_panel = |x: &[f64; BATCH], out: &mut [f64; BATCH], s: &mut [f64; BATCH]| {
        transform.cut_density_log_many(x, out, s);
        if !windows.is_empty() {
            for (out, &x) in out.iter_mut().zip(x) {
                if !outside_windows(x) {
                    *out = 0.0;
                }
            }
        }
    };
    let mut features = features.to_vec();
    features.extend(windows.iter().map(|w| (w.centre(), w.half_width())));
    let mut splits = splits.to_vec();
    splits.extend(ends.iter().flat_map(|&(lo, hi)| [lo, hi]));
    let splits = &splits[..];
    let features = &features[..];
    let g = transform.gamma;
    let tolerance = 1e-13 * scale;
    // Tails: h ~ s^(1+g) as s -> 0 and h ~ s^-(1+g) as s -> inf; integrate out until the
    // remaining tail, |h(x)| / (1 + g), is negligible.
    let mut centre_lo = 0.0f64;
    let mut centre_hi = 0.0f64;
    for &(x, _) in features {
        centre_lo = centre_lo.min(x);
        centre_hi = centre_hi.max(x);
    }
    for &x in splits {
        centre_lo = centre_lo.min(x);
        centre_hi = centre_hi.max(x);
    }
    let tail = |x: f64| h(x).abs() / (1.0 + g);
    let mut lo = centre_lo - 4.0;
    while lo > -X_LIMIT && !(tail(lo) < 0.05 * tolerance && tail(lo - 1.0) < 0.05 * tolerance) {
        lo -= 2.0;
    }
    let mut hi = centre_hi + 4.0;
    while hi < X_LIMIT && !(tail(hi) < 0.05 * tolerance && tail(hi + 1.0) < 0.05 * tolerance) {
        hi += 2.0;
    }

    // Initial partition: coarse panels plus graded refinement towards each feature.
    let mut edges: Vec<f64> = Vec::new();
    let coarse = 2.0;
    let mut x = lo;
    while x < hi {
        edges.push(x);
        x += coarse;
    }
    edges.push(hi);
    for &split in splits {
        if split > lo && split < hi {
            edges.push(split);
        }
    }
    for &(centre, width) in features {
        if centre <= lo || centre >= hi {
            continue;
        }
        edges.push(centre);
        let mut offset = width.max(1e-13);
        while offset < coarse {
            edges.push(centre - offset);
            edges.push(centre + offset);
            offset *= 3.0;
        }
    }
    edges.retain(|e| *e >= lo && *e <= hi);
    edges.sort_by(f64::total_cmp);
    edges.dedup_by(|a, b| (*a - *b).abs() < 1e-14 * (1.0 + a.abs()));

    let mut panels: Vec<Panel> = edges
        .windows(2)
        .map(|w| panel(&h_panel, w[0], w[1]))
        .collect();
    let max_panels = 400;
    // Panels this narrow resolve nothing more in double precision (the spike of a zero at
    // distance d from the lip is d wide); their error estimate is rounding noise.
    let splittable = |p: &Panel| p.hi - p.lo > 1e-12 * (1.0 + p.lo.abs());
    loop {
        let absolute: f64 = panels.iter().map(|p| p.absolute).sum();
        let target = tolerance.max(1e-13 * absolute);
        let (open_error, noise) = panels.iter().fold((0.0, 0.0), |(open, noise), p| {
            if splittable(p) {
                (open + p.error, noise)
            } else {
                (open, noise + p.error)
            }
        });
        if open_error <= target || panels.len() >= max_panels {
            if open_error + noise > 1e-9 * scale.max(absolute) {
                return Err(SolveError::Accuracy("branch-cut integral"));
            }
            break;
        }
        let (worst, _) = panels
            .iter()
            .enumerate()
            .filter(|(_, p)| splittable(p))
            .fold((0, -1.0), |best, (i, p)| {
                if p.error > best.1 {
                    (i, p.error)
                } else {
                    best
                }
            });
        let p = panels.swap_remove(worst);
        let mid = 0.5 * (p.lo + p.hi);
        panels.push(panel(&h_panel, p.lo, mid));
        panels.push(panel(&h_panel, mid, p.hi));
    }
    // Panels whose Gauss rule is already good enough (the tails, mostly) keep only their 7
    // Gauss nodes: fewer terms in every later sum, within half the tolerance overall.
    // The budget is judged against the force itself, not the residues (which can be far larger
    // and cancel, near a double pole); G'(0+) measures the scaled force's size.
    let force_size = transform.initial_slope().abs();
    let mut budget = 0.5 * 1e-13 * scale.min(force_size);
    let mut by_gap: Vec<usize> = (0..panels.len()).collect();
    by_gap.sort_unstable_by(|&a, &b| panels[a].gauss_gap.total_cmp(&panels[b].gauss_gap));
    let mut gauss_only = vec![false; panels.len()];
    for i in by_gap {
        if panels[i].gauss_gap > budget {
            break;
        }
        budget -= panels[i].gauss_gap;
        gauss_only[i] = true;
    }
    let mut order: Vec<usize> = (0..panels.len()).collect();
    order.sort_unstable_by(|&a, &b| panels[a].lo.total_cmp(&panels[b].lo));
    let mut nodes: Vec<(f64, f64)> = Vec::with_capacity(15 * panels.len() + windows.len());
    for i in order {
        let chosen: &[(f64, f64)] = if gauss_only[i] {
            &panels[i].gauss_nodes
        } else {
            &panels[i].nodes
        };
        nodes.extend(chosen.iter().filter(|&&(_, c)| c != 0.0));
    }
    // |e^{-s tau}| <= 1: leaving out nodes of total weight W changes G by at most W. The
    // far tails carry weights far below the tolerance: trim each end within a twentieth of it.
    let negligible = 0.05 * 1e-13 * scale.min(force_size);
    let trim = |weights: &mut dyn Iterator<Item = f64>| {
        let mut dropped = 0.0;
        weights
            .take_while(|w| {
                dropped += w.abs();
                dropped <= negligible
            })
            .count()
    };
    let low = trim(&mut nodes.iter().map(|n| n.1));
    let high = trim(&mut nodes[low..].iter().rev().map(|n| n.1));
    nodes.truncate(nodes.len() - high);
    nodes.drain(..low);
    for w in windows {
        for (s, c) in w.nodes.iter().chain(&w.regular_part(transform)) {
            let at = nodes.partition_point(|n| n.0 < *s);
            nodes.insert(at, (*s, *c));
        }
    }
    if nodes.iter().any(|(s, c)| !s.is_finite() || !c.is_finite()) {
        return Err(SolveError::NonFinite("branch-cut integrand"));
    }
    Ok(CutRule {
        s: nodes.iter().map(|n| n.0).collect(),
        c: nodes.iter().map(|n| n.1).collect(),
        windows: windows.to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronrod_rule_is_exact_to_degree_22_and_gauss_to_13() {
        for degree in 0..=24u32 {
            let f = |x: f64| x.powi(degree as i32) + 0.5 * x.powi(degree.saturating_sub(1) as i32);
            let exact = |d: u32| {
                if d % 2 == 1 {
                    0.0
                } else {
                    2.0 / (d as f64 + 1.0)
                }
            };
            let expected = exact(degree) + 0.5 * exact(degree.saturating_sub(1));
            let batch = |x: &[f64; BATCH], out: &mut [f64; BATCH], s: &mut [f64; BATCH]| {
                for ((out, s), &x) in out.iter_mut().zip(s.iter_mut()).zip(x) {
                    *out = f(x);
                    *s = x.exp();
                }
            };
            let p = panel(&batch, -1.0, 1.0);
            let gauss: f64 = (0..4)
                .map(|i| {
                    let x = KRONROD_NODES[2 * i + 1];
                    let w = GAUSS_WEIGHTS[i];
                    if x == 0.0 {
                        w * f(0.0)
                    } else {
                        w * (f(x) + f(-x))
                    }
                })
                .sum();
            if degree <= 22 {
                assert!(
                    (p.integral() - expected).abs() < 1e-14,
                    "Kronrod degree {degree}"
                );
            }
            if degree <= 13 {
                assert!((gauss - expected).abs() < 1e-14, "Gauss degree {degree}");
            }
            if degree == 24 {
                assert!(
                    (p.integral() - expected).abs() > 1e-12,
                    "degree 24 should not be exact"
                );
            }
        }
    }
}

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

use super::transform::Transform;
use super::SolveError;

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
    /// (x, Kronrod weight times h(x)).
    nodes: [(f64, f64); 15],
    /// (x, Gauss weight times h(x)) at the 7 Gauss nodes among them.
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

/// The integrand at the 15 abscissas of a panel, all at once (so that its loop vectorises).
type Integrand<'a> = dyn Fn(&[f64; 15], &mut [f64; 15]) + 'a;

fn panel(h: &Integrand<'_>, lo: f64, hi: f64) -> Panel {
    let centre = 0.5 * (lo + hi);
    let half = 0.5 * (hi - lo);
    let mut nodes = [(0.0, 0.0); 15];
    let mut gauss_nodes = [(0.0, 0.0); 7];
    let mut weights = [0.0; 15];
    let mut abscissas = [0.0; 15];
    let mut values = [0.0; 15];
    let mut gauss = 0.0;
    // Ascending abscissas: -x_0 .. -x_6, 0, x_6 .. x_0 (x_i from the end of KRONROD_NODES).
    let side = |k: usize| if k < 7 { (k, -1.0) } else { (14 - k, 1.0) };
    for (k, x) in abscissas.iter_mut().enumerate() {
        let (i, sign) = side(k);
        *x = centre + sign * half * KRONROD_NODES[i];
    }
    h(&abscissas, &mut values);
    let mut g = 0;
    for k in 0..15 {
        let (i, _) = side(k);
        let x = abscissas[k];
        let value = values[k];
        let weight = KRONROD_WEIGHTS[i] * half;
        nodes[k] = (x, weight * value);
        weights[k] = weight;
        if i % 2 == 1 {
            let contribution = GAUSS_WEIGHTS[i / 2] * half * value;
            gauss_nodes[g] = (x, contribution);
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
        spread * (200.0 * raw / spread).powf(1.5).min(1.0)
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
    /// The windows whose spikes are single nodes of the rule (at their `node_s`): their
    /// coefficients are not w h(s), which the derivatives must know.
    pub windows: Vec<Window>,
}

/// Zeros closer than this to the lip (in u = ln q) are handled by a [`Window`].
pub(crate) const WINDOW_DISTANCE: f64 = 1e-6;
/// Least half-width in ln s of the window around such a zero; ten times the zero's distance
/// when that is more, so the spike's core is inside.
const WINDOW_HALF_WIDTH: f64 = 1e-7;

/// A zero of D at distance d < `WINDOW_DISTANCE` from the lip: its spike is narrower than
/// double precision can resolve (D is computed there with a relative error of order
/// 1e-16 / d), so the integrand is left out of |ln s - ln s*| < w and the spike's exact mass
/// over that window is added as one node:
///
/// ```text
/// F ~ R / (q - q_k) near q_k = -s* + i eta  (eta > 0 on the principal sheet, < 0 beyond)
/// -(1/pi) int_window Im[R / (-s - q_k)] ds = -(2/pi) atan(W / |eta|) sign(eta) Re R
/// ```
///
/// (the odd part, from Im R, cancels over the symmetric window). The spike's tails beyond the
/// window stay in the quadrature, so the mass must use the zero's own eta, even when it is
/// below what the contour resolves. What h has besides the pole term over the window is added
/// by the trapezoid rule on the window's edges (smooth there, on the window's scale).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    /// The zero, as u = ln q on its sheet.
    pub u: num_complex::Complex64,
    /// Half-width of the window in x = ln s (its centre is ln |q| = Re u).
    pub half_width: f64,
    /// The node that carries the window's mass.
    pub node_s: f64,
    node_c: f64,
    zero: num_complex::Complex64,
    residue: num_complex::Complex64,
}

impl Window {
    /// The window of the zero at u = ln q_k, with the residue R of M/D there (in q).
    pub fn new(u: num_complex::Complex64, residue: num_complex::Complex64) -> Self {
        let s_star = u.re.exp();
        let eta = s_star * (std::f64::consts::PI - u.im).sin();
        let half_width = WINDOW_HALF_WIDTH.max(10.0 * (std::f64::consts::PI - u.im).abs());
        let half_s = s_star * half_width;
        let mass = -(2.0 / std::f64::consts::PI)
            * (half_s / eta.abs()).atan()
            * if eta > 0.0 { 1.0 } else { -1.0 }
            * residue.re;
        Self {
            u,
            half_width,
            node_s: s_star,
            node_c: mass,
            zero: num_complex::Complex64::new(-s_star * (std::f64::consts::PI - u.im).cos(), eta),
            residue,
        }
    }

    /// The window's centre in x = ln s.
    pub fn centre(&self) -> f64 {
        self.u.re
    }

    /// The pole term's share of h at x = ln s: -(1/pi) Im[R / (-s - q_k)] s.
    fn pole_part(&self, x: f64) -> f64 {
        let s = x.exp();
        let term = self.residue / (num_complex::Complex64::new(-s, 0.0) - self.zero);
        -term.im * s / std::f64::consts::PI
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
    let outside_windows = |x: f64| {
        !windows
            .iter()
            .any(|w| (x - w.centre()).abs() < w.half_width)
    };
    let h = |x: f64| {
        if outside_windows(x) {
            transform.cut_density_log(x)
        } else {
            0.0
        }
    };
    let h_panel = |x: &[f64; 15], out: &mut [f64; 15]| {
        transform.cut_density_log_many(x, out);
        if !windows.is_empty() {
            for (out, &x) in out.iter_mut().zip(x) {
                if !outside_windows(x) {
                    *out = 0.0;
                }
            }
        }
    };
    let mut features = features.to_vec();
    features.extend(windows.iter().map(|w| (w.centre(), w.half_width)));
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
        nodes.extend(
            chosen
                .iter()
                .filter(|&&(_, c)| c != 0.0)
                .map(|&(x, c)| (x.exp(), c)),
        );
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
        // The rest of h over the window, by the trapezoid on its edges.
        let regular = w.half_width
            * [w.centre() - w.half_width, w.centre() + w.half_width]
                .iter()
                .map(|&x| transform.cut_density_log(x) - w.pole_part(x))
                .sum::<f64>();
        let at = nodes.partition_point(|n| n.0 < w.node_s);
        nodes.insert(at, (w.node_s, w.node_c + regular));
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
            let batch = |x: &[f64; 15], out: &mut [f64; 15]| {
                for (out, &x) in out.iter_mut().zip(x) {
                    *out = f(x);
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

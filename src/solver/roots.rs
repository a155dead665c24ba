//! Zeros of the characteristic function: counted by the argument principle, located by Newton.
//!
//! For gamma < 1 the principal sheet |arg q| < pi is the strip |Im u| < pi of u = ln q, where
//! D(e^u) is analytic. D is real and positive for q > 0 and D(conj q) = conj D(q), so the zeros
//! come in conjugate pairs and the number in the upper half is
//!
//! ```text
//! m = (1 / 2 pi) * [change of arg D along the boundary of [u0, u1] x [0, pi]]
//! ```
//!
//! (the bottom edge, q > 0, contributes nothing). The arg is followed along each edge with
//! adaptive bisection until consecutive values differ by less than pi/6 in phase, except on the
//! right edge, the arc |q| = e^u1, where it is known in closed form once |L| < |P rho| / 2 is
//! shown there (`right_edge_phase`; tracked like the others otherwise). u0 and u1
//! are chosen so that no zero lies outside |q| in (e^u0, e^u1); the top edge is the upper lip
//! of the cut and its refinements mark near-lip zeros on either sheet, which the cut
//! quadrature then resolves.
//!
//! For gamma = 1, f_hat is a polynomial (no cut) and all its roots are found by Aberth's method.

use super::error::SolveError;
use super::transform::{modulus, polynomial_and_derivative, Transform};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Phase change between consecutive contour samples above which the segment is split.
const MAX_PHASE_STEP: f64 = PI / 6.0;

/// Roots of a real polynomial (ascending coefficients, nonzero leading one) by Aberth's method.
pub(crate) fn polynomial_roots(coefficients: &[f64]) -> Result<Vec<Complex64>, SolveError> {
    let n = coefficients.len() - 1;
    if n == 0 {
        return Ok(Vec::new());
    }
    let lead = coefficients[n];
    let monic: Vec<f64> = coefficients.iter().map(|c| c / lead).collect();
    // Cauchy bound for the starting circle.
    let bound = 1.0 + monic[..n].iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let lower = {
        // Roots are at least |a0| / (|a0| + max|a_k|) in modulus.
        let a0 = monic[0].abs();
        let rest = monic[1..].iter().fold(0.0f64, |m, c| m.max(c.abs()));
        a0 / (a0 + rest)
    };
    let radius = (bound * lower).sqrt();
    let mut z: Vec<Complex64> = (0..n)
        .map(|k| Complex64::from_polar(radius, 2.0 * PI * (k as f64 + 0.25) / n as f64 + 0.4))
        .collect();
    for _ in 0..500 {
        let mut largest_step = 0.0f64;
        for i in 0..n {
            let (f, df) = polynomial_and_derivative(&monic, z[i]);
            if f == Complex64::new(0.0, 0.0) {
                continue;
            }
            let ratio = f / df;
            let repulsion: Complex64 = (0..n)
                .filter(|&j| j != i)
                .map(|j| (z[i] - z[j]).inv())
                .sum();
            let step = ratio / (Complex64::new(1.0, 0.0) - ratio * repulsion);
            if step.is_finite() {
                z[i] -= step;
                largest_step =
                    largest_step.max(modulus(step) / modulus(z[i]).max(f64::MIN_POSITIVE));
            }
        }
        if largest_step < 1e-15 {
            break;
        }
    }
    // Newton polish on the original polynomial.
    for root in z.iter_mut() {
        for _ in 0..3 {
            let (f, df) = polynomial_and_derivative(coefficients, *root);
            let step = f / df;
            if step.is_finite() {
                *root -= step;
            }
        }
        if root.im.abs() < 1e-14 * root.norm() {
            root.im = 0.0;
        }
    }
    if z.iter().any(|r| !r.is_finite()) {
        return Err(SolveError::NoConvergence(
            "roots of the characteristic polynomial",
        ));
    }
    Ok(z)
}

/// The contour samples of the top edge (upper lip) in ascending ln s, with D there.
pub(crate) struct LipSamples {
    pub x: Vec<f64>,
    pub d: Vec<Complex64>,
}

/// Follows arg D along the straight segment from `from` to `to` in the u-plane.
///
/// A piece is accepted when the phase changes by at most `MAX_PHASE_STEP` across it and it is
/// shorter than the Newton distance |D / D'| at both of its ends, an estimate of the distance
/// to the nearest zero: two zeros close to the contour cannot then hide inside one piece with
/// phase changes that add up to a whole turn.
fn phase_change(
    transform: &Transform,
    from: Complex64,
    to: Complex64,
    pieces: usize,
    mut record: Option<&mut Vec<(Complex64, Complex64)>>,
    mut on_cut: Option<&mut Vec<Complex64>>,
) -> Result<f64, SolveError> {
    // D has a pole where rho has one, just beyond the lip when gamma is near 1: there |D/D'|
    // no longer bounds the distance to the nearest zero (the pole's term cancels the zero's in
    // D'/D), so pieces are also kept shorter than half their distance to that pole.
    let rho_pole = transform.rho_pole_log();
    let value = |u: Complex64| {
        let v = transform.at_log(u);
        let reach = (modulus(v.d) / modulus(v.d_du)).min(0.5 * modulus(u - rho_pole));
        (v.d, reach)
    };
    let mut total = 0.0;
    type Piece = (
        Complex64,
        (Complex64, f64),
        Complex64,
        (Complex64, f64),
        u32,
    );
    let mut stack: Vec<Piece> = Vec::new();
    let point = |k: usize| from + (to - from) * (k as f64 / pieces as f64);
    let mut previous = (point(0), value(point(0)));
    if let Some(r) = record.as_deref_mut() {
        r.push((previous.0, previous.1 .0));
    }
    for k in 1..=pieces {
        let next = (point(k), value(point(k)));
        stack.push((previous.0, previous.1, next.0, next.1, 0));
        while let Some((ua, va, ub, vb, depth)) = stack.pop() {
            // arg(vb / va) without the division; the quotient only if the product overflows.
            let mut turn = vb.0 * va.0.conj();
            if !(turn.re.is_finite() && turn.im.is_finite()) {
                turn = vb.0 / va.0;
            }
            let step = turn.im.atan2(turn.re);
            if !step.is_finite() {
                return Err(SolveError::NonFinite(
                    "characteristic function on the contour",
                ));
            }
            let length = modulus(ub - ua);
            if step.abs() <= MAX_PHASE_STEP && length <= va.1.min(vb.1) {
                total += step;
                if let Some(r) = record.as_deref_mut() {
                    r.push((ub, vb.0));
                }
                continue;
            }
            if depth > 60 || length < 1e-13 * (1.0 + ua.norm()) {
                if let Some(found) = on_cut.as_deref_mut() {
                    found.push((ua + ub) * 0.5);
                }
                return Err(SolveError::ZeroOnContour);
            }
            let um = (ua + ub) * 0.5;
            let vm = value(um);
            // Second half first on the stack so the first half is processed first.
            stack.push((um, vm, ub, vb, depth + 1));
            stack.push((ua, va, um, vm, depth + 1));
        }
        previous = next;
    }
    Ok(total)
}

/// The phase change along the top edge (the upper lip) from u1 + i pi to u0 + i pi, with its
/// samples in ascending ln s. A zero on the cut itself, closer to it than rounding can resolve,
/// is stepped around through the principal sheet by a dent of depth 1e-8, which leaves it
/// outside the contour; its positions are returned too.
#[allow(clippy::type_complexity)]
fn top_edge(
    t: &Transform,
    u0: f64,
    u1: f64,
    pieces: usize,
) -> Result<(f64, Vec<(Complex64, Complex64)>, Vec<Complex64>), SolveError> {
    let mut dents: Vec<f64> = Vec::new();
    'retry: for _ in 0..8 {
        dents.sort_by(|a, b| b.total_cmp(a));
        let radius = |x: f64| 1e-8 * (1.0 + x.abs());
        let mut path = vec![Complex64::new(u1, PI)];
        for &x in &dents {
            let r = radius(x);
            path.push(Complex64::new(x + r, PI));
            path.push(Complex64::new(x + r, PI - r));
            path.push(Complex64::new(x - r, PI - r));
            path.push(Complex64::new(x - r, PI));
        }
        path.push(Complex64::new(u0, PI));
        let mut total = 0.0;
        let mut lip = Vec::new();
        for leg in path.windows(2) {
            let (a, b) = (leg[0], leg[1]);
            let along_lip = a.im == PI && b.im == PI;
            let n = if along_lip {
                ((pieces as f64 * (a.re - b.re) / (u1 - u0)).ceil() as usize).max(1)
            } else {
                1
            };
            let mut unresolved = Vec::new();
            let record = if along_lip { Some(&mut lip) } else { None };
            match phase_change(t, a, b, n, record, Some(&mut unresolved)) {
                Ok(change) => total += change,
                Err(SolveError::ZeroOnContour) if along_lip && !unresolved.is_empty() => {
                    dents.extend(unresolved.iter().map(|u| u.re));
                    continue 'retry;
                }
                Err(e) => return Err(e),
            }
        }
        lip.reverse();
        let located = dents.iter().map(|&x| Complex64::new(x, PI)).collect();
        return Ok((total, lip, located));
    }
    Err(SolveError::ZeroOnContour)
}

/// Number of zeros of D in the open rectangle (u0, u1) x (y0, y1) of the u-plane.
fn count_in_rectangle(
    transform: &Transform,
    u0: f64,
    u1: f64,
    y0: f64,
    y1: f64,
) -> Result<usize, SolveError> {
    let corners = [
        Complex64::new(u0, y0),
        Complex64::new(u1, y0),
        Complex64::new(u1, y1),
        Complex64::new(u0, y1),
    ];
    let mut total = 0.0;
    for i in 0..4 {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        let pieces = (((b - a).norm() / 0.5).ceil() as usize).clamp(4, 400);
        total += phase_change(transform, a, b, pieces, None, None)?;
    }
    winding_number(total)
}

fn winding_number(total_phase: f64) -> Result<usize, SolveError> {
    let turns = total_phase / (2.0 * PI);
    let rounded = turns.round();
    if (turns - rounded).abs() > 0.05 || rounded < 0.0 {
        return Err(SolveError::ZeroOnContour);
    }
    Ok(rounded as usize)
}

/// Newton's method on D(e^u) inside the strip 0 < Im u < y_max; steps that would leave it are
/// shortened, so zeros hugging the lip are reached from inside. `None` if it does not converge.
fn newton(transform: &Transform, start: Complex64, y_max: f64) -> Option<Complex64> {
    let mut u = start;
    for _ in 0..100 {
        let v = transform.at_log(u);
        let mut step = v.d / v.d_du;
        if !step.is_finite() {
            return None;
        }
        if step.norm() > 1.0 {
            step = step / step.norm();
        }
        let mut next = u - step;
        let mut halvings = 0;
        while next.im <= 0.0 || next.im >= y_max {
            step *= 0.5;
            next = u - step;
            halvings += 1;
            if halvings > 60 {
                return None;
            }
        }
        u = next;
        if u.re.abs() > 700.0 {
            return None;
        }
        if step.norm() < 1e-15 * (1.0 + u.norm()) {
            break;
        }
    }
    let v = transform.at_log(u);
    (v.d.norm() <= 1e-10 * v.magnitude).then_some(u)
}

/// Where the zeros of D (gamma < 1) are, and where the cut integrand needs care.
pub(crate) struct Zeros {
    /// Zeros in the upper half of the principal sheet, as u = ln q with 0 < Im u < pi.
    pub upper: Vec<Complex64>,
    /// Zeros within distance 1 of the upper lip Im u = pi, on the principal or the second sheet.
    pub near_lip: Vec<Complex64>,
    /// Zeros on the cut itself, within rounding: neither counted nor poles; see `Window`.
    pub on_cut: Vec<Complex64>,
    /// Stretches (ln s, width) of the lip where D varies fast for no zero located nearby.
    pub lip_features: Vec<(f64, f64)>,
}

/// Finds all zeros of D on the principal sheet (gamma < 1).
pub(crate) fn fractional_zeros(transform: &Transform) -> Result<Zeros, SolveError> {
    let t = transform;
    let (u0, u1) = contour_radii(t);

    // Boundary of [u0, u1] x [0, pi]: right edge up, top edge (lip) leftwards, left edge down.
    let mut total = match right_edge_phase(t, u1) {
        Some(change) => change,
        None => phase_change(
            t,
            Complex64::new(u1, 0.0),
            Complex64::new(u1, PI),
            24,
            None,
            None,
        )?,
    };
    let top_pieces = (((u1 - u0) / 0.5).ceil() as usize).clamp(8, 2000);
    let (top, lip, on_cut) = top_edge(t, u0, u1, top_pieces)?;
    total += top;
    // Inside the inner radius D stays within half of D(0) and |D / D'| is large: one piece,
    // split only where the phase or the Newton distance asks for it.
    total += phase_change(
        t,
        Complex64::new(u0, PI),
        Complex64::new(u0, 0.0),
        1,
        None,
        None,
    )?;
    let count = winding_number(total)?;

    let samples = LipSamples {
        x: lip.iter().map(|(u, _)| u.re).collect(),
        d: lip.iter().map(|(_, d)| *d).collect(),
    };
    let coarse = (u1 - u0) / top_pieces as f64;
    let lip_features = lip_features(&samples, coarse);

    let mut upper: Vec<Complex64> = Vec::new();
    let consider = |candidate: Option<Complex64>, upper: &mut Vec<Complex64>| {
        if let Some(u) = candidate {
            if u.re > u0
                && u.re < u1
                && !upper
                    .iter()
                    .any(|z| (z - u).norm() < 1e-7 * (1.0 + u.norm()))
            {
                upper.push(u);
            }
        }
    };
    // Zeros on the cut within rounding were stepped around and are not counted (see
    // `top_edge`); Newton may still land on them from inside.
    let dented = |u: &Complex64| {
        on_cut
            .iter()
            .any(|z| (z.re - u.re).abs() < 1e-7 * (1.0 + u.re.abs()) && PI - u.im < 1e-7)
    };
    let enough = |upper: &[Complex64]| upper.iter().filter(|u| !dented(u)).count() >= count;
    // Starts: the cubics that D tends to for frozen rho, then the near-lip features. Each
    // cubic is solved only when the starts before it have not found every zero.
    'cubics: for rho in [t.xi, 1.0, 0.5 * (1.0 + t.xi)] {
        if enough(&upper) {
            break;
        }
        for q in frozen_cubic_roots(t, Complex64::new(rho, 0.0))? {
            let start = if q.im > 0.0 {
                q.ln()
            } else if q.im == 0.0 && q.re < 0.0 {
                Complex64::new((-q.re).ln(), PI - 0.05)
            } else {
                continue;
            };
            if enough(&upper) {
                break 'cubics;
            }
            consider(newton(t, start, PI), &mut upper);
        }
    }
    for &(x, width) in &lip_features {
        if enough(&upper) {
            break;
        }
        let start = Complex64::new(x, PI - 0.5 * width.min(1.0));
        consider(newton(t, start, PI), &mut upper);
    }
    upper.retain(|u| !dented(u));
    if upper.len() < count {
        upper = isolate(t, u0, u1, 0.0, PI, count, 0)?;
        upper.retain(|u| !dented(u));
    }
    if upper.len() != count {
        return Err(SolveError::ZeroCount {
            counted: count,
            found: upper.len(),
        });
    }
    // Exact positions of the zeros near the lip, on either sheet, for the cut quadrature.
    let mut near_lip: Vec<Complex64> = upper.iter().filter(|u| PI - u.im < 1.0).copied().collect();
    let mut cut_zeros = Vec::new();
    for start in on_cut {
        for offset in [-1e-10, 1e-10] {
            if let Some(u) = newton(t, start + Complex64::new(0.0, offset), 2.0 * PI) {
                if (u.im - PI).abs() < 1e-9
                    && !cut_zeros.iter().any(|z: &Complex64| (z - u).norm() < 1e-9)
                {
                    cut_zeros.push(u);
                }
                break;
            }
        }
    }
    let mut unexplained = Vec::new();
    for &(x, width) in &lip_features {
        let known = |position: f64, size: f64, near_lip: &[Complex64]| {
            near_lip
                .iter()
                .any(|u| (u.re - position).abs() < 3.0 * size.max((u.im - PI).abs()))
        };
        if known(x, width, &near_lip) {
            continue;
        }
        match newton(t, Complex64::new(x, PI + 0.5 * width.min(1.0)), 2.0 * PI)
            .filter(|u| u.im > PI && u.im - PI < 1.0)
        {
            Some(u) if !known(u.re, 0.0, &near_lip) => near_lip.push(u),
            Some(_) => {}
            None => unexplained.push((x, width)),
        }
    }
    Ok(Zeros {
        upper,
        near_lip,
        on_cut: cut_zeros,
        lip_features: unexplained,
    })
}

/// ln of the inner and outer radii of the counting contour: no zero of D lies outside them.
fn contour_radii(t: &Transform) -> (f64, f64) {
    let g = t.gamma;
    // Outer radius: beyond it |P rho| > |L| everywhere on the sheet (see the module docs).
    let b_sum = t.b1 + t.b2;
    let rho_floor = if g <= 0.5 { 1.0 } else { (g * PI).sin() };
    let terms = 1.0 + b_sum + (t.l[1] + t.l[0]).sqrt() / t.xi.sqrt() + t.l[0].cbrt();
    let outer = (1e3 * terms).max(
        (4.0 * (1.0 + t.c) * (t.l[1] + t.l[0] + 1.0) / rho_floor).powf(1.0 / (2.0 - g)) * 10.0,
    );
    // Inner radius: |D(q) - D(0)| < D(0) / 2 inside it.
    let d0 = t.l[0];
    let slope = t.p[1] + t.l[1] + 1.0;
    // rho has its pole and zero at |q| = c^(-1/g) and a^(-1/g), where D can vanish too.
    let rho_radius = t.c.powf(-1.0 / g).min(t.a.powf(-1.0 / g));
    let inner = (1e-3 * d0 / slope).min(1e-3).min(1e-3 * rho_radius);
    (inner.ln(), outer.ln())
}

/// The phase change of D along the right edge, the arc q = R e^{i theta}, theta from 0 to pi,
/// in closed form, when |L| < |P rho| / 2 can be shown on the whole arc; `None` otherwise (the
/// edge is then tracked like the others).
///
/// With D = P rho (1 + w), w = L / (P rho), the change is the sum of three:
///
/// - P(q) = q (q + b1)(q + b2) (or q (q + b)): for R > b each factor stays in the closed upper
///   half-plane and goes from the positive to the negative axis, so each turns by pi exactly;
/// - rho = (1 + a x) / (1 + c x), x = q^g = R^g e^{i g theta}: both factors stay in the upper
///   half-plane too (g theta < pi) and start on the positive axis, so the change is
///   arg(1 + a X) - arg(1 + c X) at the end X = R^g e^{i g pi};
/// - 1 + w stays in the right half-plane when |w| < 1 and starts positive: arg(1 + w) at the
///   end.
///
/// The bound: |P| >= R (R - b1)(R - b2) on the arc, |1 + a x| is least at the arc's end (its
/// square, 1 + 2 a r cos(phi) + (a r)^2, falls with phi on [0, pi]), |1 + c x| <= 1 + c R^g and
/// |L| <= l0 + l1 R. The factor 2 keeps w away from -1 by more than rounding can move it.
fn right_edge_phase(t: &Transform, u1: f64) -> Option<f64> {
    let radius = u1.exp();
    if radius <= t.b1.max(t.b2) {
        return None;
    }
    let p_floor = if t.p_degree == 3 {
        radius * (radius - t.b1) * (radius - t.b2)
    } else {
        radius * (radius - t.b1)
    };
    let power = (t.gamma * u1).exp();
    let end_x = Complex64::new(power * t.lip_cos, power * t.lip_sin);
    let relaxing = end_x * t.a + 1.0;
    let rho_floor = modulus(relaxing) / (1.0 + t.c * power);
    let l_ceiling = t.l[0].abs() + t.l[1].abs() * radius;
    // A NaN bound fails the test too.
    let shown = p_floor * rho_floor > 2.0 * l_ceiling;
    if !shown {
        return None;
    }
    let end = Complex64::new(-radius, 0.0);
    let p_end: f64 = t.p[..=t.p_degree]
        .iter()
        .rev()
        .fold(0.0, |acc, &c| acc * -radius + c);
    let retarding = end_x * t.c + 1.0;
    let w_end = (Complex64::new(t.l[0], 0.0) + end * t.l[1]) / (relaxing / retarding * p_end);
    Some(t.p_degree as f64 * PI + relaxing.arg() - retarding.arg() + (w_end + 1.0).arg())
}

/// Recursive bisection of a rectangle with the argument principle until each part holds one
/// zero that Newton's method finds inside it.
fn isolate(
    t: &Transform,
    u0: f64,
    u1: f64,
    y0: f64,
    y1: f64,
    count: usize,
    depth: u32,
) -> Result<Vec<Complex64>, SolveError> {
    if count == 0 {
        return Ok(Vec::new());
    }
    if count == 1 {
        let centre = Complex64::new(0.5 * (u0 + u1), 0.5 * (y0 + y1));
        if let Some(u) = newton(t, centre, PI) {
            if u.re > u0 && u.re < u1 && u.im > y0 && u.im < y1 {
                return Ok(vec![u]);
            }
        }
    }
    if depth > 60 {
        return Err(SolveError::MultipleZero);
    }
    // Split the longer side (slightly off centre, away from symmetric zeros).
    let halves = if u1 - u0 > y1 - y0 {
        let mid = 0.5 * (u0 + u1) + 1e-3 * (u1 - u0);
        [(u0, mid, y0, y1), (mid, u1, y0, y1)]
    } else {
        let mid = 0.5 * (y0 + y1) + 1e-3 * (y1 - y0);
        [(u0, u1, y0, mid), (u0, u1, mid, y1)]
    };
    let (a0, a1, b0, b1) = halves[0];
    let first = count_in_rectangle(t, a0, a1, b0, b1)?;
    let mut found = Vec::new();
    for ((x0, x1, z0, z1), n) in halves.into_iter().zip([first, count.saturating_sub(first)]) {
        found.extend(isolate(t, x0, x1, z0, z1, n, depth + 1)?);
    }
    Ok(found)
}

/// Roots of P(q) rho + L(q) for a fixed value of rho.
pub(crate) fn frozen_cubic_roots(
    t: &Transform,
    rho: Complex64,
) -> Result<Vec<Complex64>, SolveError> {
    // rho is real here, so the polynomial is real.
    let mut coefficients: Vec<f64> = t.p[..=t.p_degree].iter().map(|c| c * rho.re).collect();
    coefficients[0] += t.l[0];
    coefficients[1] += t.l[1];
    polynomial_roots(&coefficients)
}

/// Stretches of the lip where the contour tracking had to refine: a zero of D lies near them.
fn lip_features(samples: &LipSamples, coarse: f64) -> Vec<(f64, f64)> {
    let mut features = Vec::new();
    let n = samples.x.len();
    let mut i = 1;
    while i < n {
        let width = samples.x[i] - samples.x[i - 1];
        if width < 0.26 * coarse {
            // A run of refined segments: take the sample of least |D| as its centre.
            let start = i - 1;
            while i < n && samples.x[i] - samples.x[i - 1] < 0.26 * coarse {
                i += 1;
            }
            let end = i - 1;
            let (centre, _) = (start..=end).map(|k| (k, samples.d[k].norm())).fold(
                (start, f64::INFINITY),
                |best, c| if c.1 < best.1 { c } else { best },
            );
            let finest = (start + 1..=end)
                .map(|k| samples.x[k] - samples.x[k - 1])
                .fold(f64::INFINITY, f64::min);
            features.push((samples.x[centre], finest.max(1e-12)));
        }
        i += 1;
    }
    features
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scaled transforms over the ranges the solver meets: equal and unequal damping, gamma
    /// from 0.05 to 0.99, xi from 0.01 to 0.99, relaxation times over eight decades.
    fn sweep() -> Vec<Transform> {
        let mut transforms = Vec::new();
        for &(b1, b2) in &[
            (0.3, 0.3),
            (0.05, 2.0),
            (1.5, 0.02),
            (4.0, 4.0),
            (1e-3, 0.7),
        ] {
            for &(w1, w2) in &[(0.5, 0.5), (0.9, 0.05), (0.01, 0.8)] {
                for &gamma in &[0.05, 0.35, 0.5, 0.6, 0.85, 0.99] {
                    for &xi in &[0.01, 0.4, 0.88, 0.99] {
                        for &tau in &[1e-4, 0.05, 1.0, 30.0, 1e4] {
                            transforms
                                .push(Transform::new(b1, b2, w1, w2, -0.5, 3.0, gamma, xi, tau));
                        }
                    }
                }
            }
        }
        transforms
    }

    #[test]
    fn the_right_edge_in_closed_form_agrees_with_the_tracked_phase() {
        let mut closed = 0;
        let transforms = sweep();
        for t in &transforms {
            let (_, u1) = contour_radii(t);
            let Some(change) = right_edge_phase(t, u1) else {
                continue;
            };
            closed += 1;
            let tracked = phase_change(
                t,
                Complex64::new(u1, 0.0),
                Complex64::new(u1, PI),
                24,
                None,
                None,
            )
            .expect("tracked");
            assert!(
                (change - tracked).abs() < 1e-9,
                "{t:?}: closed form {change}, tracked {tracked}"
            );
        }
        // The closed form is the rule, the tracking the exception.
        assert!(
            closed * 10 >= transforms.len() * 9,
            "{closed} of {}",
            transforms.len()
        );
    }
}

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
//! adaptive bisection until consecutive values differ by less than pi/6 in phase. u0 and u1
//! are chosen so that no zero lies outside |q| in (e^u0, e^u1); the top edge is the upper lip
//! of the cut and its refinements mark near-lip zeros on either sheet, which the cut
//! quadrature then resolves.
//!
//! For gamma = 1, f_hat is a polynomial (no cut) and all its roots are found by Aberth's method.

use super::transform::{polynomial_and_derivative, Transform};
use super::SolveError;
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
                largest_step = largest_step.max(step.norm() / z[i].norm().max(f64::MIN_POSITIVE));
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
fn phase_change(
    transform: &Transform,
    from: Complex64,
    to: Complex64,
    pieces: usize,
    mut record: Option<&mut Vec<(Complex64, Complex64)>>,
) -> Result<f64, SolveError> {
    let value = |u: Complex64| transform.at_log(u).d;
    let mut total = 0.0;
    let mut stack: Vec<(Complex64, Complex64, Complex64, Complex64, u32)> = Vec::new();
    let point = |k: usize| from + (to - from) * (k as f64 / pieces as f64);
    let mut previous = (point(0), value(point(0)));
    if let Some(r) = record.as_deref_mut() {
        r.push(previous);
    }
    for k in 1..=pieces {
        let next = (point(k), value(point(k)));
        stack.push((previous.0, previous.1, next.0, next.1, 0));
        while let Some((ua, da, ub, db, depth)) = stack.pop() {
            let step = (db / da).arg();
            if !step.is_finite() {
                return Err(SolveError::NonFinite(
                    "characteristic function on the contour",
                ));
            }
            if step.abs() <= MAX_PHASE_STEP {
                total += step;
                if let Some(r) = record.as_deref_mut() {
                    r.push((ub, db));
                }
                continue;
            }
            if depth > 60 || (ub - ua).norm() < 1e-13 * (1.0 + ua.norm()) {
                return Err(SolveError::ZeroOnContour);
            }
            let um = (ua + ub) * 0.5;
            let dm = value(um);
            // Second half first on the stack so the first half is processed first.
            stack.push((um, dm, ub, db, depth + 1));
            stack.push((ua, da, um, dm, depth + 1));
        }
        previous = next;
    }
    Ok(total)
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
        total += phase_change(transform, a, b, pieces, None)?;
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

/// Newton's method on D(e^u); `None` if it leaves the region or does not converge.
fn newton(transform: &Transform, start: Complex64, y_max: f64) -> Option<Complex64> {
    let mut u = start;
    for _ in 0..80 {
        let v = transform.at_log(u);
        let mut step = v.d / v.d_du;
        if !step.is_finite() {
            return None;
        }
        if step.norm() > 1.0 {
            step = step / step.norm();
        }
        u -= step;
        if u.im <= 0.0 || u.im >= y_max || u.re.abs() > 700.0 {
            return None;
        }
        if step.norm() < 1e-15 * (1.0 + u.norm()) {
            let v = transform.at_log(u);
            return (v.d.norm() <= 1e-9 * v.magnitude).then_some(u);
        }
    }
    let v = transform.at_log(u);
    (v.d.norm() <= 1e-12 * v.magnitude).then_some(u)
}

/// Where the zeros of D (gamma < 1) are, and where the cut integrand needs care.
pub(crate) struct Zeros {
    /// Zeros in the upper half of the principal sheet, as u = ln q with 0 < Im u < pi.
    pub upper: Vec<Complex64>,
    /// Points ln s on the lip near which D nearly vanishes (on either sheet), with a width.
    pub lip_features: Vec<(f64, f64)>,
}

/// Finds all zeros of D on the principal sheet (gamma < 1).
pub(crate) fn fractional_zeros(transform: &Transform) -> Result<Zeros, SolveError> {
    let t = transform;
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
    let inner = (1e-3 * d0 / slope).min(1e-3);
    let (u0, u1) = (inner.ln(), outer.ln());

    // Boundary of [u0, u1] x [0, pi]: right edge up, top edge (lip) leftwards, left edge down.
    let mut total = 0.0;
    let right_pieces = 24;
    total += phase_change(
        t,
        Complex64::new(u1, 0.0),
        Complex64::new(u1, PI),
        right_pieces,
        None,
    )?;
    let mut lip = Vec::new();
    let top_pieces = (((u1 - u0) / 0.25).ceil() as usize).clamp(8, 2000);
    total += phase_change(
        t,
        Complex64::new(u1, PI),
        Complex64::new(u0, PI),
        top_pieces,
        Some(&mut lip),
    )?;
    total += phase_change(t, Complex64::new(u0, PI), Complex64::new(u0, 0.0), 8, None)?;
    let count = winding_number(total)?;

    lip.reverse();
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
    // Starts: the cubics that D tends to for frozen rho, and the near-lip features.
    let mut starts: Vec<Complex64> = Vec::new();
    for rho in [t.xi, 1.0, 0.5 * (1.0 + t.xi)] {
        for q in frozen_cubic_roots(t, Complex64::new(rho, 0.0))? {
            if q.im > 0.0 {
                starts.push(q.ln());
            } else if q.im == 0.0 && q.re < 0.0 {
                starts.push(Complex64::new((-q.re).ln(), PI - 0.05));
            }
        }
    }
    for &(x, width) in &lip_features {
        starts.push(Complex64::new(x, PI - 0.5 * width.min(1.0)));
    }
    for start in starts {
        if upper.len() >= count {
            break;
        }
        consider(newton(t, start, PI), &mut upper);
    }
    if upper.len() < count {
        upper = isolate(t, u0, u1, 0.0, PI, count, 0)?;
    }
    if upper.len() != count {
        return Err(SolveError::ZeroCount {
            counted: count,
            found: upper.len(),
        });
    }
    Ok(Zeros {
        upper,
        lip_features,
    })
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
    let mut found = Vec::new();
    if u1 - u0 > y1 - y0 {
        let mid = 0.5 * (u0 + u1) + 1e-3 * (u1 - u0);
        let left = count_in_rectangle(t, u0, mid, y0, y1)?;
        found.extend(isolate(t, u0, mid, y0, y1, left, depth + 1)?);
        found.extend(isolate(
            t,
            mid,
            u1,
            y0,
            y1,
            count.saturating_sub(left),
            depth + 1,
        )?);
    } else {
        let mid = 0.5 * (y0 + y1) + 1e-3 * (y1 - y0);
        let lower = count_in_rectangle(t, u0, u1, y0, mid)?;
        found.extend(isolate(t, u0, u1, y0, mid, lower, depth + 1)?);
        found.extend(isolate(
            t,
            u0,
            u1,
            mid,
            y1,
            count.saturating_sub(lower),
            depth + 1,
        )?);
    }
    Ok(found)
}

/// Roots of P(q) rho + L(q) for a fixed value of rho.
fn frozen_cubic_roots(t: &Transform, rho: Complex64) -> Result<Vec<Complex64>, SolveError> {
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

//! The solver's hot loops at the widest vectors the processor has, chosen once at run time.
//!
//! The loops over the cut's nodes (the grid walk, the jets, the force windows, the integrals,
//! the cut integrand) are plain Rust over arrays of lanes, which LLVM vectorises. Compiled for
//! the x86-64 baseline they get SSE2, two doubles a vector. Inside [`vectorised`] they are
//! compiled a second time for x86-64-v3 (AVX2, four doubles a vector, three-operand
//! instructions), and that copy runs when the processor has it: `pulp` detects the features
//! once and holds the one `unsafe` call into the target-feature code, so this crate needs
//! none. Elsewhere (another architecture, an older x86-64) the baseline copy runs.
//!
//! Both copies give the same bits: Rust never contracts `a * b + c` into a fused
//! multiply-add, the lane arrays fix the order of every sum, and the exponentials are the
//! crate's own (`decay`), not libm's. A test solves scenarios both ways and compares.
//!
//! A kernel is a struct of its arguments whose `pulp::WithSimd::with_simd` holds the loop, all
//! `#[inline(always)]` down to the loop, so that the loop is compiled into the AVX2 copy; the
//! [`kernel!`] macro declares one. (A closure or a function passed by name does not do: LLVM
//! inlines the loop into it and then leaves it out of line, compiled for the baseline.)

use std::sync::LazyLock;

/// The instruction set detected, once.
static ARCH: LazyLock<pulp::Arch> = LazyLock::new(pulp::Arch::new);

/// Declares a kernel: `[visibility] Name { field: Type, .. } -> Output { body }`, the body
/// seeing the fields as variables; a visibility applies to the struct and its fields, so that
/// another file can run the kernel. Run it with [`vectorised`].
macro_rules! kernel {
    (
        $(#[$doc:meta])*
        $vis:vis $name:ident $(<$lt:lifetime>)? { $($field:ident: $ty:ty),* $(,)? } -> $out:ty $body:block
    ) => {
        $(#[$doc])*
        $vis struct $name $(<$lt>)? { $($vis $field: $ty),* }

        impl $(<$lt>)? pulp::WithSimd for $name $(<$lt>)? {
            type Output = $out;

            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> $out {
                let Self { $($field),* } = self;
                $body
            }
        }
    };
}
pub(crate) use kernel;

/// Runs `kernel`, compiled for the widest instruction set the processor has.
#[inline(always)]
pub(crate) fn vectorised<K: pulp::WithSimd>(kernel: K) -> K::Output {
    #[cfg(test)]
    if tests::BASELINE.with(std::cell::Cell::get) {
        return pulp::Arch::Scalar.dispatch(kernel);
    }
    ARCH.dispatch(kernel)
}

#[cfg(test)]
mod tests {
    use crate::domain::{Contact, Scenario, Shell};
    use crate::solver::Solution;
    use std::cell::Cell;

    thread_local! {
        /// Set by a test: this thread runs the baseline copies.
        pub(crate) static BASELINE: Cell<bool> = const { Cell::new(false) };
    }

    /// `f` with the kernels' baseline copies on this thread.
    fn on_baseline<R>(f: impl FnOnce() -> R) -> R {
        BASELINE.with(|b| b.set(true));
        let out = f();
        BASELINE.with(|b| b.set(false));
        out
    }

    #[test]
    fn the_processor_s_widest_copy_is_the_one_chosen() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            assert!(matches!(*super::ARCH, pulp::Arch::V3(_)));
        }
    }

    /// Everything the kernels feed, as bits: the cut rule, the summary, two grids, a window.
    fn fingerprint(scenario: &Scenario) -> Vec<u64> {
        let solution = Solution::new(scenario).expect("solves");
        let summary = solution.summary().expect("summary");
        let end = summary.contact_duration.unwrap_or(summary.horizon);
        let (s, c) = solution.cut_rule_nodes();
        let mut bits: Vec<f64> = s.iter().chain(c).copied().collect();
        bits.extend([
            summary.peak_force,
            summary.time_of_peak,
            summary.impulse,
            end,
        ]);
        for samples in [256, 4096] {
            let step = end / (samples - 1) as f64;
            bits.extend(solution.force_on_grid(step, samples, summary.contact_duration));
        }
        let window = solution.force_window(0.2 * end, 0.7 * end);
        bits.extend([window.start.0, window.start.1, window.end.0, window.end.1]);
        bits.extend([
            window.integral,
            solution.force_integral(0.1 * end, end, None),
        ]);
        bits.into_iter().map(f64::to_bits).collect()
    }

    #[test]
    fn baseline_and_vectorised_copies_give_the_same_bits() {
        // A deterministic spread of fractional contacts, equal and unequal bodies.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut compared = 0;
        for k in 0..40 {
            let head = Shell::new("head", 0.1, 0.006, 1200.0, 6e9, 0.22, 0.0).unwrap();
            let radius = if k % 3 == 0 {
                0.1
            } else {
                0.02 + 0.1 * uniform()
            };
            let impactor = Shell::new("impactor", radius, 0.005, 1500.0, 7e9, 0.3, 8.0).unwrap();
            let gamma = 0.05 + 0.94 * uniform();
            let e_inf = 5e9 * 10f64.powf(uniform() - 0.5);
            let e0 = e_inf * (0.05 + 0.9 * uniform());
            let tau_eps = 10f64.powf(-7.0 + 3.0 * uniform());
            let contact = Contact::new(0.01, e0, e_inf, gamma, tau_eps).unwrap();
            let scenario = Scenario::new(head, impactor, contact).unwrap();
            if Solution::new(&scenario).is_err() {
                continue;
            }
            let vectorised = fingerprint(&scenario);
            let baseline = on_baseline(|| fingerprint(&scenario));
            assert_eq!(
                baseline.len(),
                vectorised.len(),
                "scenario {k}: {scenario:?}"
            );
            if let Some(i) = (0..baseline.len()).find(|&i| baseline[i] != vectorised[i]) {
                panic!(
                    "scenario {k}: figure {i} differs, {} against {}: {scenario:?}",
                    f64::from_bits(baseline[i]),
                    f64::from_bits(vectorised[i])
                );
            }
            compared += 1;
        }
        assert!(compared >= 30, "only {compared} scenarios solved");
    }
}

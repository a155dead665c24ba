//! Why the solver declines to answer: the one error of every step, from counting the zeros to
//! the summary figures.

/// Why the solver declined to answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// A computed quantity was not finite.
    #[error("the solver produced a non-finite {0} for these parameters")]
    NonFinite(&'static str),
    /// An iteration did not converge.
    #[error("the {0} did not converge for these parameters")]
    NoConvergence(&'static str),
    /// A zero of the characteristic function lies on the counting contour.
    #[error("a zero of the characteristic function lies on the branch cut or too close to it to be counted")]
    ZeroOnContour,
    /// The characteristic function has a multiple zero (critical damping).
    #[error("the characteristic function has a multiple zero (a double pole, critical damping); perturb the parameters slightly")]
    MultipleZero,
    /// Counted and located zeros disagree.
    #[error("the argument principle counts {counted} zeros in the upper half-plane but {found} were located")]
    ZeroCount { counted: usize, found: usize },
    /// A pole with non-negative real part: the model would grow without bound.
    #[error("a pole of the contact force has a non-negative real part; the parameters are outside the model's passive range")]
    Unstable,
    /// The accuracy target could not be reached.
    #[error("the {0} could not be computed to the required accuracy for these parameters")]
    Accuracy(&'static str),
    /// The computation was cancelled: nobody waits for its answer any more. Never an answer
    /// (never cached, never sent).
    #[error("the computation was cancelled")]
    Cancelled,
}

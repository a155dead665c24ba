//! `POST /impact/sweep`: the answer of a sweep from the answers of its points.

use crate::contract::answer::ImpactResponse;
use crate::contract::many::{
    SweepPointAnswer, SweepPointFailed, SweepPointSolved, SweepResponse, SweepResult,
};
use crate::contract::Problem;
use crate::service::cancel::Cancel;

/// The sweep answer of `values` and their points' answers (in the same order); the history of
/// each point when `history`.
pub fn sweep_answer<'a>(
    parameter: &str,
    history: bool,
    values: &[f64],
    answers: impl IntoIterator<Item = Result<&'a ImpactResponse, &'a Problem>>,
) -> SweepResponse {
    let points = values
        .iter()
        .zip(answers)
        .map(|(&value, answer)| point(value, history, answer))
        .collect();
    SweepResponse {
        parameter: parameter.to_owned(),
        points,
    }
}

fn point(value: f64, history: bool, answer: Result<&ImpactResponse, &Problem>) -> SweepPointAnswer {
    match answer {
        Ok(response) => SweepPointAnswer::Solved(SweepPointSolved {
            value,
            result: SweepResult::of(response, history),
        }),
        Err(problem) => SweepPointAnswer::Failed(SweepPointFailed {
            value,
            problem: problem.clone(),
        }),
    }
}

/// The JSON of [`sweep_answer`], the same bytes, written one point at a time: no typed copy of
/// every point is held, and `cancel` is looked at before each point, so a sweep whose request
/// has ended stops writing (a thousand 65,536-sample histories are about 2.6 GB of JSON).
/// `None` when cancelled.
///
/// # Errors
/// A point cannot be serialized (a bug).
pub fn sweep_json<'a>(
    parameter: &str,
    history: bool,
    values: &[f64],
    answers: impl IntoIterator<Item = Result<&'a ImpactResponse, &'a Problem>>,
    cancel: &Cancel,
) -> serde_json::Result<Option<Vec<u8>>> {
    let mut out = b"{\"parameter\":".to_vec();
    serde_json::to_writer(&mut out, parameter)?;
    out.extend_from_slice(b",\"points\":[");
    for (i, (&value, answer)) in values.iter().zip(answers).enumerate() {
        if cancel.is_cancelled() {
            return Ok(None);
        }
        if i > 0 {
            out.push(b',');
        }
        serde_json::to_writer(&mut out, &point(value, history, answer))?;
    }
    out.extend_from_slice(b"]}");
    Ok(Some(out))
}

/// The CSV answer of a sweep: the swept field's column (named by its path), then the figure
/// columns of a study, `warnings` and `problem`, a line per point in order
/// ([`crate::contract::study::FigureTable`]).
pub fn sweep_csv<'a>(
    parameter: &str,
    values: &[f64],
    answers: impl IntoIterator<Item = Result<&'a ImpactResponse, &'a Problem>>,
) -> Vec<u8> {
    let table = crate::contract::study::FigureTable::new(vec![parameter.to_owned()]);
    let mut out = table.header_line();
    let mut number = ryu::Buffer::new();
    for (&value, answer) in values.iter().zip(answers) {
        table.write_row(&mut out, &[number.format(value)], answer);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::{Contract, ImpactRequest, Limits, Request};

    /// Point by point, the bytes are serde's of the whole answer, with and without histories
    /// and with a failed point; a cancelled token writes nothing.
    #[test]
    fn the_json_written_point_by_point_is_the_whole_answer_s() {
        let cases: serde_json::Value =
            serde_json::from_str(include_str!("../../tests/data/impact_cases.json")).unwrap();
        let contract = Contract::new(Limits::default());
        let responses: Vec<ImpactResponse> = cases["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|case| {
                let body = case["request"].to_string();
                let request =
                    ImpactRequest::from_json_slice(body.as_bytes(), &contract.validator).unwrap();
                crate::service::impact(&request).unwrap()
            })
            .collect();
        let failed = Problem::internal();
        let answers = || {
            responses
                .iter()
                .map(Ok)
                .chain(std::iter::once(Err(&failed)))
        };
        let values = [0.1, 0.2, 0.3, 0.4];
        for history in [false, true] {
            let whole =
                serde_json::to_vec(&sweep_answer("contact.gamma", history, &values, answers()))
                    .unwrap();
            let by_point = sweep_json("contact.gamma", history, &values, answers(), &Cancel::new())
                .unwrap()
                .unwrap();
            assert!(whole == by_point, "history {history}");
        }
        let cancelled = Cancel::new();
        cancelled.cancel();
        let none = sweep_json("contact.gamma", true, &values, answers(), &cancelled).unwrap();
        assert!(none.is_none());
    }
}

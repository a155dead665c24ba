//! A parameter study as a table (`POST /impact/study`, `head-impact study`): a CSV table in,
//! each row one `/impact` scenario over a base request, and a CSV table out, the row's input
//! cells followed by its figures.
//!
//! - **Input.** The header names the columns: each a field path of an /impact request
//!   ([`input_columns`]: `impactor.velocity`, `contact.gamma`, `head.mass`, ..., `model`,
//!   `head_mass`), in any order; an unknown or repeated column is an error of the whole table
//!   naming it. A row's cells are set into a copy of the base (an empty cell keeps the base's
//!   value) and the result is validated as a `POST /impact` body with `"history": false`, so a
//!   row's problem names its fields exactly as `/impact` would. Lines starting with `#` are
//!   comments; a UTF-8 byte-order mark is skipped.
//! - **Output.** The header is the input columns as given, then [`figure_columns`] (each named
//!   as in the JSON answer, its unit in [`FigureColumn::unit`] and in docs/api.md), then
//!   `warnings` (the answer's warning codes, separated by spaces) and `problem`: empty when the
//!   row was solved; otherwise the problem's title and each field error, `field: message`,
//!   separated by `; ` (its figures are then empty). A bad row never stops the table. The rows
//!   come out in the order they went in. Numbers are written as the JSON answers write them
//!   (shortest round trip); a figure the answer has as `null` is an empty cell.

use super::answer::ImpactResponse;
use super::check::Validator;
use super::{ImpactRequest, Problem};
use crate::domain::{Field, FieldError, ImpactCase, Scenario, FIELDS};
use crate::severity::CURVES;
use serde_json::{Map, Value};
use std::sync::OnceLock;

/// What a column's cells hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CellKind {
    /// A number in the field's unit.
    Number,
    /// A name (`model`: `shells` or `rigid`).
    Name,
}

/// An input column a study's table may have: where its cells go in the /impact request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputColumn {
    /// The field path, which is also the column's name (`contact.gamma`).
    pub path: &'static str,
    /// The unit of its cells (`1` for a pure number, `-` for a name).
    pub unit: &'static str,
    kind: CellKind,
}

/// Every input column a study may have: `model`, the numeric fields of both models in the order
/// of the field table, and `head_mass` (the `shells` model's head mass for the severity block).
pub fn input_columns() -> Vec<InputColumn> {
    let mut columns = vec![InputColumn {
        path: "model",
        unit: "-",
        kind: CellKind::Name,
    }];
    columns.extend(FIELDS.iter().map(|spec| InputColumn {
        path: spec.path,
        unit: spec.unit,
        kind: CellKind::Number,
    }));
    columns.push(InputColumn {
        path: "head_mass",
        unit: "kg",
        kind: CellKind::Number,
    });
    columns
}

/// How a figure column reads an answer.
#[derive(Debug, Clone, Copy)]
enum Reading {
    /// A figure of the answer (`None`: the answer's `null`).
    Figure(fn(&ImpactResponse) -> Option<f64>),
    /// The probability of AIS level `level` (its position in the curve) by curve `curve`.
    Risk { curve: usize, level: usize },
}

/// An output column of figures.
#[derive(Debug, Clone)]
pub struct FigureColumn {
    /// Its name in the header (the JSON answer's name of the figure).
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// What it is, and where it is in the JSON answer.
    pub meaning: String,
    reading: Reading,
}

impl FigureColumn {
    /// The figure of `answer`, if it has one.
    pub fn value(&self, answer: &ImpactResponse) -> Option<f64> {
        match self.reading {
            Reading::Figure(read) => read(answer),
            Reading::Risk { curve, level } => answer
                .severity
                .rigid_head_acceleration
                .risk
                .get(curve)
                .and_then(|c| c.probabilities.get(level))
                .map(|p| p.probability),
        }
    }
}

/// (name, unit, meaning, reading) of the figures before the risks.
type FigureRow = (
    &'static str,
    &'static str,
    &'static str,
    fn(&ImpactResponse) -> Option<f64>,
);

const FIGURES: [FigureRow; 12] = [
    ("peak_force", "N", "largest contact force, `peak_force`", |a| {
        Some(a.peak_force)
    }),
    ("time_of_peak", "s", "time of the peak force, `time_of_peak`", |a| {
        Some(a.time_of_peak)
    }),
    (
        "contact_duration",
        "s",
        "first return of the force to zero, `contact_duration` (empty: the contact does not end within the horizon)",
        |a| a.contact_duration,
    ),
    ("impulse", "N s", "integral of the force over the contact, `impulse`", |a| {
        Some(a.impulse)
    }),
    (
        "head_velocity_change",
        "m/s",
        "impulse / head mass, `severity.head_velocity_change`",
        |a| Some(a.severity.head_velocity_change),
    ),
    (
        "peak_acceleration",
        "g",
        "peak head acceleration, `severity.rigid_head_acceleration.peak_acceleration.value`",
        |a| Some(a.severity.rigid_head_acceleration.peak_acceleration.value),
    ),
    ("hic15", "1", "`severity.rigid_head_acceleration.hic15.value`", |a| {
        Some(a.severity.rigid_head_acceleration.hic15.value)
    }),
    ("hic36", "1", "`severity.rigid_head_acceleration.hic36.value`", |a| {
        Some(a.severity.rigid_head_acceleration.hic36.value)
    }),
    (
        "gsi",
        "g^2.5 s",
        "Gadd Severity Index, `severity.rigid_head_acceleration.gsi`",
        |a| Some(a.severity.rigid_head_acceleration.gsi),
    ),
    (
        "clip_3ms",
        "g",
        "3 ms clip of the continuous pulse, `severity.rigid_head_acceleration.clip_3ms.continuous` (empty: the contact is shorter than 3 ms)",
        |a| {
            a.severity
                .rigid_head_acceleration
                .clip_3ms
                .as_ref()
                .map(|c| c.continuous)
        },
    ),
    (
        "peak_contact_pressure",
        "Pa",
        "peak force / contact-disk area, `severity.peak_contact_pressure`",
        |a| Some(a.severity.peak_contact_pressure),
    ),
    (
        "restitution",
        "1",
        "coefficient of restitution, `separation.restitution` (`rigid` model; empty otherwise)",
        |a| a.separation.as_ref().map(|s| s.restitution),
    ),
];

/// The figure columns of a study's answer, in order: [`FIGURES`], then one column a level of
/// each risk curve, `risk_ais<n>_<curve>` (the probability of AIS n or more by that curve of
/// HIC15, `severity.rigid_head_acceleration.risk`).
pub fn figure_columns() -> Vec<FigureColumn> {
    let mut columns: Vec<FigureColumn> = FIGURES
        .iter()
        .map(|&(name, unit, meaning, read)| FigureColumn {
            name: name.to_owned(),
            unit,
            meaning: meaning.to_owned(),
            reading: Reading::Figure(read),
        })
        .collect();
    for (curve, spec) in CURVES.iter().enumerate() {
        for (level, (ais, _)) in spec.probabilities(1.0).into_iter().enumerate() {
            columns.push(FigureColumn {
                name: format!("risk_ais{ais}_{}", spec.id),
                unit: "1",
                meaning: format!(
                    "probability of AIS {ais} or more by the {} curve of {}",
                    spec.name, spec.hic_window
                ),
                reading: Reading::Risk { curve, level },
            });
        }
    }
    columns
}

/// The columns after the figures.
pub const TRAILING_COLUMNS: [&str; 2] = ["warnings", "problem"];

/// The base request of a study: an /impact body, possibly partial (the table's columns fill in
/// the rest), without the parts a table cannot carry.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StudyBase(Map<String, Value>);

impl StudyBase {
    /// The base of `value`, which must be a JSON object (`null`: an empty base).
    ///
    /// # Errors
    /// 422 naming `base` when it is not an object, `base.output` when it gives output times,
    /// `base.history` or `base.sensitivities` when it asks for them (a row answers figures
    /// only: ask `POST /impact/batch` for histories and sensitivities).
    pub fn from_value(value: Value) -> Result<Self, Problem> {
        let map = match value {
            Value::Object(map) => map,
            Value::Null => Map::new(),
            other => {
                return Err(Problem::invalid(vec![FieldError::new(
                    "base",
                    format!(
                        "must be a JSON object (an /impact request, possibly partial), got {}",
                        super::shown::kind(&other)
                    ),
                )]))
            }
        };
        let mut errors = Vec::new();
        if map.get("output").is_some_and(|o| !o.is_null()) {
            errors.push(FieldError::new(
                "base.output",
                "gives the times of a history, which a study does not answer (ask POST /impact/batch for histories)",
            ));
        }
        for (name, what) in [("history", "histories"), ("sensitivities", "sensitivities")] {
            if map.get(name) == Some(&Value::Bool(true)) {
                errors.push(FieldError::new(
                    format!("base.{name}"),
                    format!("must be false or absent: a study answers figures only (ask POST /impact/batch for {what})"),
                ));
            }
        }
        if errors.is_empty() {
            Ok(Self(map))
        } else {
            Err(Problem::invalid(errors))
        }
    }

    /// The base of a JSON document (empty bytes: an empty base).
    ///
    /// # Errors
    /// 400 when the bytes are not JSON; otherwise as [`Self::from_value`].
    pub fn from_json_slice(bytes: &[u8]) -> Result<Self, Problem> {
        if bytes.iter().all(u8::is_ascii_whitespace) {
            return Ok(Self::default());
        }
        let (value, repeated) = super::request::parse_json(bytes)?;
        if !repeated.is_empty() {
            return Err(Problem::invalid(
                repeated
                    .into_iter()
                    .map(|e| FieldError::new(format!("base.{}", e.field), e.message))
                    .collect(),
            ));
        }
        Self::from_value(value)
    }
}

/// One row of a study's input as read: its cells, or why they cannot be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RowCells {
    /// The row's cells, as text.
    Cells(Vec<String>),
    /// The row cannot be read (not UTF-8, longer than the line limit): the reason.
    Unreadable(String),
}

/// A table of figures: the input columns named, then the figure columns, `warnings` and
/// `problem`. A study's answer is one; so is a sweep's CSV answer (its one input column the
/// swept field).
#[derive(Debug, Clone)]
pub struct FigureTable {
    /// The input columns' names.
    names: Vec<String>,
    figures: Vec<FigureColumn>,
}

impl FigureTable {
    /// The table whose input columns are `names`.
    pub fn new(names: Vec<String>) -> Self {
        Self {
            names,
            figures: figure_columns(),
        }
    }

    /// The figure columns, in order.
    pub fn figures(&self) -> &[FigureColumn] {
        &self.figures
    }

    /// The header line: the input names, the figure columns, `warnings`, `problem`.
    pub fn header_line(&self) -> Vec<u8> {
        let mut out = csv::WriterBuilder::new().from_writer(Vec::new());
        let record = self
            .names
            .iter()
            .map(String::as_str)
            .chain(self.figures.iter().map(|f| f.name.as_str()))
            .chain(TRAILING_COLUMNS);
        // Writing to a Vec fails only on a record of another length, which this is not.
        let _ = out.write_record(record);
        out.into_inner().unwrap_or_default()
    }

    /// Appends one line to `out`: `cells` (one a name, missing ones empty), then the figures
    /// and warnings of `answer`, or its problem.
    pub fn write_row(
        &self,
        out: &mut Vec<u8>,
        cells: &[&str],
        answer: Result<&ImpactResponse, &Problem>,
    ) {
        let mut writer = csv::WriterBuilder::new()
            .flexible(true)
            .from_writer(std::mem::take(out));
        let mut numbers = ryu::Buffer::new();
        let mut record = csv::ByteRecord::new();
        for i in 0..self.names.len() {
            record.push_field(cells.get(i).copied().unwrap_or("").as_bytes());
        }
        match answer {
            Ok(answer) => {
                for figure in &self.figures {
                    match figure.value(answer) {
                        Some(x) => record.push_field(numbers.format(x).as_bytes()),
                        None => record.push_field(b""),
                    }
                }
                record.push_field(warning_codes(answer).as_bytes());
                record.push_field(b"");
            }
            Err(problem) => {
                for _ in &self.figures {
                    record.push_field(b"");
                }
                record.push_field(b"");
                record.push_field(problem_cell(problem).as_bytes());
            }
        }
        let _ = writer.write_byte_record(&record);
        *out = writer.into_inner().unwrap_or_default();
    }
}

/// A study's table once its header is read: the base and where each column goes.
#[derive(Debug)]
pub struct StudyTable {
    base: StudyBase,
    columns: Vec<InputColumn>,
    output: FigureTable,
    /// Set by the first row validated whole (`None` inside when a column is not a field of
    /// that row's model): what [`Self::row`] builds the rows of numbers from.
    template: OnceLock<Option<Template>>,
}

/// A validated row of a table whose columns are all fields of its model: a later row of
/// numbers is this computation with the column fields set, built by the domain's own
/// constructors ([`Scenario::from_values`]) instead of a JSON copy checked by the schema.
#[derive(Debug)]
struct Template {
    case: ImpactCase,
    /// The scenario's values, in the order of its model's fields.
    values: Vec<f64>,
    /// Per column: its place in `values` and the open interval of the schema's bounds in
    /// which a cell skips the schema's check (a value on a bound, or outside, takes the
    /// whole validation, which names the error as `/impact` does).
    slots: Vec<(usize, f64, f64)>,
}

impl Template {
    fn of(case: &ImpactCase, columns: &[InputColumn], validator: &Validator) -> Option<Self> {
        let model = case.scenario().model();
        let schemas = super::fields::numeric_field_schemas(validator);
        let slots = columns
            .iter()
            .map(|column| {
                let field = Field::from_path(column.path)?;
                let at = model.fields().iter().position(|&f| f == field)?;
                let schema = schemas.iter().find(|s| s.path == column.path)?;
                Some((
                    at,
                    schema.lower.unwrap_or(f64::NEG_INFINITY),
                    schema.upper.unwrap_or(f64::INFINITY),
                ))
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            case: case.clone(),
            values: case.scenario().values(),
            slots,
        })
    }

    /// The computation of a row of cells, if each is a number strictly inside its schema
    /// bounds and the domain accepts the scenario; `None` sends the row to the whole
    /// validation.
    fn row(&self, cells: &[String]) -> Option<ImpactCase> {
        let mut values = self.values.clone();
        for (&(at, lower, upper), cell) in self.slots.iter().zip(cells) {
            let x: f64 = cell.trim().parse().ok()?;
            if !(x > lower && x < upper) {
                return None;
            }
            values[at] = x;
        }
        let scenario = Scenario::from_values(self.case.scenario().model(), &values).ok()?;
        Some(self.case.with_scenario(scenario))
    }
}

impl Clone for StudyTable {
    fn clone(&self) -> Self {
        Self {
            base: self.base.clone(),
            columns: self.columns.clone(),
            output: self.output.clone(),
            template: OnceLock::new(),
        }
    }
}

impl StudyTable {
    /// The table whose header is the first row read, `header` (`None`: the input had no row),
    /// over `base`.
    ///
    /// # Errors
    /// As [`Self::new`]; a header row that cannot be read is a 422 naming the `header`.
    pub fn of_header_row(base: StudyBase, header: Option<&RowCells>) -> Result<Self, Problem> {
        match header {
            Some(RowCells::Cells(cells)) => Self::new(base, cells),
            Some(RowCells::Unreadable(why)) => Err(Problem::invalid(vec![FieldError::new(
                "header",
                why.clone(),
            )])),
            None => Self::new(base, &[]),
        }
    }

    /// The table of `header` over `base`.
    ///
    /// # Errors
    /// 422 naming the `header` when it is empty, names an unknown column (the message lists
    /// the known ones) or repeats one.
    pub fn new(base: StudyBase, header: &[String]) -> Result<Self, Problem> {
        let known = input_columns();
        let mut errors = Vec::new();
        let mut columns = Vec::with_capacity(header.len());
        let names: Vec<String> = header.iter().map(|h| h.trim().to_owned()).collect();
        if names.iter().all(String::is_empty) {
            errors.push(FieldError::new(
                "header",
                "is empty: the first row of the table names its columns (field paths such as impactor.velocity)",
            ));
        }
        for (i, name) in names.iter().enumerate() {
            match known.iter().find(|c| c.path == name) {
                Some(_) if names[..i].contains(name) => errors.push(FieldError::new(
                    format!("header.{name}"),
                    format!("is repeated (column {})", i + 1),
                )),
                Some(column) => columns.push(*column),
                None => errors.push(FieldError::new(
                    format!("header.{name}"),
                    format!(
                        "is not a field of an /impact request (column {}); the columns may be: {}",
                        i + 1,
                        known.iter().map(|c| c.path).collect::<Vec<_>>().join(", ")
                    ),
                )),
            }
        }
        if errors.is_empty() {
            Ok(Self {
                base,
                columns,
                output: FigureTable::new(names),
                template: OnceLock::new(),
            })
        } else {
            Err(Problem::invalid(errors))
        }
    }

    /// The input columns, in the order of the header.
    pub fn inputs(&self) -> &[InputColumn] {
        &self.columns
    }

    /// The columns of its answer.
    pub fn output(&self) -> &FigureTable {
        &self.output
    }

    /// The /impact computation of one row, or the problem `POST /impact` would answer for it
    /// (a cell that is not a finite number names its column).
    ///
    /// The first row is validated whole; when every column is a field of its model, a later
    /// row of numbers inside the schema's bounds is built from it by the domain's
    /// constructors ([`Template`]): the same computation, whose validation then takes 1 % of the
    /// `study/engine` bench's profile (13 % when each row is validated whole). Any other row, or
    /// one the domain refuses, is validated whole.
    pub fn row(&self, row: &RowCells, validator: &Validator) -> Result<ImpactCase, Problem> {
        if let (Some(Some(template)), RowCells::Cells(cells)) = (self.template.get(), row) {
            if cells.len() == self.columns.len() {
                if let Some(case) = template.row(cells) {
                    return Ok(case);
                }
            }
        }
        let case = self.validated_row(row, validator)?;
        self.template
            .get_or_init(|| Template::of(&case, &self.columns, validator));
        Ok(case)
    }

    /// [`Self::row`] by the whole validation: the cells set into a copy of the base, checked
    /// as a `POST /impact` body.
    fn validated_row(&self, row: &RowCells, validator: &Validator) -> Result<ImpactCase, Problem> {
        let cells = match row {
            RowCells::Cells(cells) => cells,
            RowCells::Unreadable(why) => {
                return Err(Problem::invalid(vec![FieldError::new("row", why.clone())]))
            }
        };
        if cells.len() != self.columns.len() {
            return Err(Problem::invalid(vec![FieldError::new(
                "row",
                format!(
                    "has {} cells; the header has {} columns",
                    cells.len(),
                    self.columns.len()
                ),
            )]));
        }
        let mut request = self.base.0.clone();
        let mut errors = Vec::new();
        for (column, cell) in self.columns.iter().zip(cells) {
            let cell = cell.trim();
            if cell.is_empty() {
                continue;
            }
            let value = match column.kind {
                CellKind::Name => Value::from(cell),
                CellKind::Number => match cell.parse::<f64>() {
                    Ok(x) if x.is_finite() => Value::from(x),
                    _ => {
                        errors.push(FieldError::new(
                            column.path,
                            format!(
                                "must be a finite number ({}), got {:?}",
                                column.unit,
                                super::shown::text(cell)
                            ),
                        ));
                        continue;
                    }
                },
            };
            super::request::set_path(&mut request, column.path, value);
        }
        if !errors.is_empty() {
            return Err(Problem::invalid(errors));
        }
        request.insert("history".to_owned(), Value::Bool(false));
        ImpactRequest::validate(&Value::Object(request), validator).map_err(Problem::invalid)
    }

    /// The output's header line: the input names, the figure columns, `warnings`, `problem`.
    pub fn header_line(&self) -> Vec<u8> {
        self.output.header_line()
    }

    /// Appends the output line of one row to `out`: its cells as given (none when it could not
    /// be read), then its figures and warnings, or its problem.
    pub fn write_row(
        &self,
        out: &mut Vec<u8>,
        row: &RowCells,
        answer: Result<&ImpactResponse, &Problem>,
    ) {
        let cells: Vec<&str> = match row {
            RowCells::Cells(cells) => cells.iter().map(String::as_str).collect(),
            RowCells::Unreadable(_) => Vec::new(),
        };
        self.output.write_row(out, &cells, answer);
    }
}

/// The `warnings` cell of a solved row: the answer's warning codes as the JSON answer names
/// them (serde's names, not a second list), separated by spaces.
pub fn warning_codes(answer: &ImpactResponse) -> String {
    let codes: Vec<String> = answer
        .warnings
        .iter()
        .filter_map(|w| match serde_json::to_value(w.code) {
            Ok(Value::String(code)) => Some(code),
            _ => None,
        })
        .collect();
    codes.join(" ")
}

/// The `problem` cell of a problem: its title, then `field: message` of each field error
/// (or its detail when it has none), separated by `; `.
pub fn problem_cell(problem: &Problem) -> String {
    let mut cell = problem.title.clone();
    if problem.errors.is_empty() {
        cell.push_str(": ");
        cell.push_str(&problem.detail);
    }
    for (i, error) in problem.errors.iter().enumerate() {
        cell.push_str(if i == 0 { ": " } else { "; " });
        cell.push_str(&error.field);
        cell.push_str(": ");
        cell.push_str(&error.message);
    }
    cell
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_are_distinct_and_inputs_are_the_field_table_paths() {
        let mut names: Vec<String> = figure_columns().into_iter().map(|c| c.name).collect();
        names.extend(TRAILING_COLUMNS.iter().map(|c| (*c).to_owned()));
        let inputs: Vec<&str> = input_columns().iter().map(|c| c.path).collect();
        names.extend(inputs.iter().map(|c| (*c).to_owned()));
        let count = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), count, "a column name is used twice");
        for spec in FIELDS {
            assert!(inputs.contains(&spec.path), "{} is not a column", spec.path);
        }
        let risks = figure_columns()
            .iter()
            .filter(|c| c.name.starts_with("risk_ais"))
            .count();
        let levels: usize = CURVES.iter().map(|c| c.probabilities(1.0).len()).sum();
        assert_eq!(risks, levels, "one column a level of each curve");
    }

    #[test]
    fn a_problem_cell_has_the_title_and_every_field_error() {
        let problem = Problem::invalid(vec![
            FieldError::new("contact.gamma", "must be at most 1"),
            FieldError::new("head.mass", "is required"),
        ]);
        assert_eq!(
            problem_cell(&problem),
            format!(
                "{}: contact.gamma: must be at most 1; head.mass: is required",
                problem.title
            )
        );
        let internal = Problem::internal();
        assert_eq!(
            problem_cell(&internal),
            format!("{}: {}", internal.title, internal.detail)
        );
    }

    #[test]
    fn a_row_is_the_base_with_its_cells_set_and_no_history() {
        let contract = crate::contract::Contract::new(crate::contract::Limits::default());
        let base = StudyBase::from_value(serde_json::json!({
            "model": "rigid",
            "head": {"mass": 4.5, "velocity": 0.0},
            "impactor": {"mass": 5.0, "velocity": 5.0},
            "contact": {"radius": 0.03, "e0": 2e5, "e_inf": 4e5, "gamma": 0.6, "tau_eps": 1e-3}
        }))
        .unwrap();
        let header = ["impactor.velocity".to_owned(), " contact.gamma ".to_owned()];
        let table = StudyTable::new(base, &header).unwrap();
        let row = RowCells::Cells(vec!["7".to_owned(), String::new()]);
        let case = table.row(&row, &contract.validator).unwrap();
        assert!(!case.history());
        assert_eq!(case.scenario().velocities(), (0.0, 7.0));
        assert_eq!(
            case.scenario().get(crate::domain::Field::ContactGamma),
            Some(0.6),
            "an empty cell keeps the base's value"
        );
    }

    /// A row built from the template is the row validated whole, bit for bit (or both are
    /// the same problem), over random rows of both models around and across the bounds.
    #[test]
    fn a_row_of_numbers_from_the_template_is_the_row_validated_whole() {
        let contract = crate::contract::Contract::new(crate::contract::Limits::default());
        let mut state: u64 = 33;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let rigid = serde_json::json!({"model": "rigid",
            "head": {"mass": 4.5, "velocity": 0.0}, "impactor": {"mass": 5.0, "velocity": 5.0},
            "contact": {"radius": 0.03, "e0": 2e5, "e_inf": 4e5, "gamma": 0.6, "tau_eps": 1e-3}});
        let shells = serde_json::json!({"head_mass": 4.0,
            "head": {"radius": 0.08, "thickness": 0.007, "density": 1900.0,
                "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 0.0},
            "impactor": {"radius": 0.08, "thickness": 0.007, "density": 1900.0,
                "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 5.0},
            "contact": {"radius": 0.012, "e0": 5.025e9, "e_inf": 5.69e9, "gamma": 0.6,
                "tau_eps": 1e-6}});
        let tables = [
            (
                rigid,
                vec![
                    "impactor.velocity",
                    "head.mass",
                    "contact.e0",
                    "contact.e_inf",
                    "contact.gamma",
                ],
            ),
            (
                shells,
                vec![
                    "impactor.velocity",
                    "head.radius",
                    "impactor.poisson_ratio",
                    "contact.gamma",
                    "contact.tau_eps",
                ],
            ),
        ];
        let (mut fast, mut refused) = (0, 0);
        for (base, header) in tables {
            let base = StudyBase::from_value(base).unwrap();
            let header: Vec<String> = header.into_iter().map(str::to_owned).collect();
            let table = StudyTable::new(base, &header).unwrap();
            let first = RowCells::Cells(vec![String::new(); header.len()]);
            table.row(&first, &contract.validator).unwrap();
            assert!(
                matches!(table.template.get(), Some(Some(_))),
                "the template is set"
            );
            for _ in 0..2000 {
                let cells = header
                    .iter()
                    .map(|path| {
                        let spec = Field::from_path(path).unwrap().spec();
                        let r = uniform();
                        let x: f64 = match (uniform() * 40.0) as u32 {
                            0 => -r,
                            1 => 0.0,
                            2 => 1.0 + r,
                            3 => 0.5,
                            _ => match spec.unit {
                                "1" => r,
                                "m" => 0.001 + 0.1 * r,
                                "s" => 1e-6 * (1.0 + 1e3 * r),
                                _ => 10.0 * r,
                            },
                        };
                        x.to_string()
                    })
                    .collect();
                let row = RowCells::Cells(cells);
                let quick = table.row(&row, &contract.validator);
                let whole = table.validated_row(&row, &contract.validator);
                assert_eq!(format!("{quick:?}"), format!("{whole:?}"), "row {row:?}");
                if let (Some(Some(template)), RowCells::Cells(cells)) = (table.template.get(), &row)
                {
                    fast += usize::from(template.row(cells).is_some());
                }
                refused += usize::from(whole.is_err());
            }
        }
        assert!(
            fast > 1000 && refused > 1000,
            "both paths are taken: {fast} fast, {refused} refused"
        );
    }
}

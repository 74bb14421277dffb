//! Errors of parsing and validating a model file's text (reading the
//! file, and its errors, are the caller's).

use core::fmt;

/// What is wrong with one field.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// A number is NaN or infinite.
    NotFinite,
    /// A number beyond [`MAX_MAGNITUDE`](super::types::MAX_MAGNITUDE) in magnitude
    /// (no arm has it; the uncertainty box would overflow).
    TooLarge(f64),
    /// A quantity that must be ≥ 0 (or > 0) is not.
    Negative(f64),
    /// A quantity that must be strictly positive is zero or negative.
    NotPositive(f64),
    /// A lower bound exceeds its upper bound.
    OutOfOrder {
        /// Lower end found.
        lo: f64,
        /// Upper end found.
        hi: f64,
    },
    /// An inertia tensor is not positive definite.
    NotPositiveDefinite,
    /// Principal moments violate `I1 + I2 ≥ I3` (no rigid body has them).
    TriangleInequality {
        /// The principal moments, ascending.
        principal: [f64; 3],
    },
    /// The file lists a different number of items than the product supports.
    WrongCount {
        /// Found in the file.
        found: usize,
        /// Required.
        expected: usize,
    },
    /// The file lists more or fewer items than the product supports.
    CountOutOfRange {
        /// Found in the file.
        found: usize,
        /// Fewest allowed.
        min: usize,
        /// Most allowed.
        max: usize,
    },
    /// An index outside its range.
    OutOfRange {
        /// The index found.
        found: usize,
        /// Smallest allowed.
        min: usize,
        /// Largest allowed.
        max: usize,
    },
    /// The same item is given twice.
    Duplicate,
    /// A free-text reason.
    Other(String),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::NotFinite => write!(f, "is NaN or infinite; give a finite number"),
            Problem::TooLarge(v) => write!(
                f,
                "is {v}; values beyond ±{:e} (SI units) are not a robot",
                super::types::MAX_MAGNITUDE
            ),
            Problem::Negative(v) => write!(f, "is {v}, must not be negative"),
            Problem::NotPositive(v) => write!(f, "is {v}, must be strictly positive"),
            Problem::OutOfOrder { lo, hi } => {
                write!(f, "bounds out of order: lower {lo} > upper {hi}")
            }
            Problem::NotPositiveDefinite => write!(
                f,
                "inertia tensor is not positive definite (give [Ixx, Ixy, Ixz, Iyy, Iyz, Izz] about the centre of mass)"
            ),
            Problem::TriangleInequality { principal } => write!(
                f,
                "principal moments {principal:?} violate the triangle inequality I1 + I2 >= I3: no rigid body has this inertia"
            ),
            Problem::WrongCount { found, expected } => {
                write!(f, "has {found} entries, expected {expected}")
            }
            Problem::CountOutOfRange { found, min, max } => {
                write!(
                    f,
                    "has {found} entries; between {min} and {max} are supported"
                )
            }
            Problem::OutOfRange { found, min, max } => {
                write!(f, "is {found}, must be in {min}..={max}")
            }
            Problem::Duplicate => write!(f, "is given more than once"),
            Problem::Other(s) => write!(f, "{s}"),
        }
    }
}

/// Failure to parse or validate a model file's text.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file is not valid TOML or does not match the format (unknown or
    /// missing field, wrong type); the message names the field and line.
    #[error("model file does not match the format: {0}")]
    Format(String),
    /// A field has a value the model cannot accept.
    #[error("model field `{field}` {problem}")]
    Invalid {
        /// Path of the field, e.g. `joints[4].link.inertia`.
        field: String,
        /// What is wrong.
        problem: Problem,
    },
}

impl ModelError {
    pub(crate) fn invalid(field: impl Into<String>, problem: Problem) -> Self {
        ModelError::Invalid {
            field: field.into(),
            problem,
        }
    }
}

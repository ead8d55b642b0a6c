//! Columnar solve batches: K problems as a handful of float64 arrays in one `.npz`
//! (encoding `application/x-npz`), answered with an `.npz` of wrenches, residuals and status
//! codes (`schemas/columnar.md`).

use crate::npz::{self, Dtype, Member};

/// The Zenoh encoding of columnar payloads and of their replies.
pub const NPZ_ENCODING: &str = "application/x-npz";

/// K problems of `arms` arms each, every array in C order (problem, arm, component), task
/// coordinates: the request arrays of a columnar solve.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ColumnarProblems {
    /// Arms per problem (n ≥ 1), the same for every problem.
    pub arms: usize,
    /// (K, n, 3): grapple origins r_i [m].
    pub grapple_positions: Vec<f64>,
    /// (K, 3): the load's centre of mass r_c [m].
    pub com: Vec<f64>,
    /// (K, 6): h = [force; torque] at the CoM, task axes [N, N m].
    pub required_wrench: Vec<f64>,
    /// (K, n, 6): diag(C_i), every entry > 0; `None`: C_i = I.
    pub cost_diagonal: Option<Vec<f64>>,
}

impl ColumnarProblems {
    /// K problems of `arms` arms with identity costs (set `cost_diagonal` for others).
    pub fn new(
        arms: usize,
        grapple_positions: Vec<f64>,
        com: Vec<f64>,
        required_wrench: Vec<f64>,
    ) -> Self {
        ColumnarProblems {
            arms,
            grapple_positions,
            com,
            required_wrench,
            cost_diagonal: None,
        }
    }

    /// How many problems (K), from `com`.
    pub fn len(&self) -> usize {
        self.com.len() / 3
    }

    /// True when there is no problem.
    pub fn is_empty(&self) -> bool {
        self.com.is_empty()
    }

    /// The payload: the `.npz` the service reads, or why these arrays cannot make one (their
    /// lengths disagree with K and n).
    pub fn to_npz(&self) -> std::result::Result<Vec<u8>, String> {
        let (k, n) = (self.len(), self.arms);
        let mut members = Vec::with_capacity(4);
        for (name, values, shape) in [
            ("grapple_positions", &self.grapple_positions, vec![k, n, 3]),
            ("com", &self.com, vec![k, 3]),
            ("required_wrench", &self.required_wrench, vec![k, 6]),
        ]
        .into_iter()
        .chain(
            self.cost_diagonal
                .as_ref()
                .map(|costs| ("cost_diagonal", costs, vec![k, n, 6])),
        ) {
            let expected: usize = shape.iter().product();
            if values.len() != expected || self.com.len() % 3 != 0 {
                return Err(format!(
                    "{name} has {} values, not {expected} (shape {shape:?})",
                    values.len()
                ));
            }
            members.push(Member {
                name,
                shape,
                values,
            });
        }
        npz::write(&members)
    }
}

/// The answer to a columnar solve, arrays in C order.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ColumnarAnswer {
    /// Arms per problem (n).
    pub arms: usize,
    /// (K, n, 6): φ_i = [f_i; t_i], the wrench arm i applies to the load at its grapple
    /// origin, task axes [N, N m].
    pub wrenches: Vec<f64>,
    /// (K,): max|B·φ − h| [N or N m].
    pub residual: Vec<f64>,
    /// (K,): 0 optimal, 1 inaccurate (the residual exceeds 1e-9·max|h|).
    pub status: Vec<i8>,
}

impl ColumnarAnswer {
    /// Read the service's reply `.npz` (K and n from the shape of its `wrenches`).
    pub fn from_npz(bytes: &[u8]) -> std::result::Result<Self, String> {
        let arrays = npz::read(bytes)?;
        let (problems, arms) = match arrays.get("wrenches").map(|w| w.shape.as_slice()) {
            Some(&[problems, arms, 6]) => (problems, arms),
            Some(shape) => return Err(format!("wrenches has shape {shape:?}, not (K, n, 6)")),
            None => return Err("the reply has no wrenches".to_owned()),
        };
        let get = |name: &str, dtype: Dtype, shape: Vec<usize>| {
            let array = arrays
                .get(name)
                .ok_or_else(|| format!("the reply has no {name}"))?;
            if array.dtype != dtype || array.shape != shape {
                return Err(format!(
                    "{name}: {:?} {:?}, not {dtype:?} {shape:?}",
                    array.dtype, array.shape
                ));
            }
            Ok(array)
        };
        Ok(ColumnarAnswer {
            arms,
            wrenches: get("wrenches", Dtype::F64, vec![problems, arms, 6])?.to_f64(),
            residual: get("residual", Dtype::F64, vec![problems])?.to_f64(),
            status: get("status", Dtype::I8, vec![problems])?.to_i8(),
        })
    }
}

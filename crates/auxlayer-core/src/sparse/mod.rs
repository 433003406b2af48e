//! Compressed sparse rows: the one matrix type of the agent core.
//!
//! Products sum each row's entries in ascending column order, which is the order a dense
//! row-major product uses (its zero terms add nothing), so the results do not depend on
//! the storage. Matrices up to [`SMALL`] x [`SMALL`] also keep their entries column-major
//! for an unrolled product, and a diagonal matrix is multiplied as one. Larger matrices
//! are multiplied from a sliced copy (`Sliced`, built on the first product), whose rows
//! are summed side by side; pair products of large matrices read their vectors in an
//! order of locality (`locality_order`).

mod csr;
mod extremes;
mod locality;
mod rows;
mod sliced;
#[cfg(test)]
mod tests;

pub use csr::{Csr, SMALL};
pub use extremes::RowExtremes;

//! The integrators: an embedded Runge-Kutta method with error control and dense output
//! (Dormand-Prince 5(4), Hairer's continuous extension of order 4), and exact first-root
//! isolation of polynomial trigger functions along a step.
//!
//! Nothing here knows about layers or triggers: [`Dopri5`] advances `y' = f(t, y)` one
//! step at a time and interpolates inside the last step; [`RootIsolator`] finds the first
//! `theta` in `[0, 1]` where a polynomial of degree <= 8, given by samples, becomes `>= 0`.

mod dopri5;
mod roots;
mod tableau;
#[cfg(test)]
mod testing;

pub use dopri5::{initial_step, next_step, Dopri5, ERROR_ORDER};
pub use roots::{RootIsolator, DEGREE};

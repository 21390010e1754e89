//! Synthetic labelled performers for tests and the demo.
pub mod postures;
pub mod rng;
pub mod skeleton;

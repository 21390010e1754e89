//! Standard body.

//! Body map.

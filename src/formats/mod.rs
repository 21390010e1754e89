//! File formats. (Readers are owned elsewhere; this branch adds the BVH writer.)

pub mod bvh_write;

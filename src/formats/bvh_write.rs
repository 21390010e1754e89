//! BVH writer (another engineer).

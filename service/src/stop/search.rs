//! Minimum verified stop time (placeholder while being written).

//! RRT family (paper section III).

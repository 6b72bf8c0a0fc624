//! Built-in scenarios: `trap` (paper Fig. 8c) and `paper-city` (section V).

//! Prior-path bank (paper section IV).

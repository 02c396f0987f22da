//! Output files (INTERFACE.md, Output directory).

//! The coupled loop (MODEL.md §6).

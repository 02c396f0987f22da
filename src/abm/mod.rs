//! Agent-based model (MODEL.md §5–7).

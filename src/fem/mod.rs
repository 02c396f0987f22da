//! Native finite elements (MODEL.md §1–4, §8).

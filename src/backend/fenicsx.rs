//! dolfinx backend through PyO3 (to be filled in).

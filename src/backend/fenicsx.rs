//! dolfinx backend through PyO3.

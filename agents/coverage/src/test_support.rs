//! What the unit tests of this crate share: the paper's Section IV actuator and domain.

use nalgebra::Vector2;

use crate::actuator::PolynomialActuator;
use crate::domain::Domain;
use crate::free_space::FreeSpace;
use crate::geometry::Rect;
use crate::grid::Grid;

/// Eq. (25) with the paper's `α_M = 5`, `r_m = 0.5`, `R = 10`.
pub const ACT: PolynomialActuator = PolynomialActuator {
    max_action: 5.0,
    full_action_fraction: 0.5,
    range: 10.0,
};

/// The paper's 100 x 100 domain at resolution 1, `Λ* = 100`, `Φ = 1`, `J = 3`.
pub fn domain() -> Domain {
    Domain::new(
        Grid::new(Vector2::new(100.0, 100.0), 1.0),
        3,
        |_| 100.0,
        |_| 1.0,
        0.0,
    )
}

/// The paper's domain with one wall, x in [40, 42] from y = 0 to 60 (a door above it),
/// line of sight on, robots of radius 0.5.
pub fn walled(line_of_sight: bool) -> Domain {
    let grid = Grid::new(Vector2::new(100.0, 100.0), 1.0);
    let free = FreeSpace::new(
        &grid,
        vec![Rect::new(40.0, 0.0, 42.0, 60.0)],
        0.5,
        line_of_sight,
    );
    Domain::new(grid, 3, |_| 100.0, |_| 1.0, 0.0).among(free)
}

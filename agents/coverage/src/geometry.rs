//! Plane geometry shared by the scenario, the world and the tests: axis-aligned boxes
//! (interior walls).

use nalgebra::Vector2;

/// An axis-aligned rectangle `[min, max]` of the plane, e.g. an interior wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub min: Vector2<f64>,
    pub max: Vector2<f64>,
}

impl Rect {
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
        Rect {
            min: Vector2::new(x0, y0),
            max: Vector2::new(x1, y1),
        }
    }

    /// Whether `p` lies in the rectangle (its border included).
    pub fn contains(&self, p: Vector2<f64>) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// Whether the interiors of the two rectangles meet (touching borders do not).
    pub fn overlaps(&self, other: &Rect) -> bool {
        self.min.x < other.max.x
            && other.min.x < self.max.x
            && self.min.y < other.max.y
            && other.min.y < self.max.y
    }

    /// The smallest rectangle holding `points` (`None` if there are none).
    pub fn around(points: &[Vector2<f64>]) -> Option<Rect> {
        let first = *points.first()?;
        Some(points.iter().fold(
            Rect {
                min: first,
                max: first,
            },
            |r, p| Rect {
                min: r.min.inf(p),
                max: r.max.sup(p),
            },
        ))
    }

    /// The rectangle grown by `margin` on every side.
    pub fn grown(&self, margin: f64) -> Rect {
        Rect {
            min: self.min.add_scalar(-margin),
            max: self.max.add_scalar(margin),
        }
    }

    /// Distance from `p` to the rectangle (0 inside).
    pub fn distance(&self, p: Vector2<f64>) -> f64 {
        let dx = (self.min.x - p.x).max(p.x - self.max.x).max(0.0);
        let dy = (self.min.y - p.y).max(p.y - self.max.y).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_zero_inside_and_euclidean_outside() {
        let r = Rect::new(1.0, 1.0, 3.0, 2.0);
        assert_eq!(r.distance(Vector2::new(2.0, 1.5)), 0.0);
        assert_eq!(r.distance(Vector2::new(5.0, 1.5)), 2.0);
        assert_eq!(r.distance(Vector2::new(6.0, 6.0)), 5.0);
    }
}

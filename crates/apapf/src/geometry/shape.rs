use super::polygon::{convex_parts, polygon_area, validate_polygon};
use super::{vec2, Vec2};
use crate::error::{require_finite, require_positive, Error, Result};
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::shape::SharedShape;
use serde::{Deserialize, Serialize};

/// An obstacle's shape as a user writes it (scenario files use the same fields).
///
/// Rectangles are `size = [width, height]` around `center`, rotated by `angle`
/// radians; polygons are simple (non-self-intersecting), convex or not.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    Rectangle {
        center: [f64; 2],
        size: [f64; 2],
        #[serde(default)]
        angle: f64,
    },
    Polygon {
        points: Vec<[f64; 2]>,
    },
    /// One obstacle made of several non-overlapping parts (e.g. the rectangles of a
    /// building read from an occupancy grid): one id, one repulsive weight.
    Compound {
        parts: Vec<Shape>,
    },
}

impl Shape {
    /// Axis-aligned rectangle from its min and max corners.
    pub fn aabb_rect(min: Vec2, max: Vec2) -> Shape {
        let c = (min + max) * 0.5;
        let s = max - min;
        Shape::Rectangle { center: [c.x, c.y], size: [s.x, s.y], angle: 0.0 }
    }

    /// Checks sizes and coordinates; polygons must be simple with non-zero area.
    /// Errors name the offending field relative to the shape.
    pub fn validate(&self) -> Result<()> {
        match self {
            Shape::Circle { center, radius } => {
                require_finite("center[0]", center[0])?;
                require_finite("center[1]", center[1])?;
                require_positive("radius", *radius)?;
            }
            Shape::Rectangle { center, size, angle } => {
                require_finite("center[0]", center[0])?;
                require_finite("center[1]", center[1])?;
                require_positive("size[0]", size[0])?;
                require_positive("size[1]", size[1])?;
                require_finite("angle", *angle)?;
            }
            Shape::Polygon { points } => {
                let pts: Vec<Vec2> = points.iter().map(|p| vec2(p[0], p[1])).collect();
                validate_polygon(&pts)?;
            }
            Shape::Compound { parts } => {
                if parts.is_empty() {
                    return Err(Error::argument("parts", "a compound needs at least one part"));
                }
                for (i, p) in parts.iter().enumerate() {
                    if matches!(p, Shape::Compound { .. }) {
                        return Err(Error::argument(format!("parts[{i}]"), "compounds cannot be nested"));
                    }
                    p.validate().map_err(|e| e.in_field(&format!("parts[{i}]")))?;
                }
            }
        }
        Ok(())
    }

    /// Area in square metres.
    pub fn area(&self) -> f64 {
        match self {
            Shape::Circle { radius, .. } => std::f64::consts::PI * radius * radius,
            Shape::Rectangle { size, .. } => size[0] * size[1],
            Shape::Polygon { points } => {
                let pts: Vec<Vec2> = points.iter().map(|p| vec2(p[0], p[1])).collect();
                polygon_area(&pts).abs()
            }
            Shape::Compound { parts } => parts.iter().map(Shape::area).sum(),
        }
    }

    /// The same shape moved by `d`.
    pub fn translated(&self, d: Vec2) -> Shape {
        match self {
            Shape::Circle { center, radius } => {
                Shape::Circle { center: [center[0] + d.x, center[1] + d.y], radius: *radius }
            }
            Shape::Rectangle { center, size, angle } => {
                Shape::Rectangle { center: [center[0] + d.x, center[1] + d.y], size: *size, angle: *angle }
            }
            Shape::Polygon { points } => {
                Shape::Polygon { points: points.iter().map(|p| [p[0] + d.x, p[1] + d.y]).collect() }
            }
            Shape::Compound { parts } => Shape::Compound { parts: parts.iter().map(|p| p.translated(d)).collect() },
        }
    }

    /// A reference point inside or at the centre of the shape.
    pub fn center(&self) -> Vec2 {
        match self {
            Shape::Circle { center, .. } | Shape::Rectangle { center, .. } => vec2(center[0], center[1]),
            Shape::Polygon { points } => {
                let n = points.len().max(1) as f64;
                let s = points.iter().fold(vec2(0.0, 0.0), |acc, p| acc + vec2(p[0], p[1]));
                s / n
            }
            Shape::Compound { parts } => {
                let total: f64 = parts.iter().map(Shape::area).sum::<f64>().max(1e-300);
                parts.iter().fold(vec2(0.0, 0.0), |acc, p| acc + p.center() * (p.area() / total))
            }
        }
    }

    /// Converts to a parry shape and its placement. Non-convex polygons become a
    /// compound of convex pieces. The shape must have been validated.
    pub fn to_parry(&self) -> Result<(PPose, SharedShape)> {
        match self {
            Shape::Circle { center, radius } => {
                Ok((PPose::new(vec2(center[0], center[1]), 0.0), SharedShape::ball(*radius)))
            }
            Shape::Rectangle { center, size, angle } => {
                Ok((PPose::new(vec2(center[0], center[1]), *angle), SharedShape::cuboid(size[0] * 0.5, size[1] * 0.5)))
            }
            Shape::Polygon { points } => {
                let pts: Vec<Vec2> = points.iter().map(|p| vec2(p[0], p[1])).collect();
                let ccw = validate_polygon(&pts)?;
                let parts = convex_parts(&ccw);
                let mut pieces = Vec::with_capacity(parts.len());
                for part in parts {
                    let s = SharedShape::convex_polyline(part).ok_or_else(|| {
                        Error::argument("points", "polygon could not be decomposed into convex parts")
                    })?;
                    pieces.push((PPose::IDENTITY, s));
                }
                if pieces.len() == 1 {
                    Ok(pieces.pop().expect("one piece"))
                } else {
                    Ok((PPose::IDENTITY, SharedShape::compound(pieces)))
                }
            }
            Shape::Compound { parts } => {
                let mut pieces = Vec::with_capacity(parts.len());
                for p in parts {
                    let (pose, shape) = p.to_parry()?;
                    match shape.as_compound() {
                        // A non-convex polygon part: flatten its convex pieces.
                        Some(c) => pieces.extend(c.shapes().iter().map(|(lp, s)| (pose * *lp, s.clone()))),
                        None => pieces.push((pose, shape)),
                    }
                }
                Ok((PPose::IDENTITY, SharedShape::compound(pieces)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_field() {
        let c = Shape::Circle { center: [0.0, 0.0], radius: -1.0 };
        assert!(c.validate().unwrap_err().to_string().contains("radius"));
        let r = Shape::Rectangle { center: [f64::INFINITY, 0.0], size: [1.0, 1.0], angle: 0.0 };
        assert!(r.validate().unwrap_err().to_string().contains("center[0]"));
    }

    #[test]
    fn compound_is_one_shape_of_many_parts() {
        let c = Shape::Compound {
            parts: vec![
                Shape::Rectangle { center: [0.5, 0.5], size: [1.0, 1.0], angle: 0.0 },
                Shape::Rectangle { center: [1.5, 0.5], size: [1.0, 1.0], angle: 0.0 },
            ],
        };
        c.validate().unwrap();
        assert!((c.area() - 2.0).abs() < 1e-12);
        assert!((c.center() - vec2(1.0, 0.5)).length() < 1e-12);
        let (pose, shape) = c.to_parry().unwrap();
        assert!((shape.compute_aabb(&pose).maxs.x - 2.0).abs() < 1e-12);
        let nested = Shape::Compound { parts: vec![c.clone()] };
        assert!(nested.validate().unwrap_err().to_string().contains("nested"));
    }

    #[test]
    fn serde_round_trip_uses_type_tag() {
        let s = Shape::Rectangle { center: [1.0, 2.0], size: [3.0, 4.0], angle: 0.5 };
        let j = serde_json::to_string(&s).unwrap();
        assert!(j.contains("\"type\":\"rectangle\""));
        let back: Shape = serde_json::from_str(&j).unwrap();
        assert_eq!(back, s);
    }
}

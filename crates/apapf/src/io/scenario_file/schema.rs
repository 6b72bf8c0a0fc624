//! The schema as written in files (serde structs; field errors carry dotted paths).

use crate::error::{Error, Result};
use crate::geometry::Shape;
use crate::scenario::GoalRegion;
use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioDoc {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) name: Option<String>,
    pub(super) bounds: BoundsDoc,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) vehicle: Option<VehicleDoc>,
    pub(super) start: StartDoc,
    pub(super) goal: GoalRegion,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) obstacles: Vec<ShapeDoc>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) events: Vec<EventDoc>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) hidden: Vec<ShapeDoc>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) moving: Vec<MovingDoc>,
}

/// A moving obstacle: its shape in its own frame and either timed waypoints or a
/// start pose with a constant velocity.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MovingDoc {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) id: Option<u64>,
    pub(super) shape: ShapeDoc,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) waypoints: Option<Vec<[f64; 4]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) start: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) velocity: Option<[f64; 2]>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct BoundsDoc {
    pub(super) min: [f64; 2],
    pub(super) max: [f64; 2],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StartDoc {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) theta: f64,
}

/// A preset, full parameters, or a preset with some parameters overridden.
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct VehicleDoc {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) preset: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) wheelbase: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) rear_overhang: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_steer: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_steer_rate: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) speed: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) dt: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_speed: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_accel: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_brake: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_lateral_accel: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "snake_case")]
pub(super) enum ShapeKind {
    Circle,
    Rectangle,
    Polygon,
    Compound,
}

impl ShapeKind {
    pub(super) fn name(self) -> &'static str {
        match self {
            ShapeKind::Circle => "circle",
            ShapeKind::Rectangle => "rectangle",
            ShapeKind::Polygon => "polygon",
            ShapeKind::Compound => "compound",
        }
    }

    pub(super) fn fields(self) -> &'static [&'static str] {
        match self {
            ShapeKind::Circle => &["center", "radius"],
            ShapeKind::Rectangle => &["center", "size", "angle"],
            ShapeKind::Polygon => &["points"],
            ShapeKind::Compound => &["parts"],
        }
    }
}

/// An obstacle (with optional `id`) or a part of a compound obstacle (no `id`).
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct ShapeDoc {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) id: Option<u64>,
    #[serde(rename = "type")]
    pub(super) kind: Option<ShapeKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) center: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) size: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) angle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) points: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) parts: Option<Vec<ShapeDoc>>,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "snake_case")]
pub(super) enum ActionKind {
    Add,
    Move,
    Remove,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EventDoc {
    pub(super) time: f64,
    pub(super) action: ActionKind,
    pub(super) id: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) to: Option<[f64; 2]>,
    #[serde(rename = "type", default, skip_serializing_if = "Option::is_none")]
    pub(super) kind: Option<ShapeKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) center: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) size: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) angle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) points: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) parts: Option<Vec<ShapeDoc>>,
}

impl EventDoc {
    pub(super) fn has_shape_fields(&self) -> bool {
        self.center.is_some()
            || self.radius.is_some()
            || self.size.is_some()
            || self.angle.is_some()
            || self.points.is_some()
            || self.parts.is_some()
    }

    pub(super) fn shape_doc(&self) -> ShapeDoc {
        ShapeDoc {
            id: None,
            kind: self.kind,
            center: self.center,
            radius: self.radius,
            size: self.size,
            angle: self.angle,
            points: self.points.clone(),
            parts: self.parts.as_ref().map(|p| p.iter().map(ShapeDoc::clone_fields).collect()),
        }
    }
}

impl ShapeDoc {
    pub(super) fn clone_fields(&self) -> ShapeDoc {
        ShapeDoc {
            id: self.id,
            kind: self.kind,
            center: self.center,
            radius: self.radius,
            size: self.size,
            angle: self.angle,
            points: self.points.clone(),
            parts: self.parts.as_ref().map(|p| p.iter().map(ShapeDoc::clone_fields).collect()),
        }
    }

    pub(super) fn present_fields(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.center.is_some() {
            v.push("center");
        }
        if self.radius.is_some() {
            v.push("radius");
        }
        if self.size.is_some() {
            v.push("size");
        }
        if self.angle.is_some() {
            v.push("angle");
        }
        if self.points.is_some() {
            v.push("points");
        }
        if self.parts.is_some() {
            v.push("parts");
        }
        v
    }

    /// The shape described by these fields, validated. Errors name fields relative
    /// to this table. `nested` is true for compound parts (no compound inside).
    pub(super) fn to_shape(&self, nested: bool) -> Result<Shape> {
        let kind = self.kind.ok_or_else(|| {
            Error::argument("type", "missing required field (one of: circle, rectangle, polygon, compound)")
        })?;
        for f in self.present_fields() {
            if !kind.fields().contains(&f) {
                return Err(Error::argument(
                    f,
                    format!(
                        "does not apply to a {} (a {} has: {})",
                        kind.name(),
                        kind.name(),
                        kind.fields().join(", ")
                    ),
                ));
            }
        }
        let missing = |f: &str| Error::argument(f, format!("missing required field for a {}", kind.name()));
        let shape = match kind {
            ShapeKind::Circle => Shape::Circle {
                center: self.center.ok_or_else(|| missing("center"))?,
                radius: self.radius.ok_or_else(|| missing("radius"))?,
            },
            ShapeKind::Rectangle => Shape::Rectangle {
                center: self.center.ok_or_else(|| missing("center"))?,
                size: self.size.ok_or_else(|| missing("size"))?,
                angle: self.angle.unwrap_or(0.0),
            },
            ShapeKind::Polygon => Shape::Polygon { points: self.points.clone().ok_or_else(|| missing("points"))? },
            ShapeKind::Compound => {
                if nested {
                    return Err(Error::argument("type", "a compound part cannot itself be a compound"));
                }
                let docs = self.parts.as_ref().ok_or_else(|| missing("parts"))?;
                let mut parts = Vec::with_capacity(docs.len());
                for (i, d) in docs.iter().enumerate() {
                    let field = format!("parts[{i}]");
                    if d.id.is_some() {
                        return Err(Error::argument(format!("{field}.id"), "a compound part has no id of its own"));
                    }
                    parts.push(d.to_shape(true).map_err(|e| e.in_field(&field))?);
                }
                Shape::Compound { parts }
            }
        };
        shape.validate()?;
        Ok(shape)
    }

    pub(super) fn from_shape(id: Option<u64>, shape: &Shape) -> ShapeDoc {
        let mut d = ShapeDoc { id, ..ShapeDoc::default() };
        match shape {
            Shape::Circle { center, radius } => {
                d.kind = Some(ShapeKind::Circle);
                d.center = Some(*center);
                d.radius = Some(*radius);
            }
            Shape::Rectangle { center, size, angle } => {
                d.kind = Some(ShapeKind::Rectangle);
                d.center = Some(*center);
                d.size = Some(*size);
                d.angle = Some(*angle);
            }
            Shape::Polygon { points } => {
                d.kind = Some(ShapeKind::Polygon);
                d.points = Some(points.clone());
            }
            Shape::Compound { parts } => {
                d.kind = Some(ShapeKind::Compound);
                d.parts = Some(parts.iter().map(|p| ShapeDoc::from_shape(None, p)).collect());
            }
        }
        d
    }
}

// ---------------------------------------------------------------------------
// Document -> scenario.

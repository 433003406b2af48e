//! The heading arrows of the plane views: a robot's pose, hollow at its start, filled at
//! its end and in the animation's frames.

use crate::geom::{Pt, Rect};
use crate::paint::{DrawResult, Painter};
use crate::plane_labels::arrow_len;
use crate::style::Metrics;
use plotters::prelude::*;

/// The outline of a heading arrow centred on `p`, pointing along `heading` (plane angle).
pub(crate) fn arrow_shape(p: Pt, heading: f64, len: f64) -> Vec<Pt> {
    // Pixel y grows downwards, so the plane angle is mirrored.
    let (d, n) = (
        (heading.cos(), -heading.sin()),
        (heading.sin(), heading.cos()),
    );
    let at = |a: f64, b: f64| (p.0 + d.0 * a + n.0 * b, p.1 + d.1 * a + n.1 * b);
    vec![
        at(0.6 * len, 0.0),
        at(-0.4 * len, 0.38 * len),
        at(-0.15 * len, 0.0),
        at(-0.4 * len, -0.38 * len),
    ]
}

/// Draws a heading arrow at `p`: filled in `color` with a dark edge, or white with an
/// edge `width` pixels wide in `color`.
pub(crate) fn draw_arrow<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    p: Pt,
    heading: f64,
    len: f64,
    color: RGBColor,
    filled: bool,
    width: u32,
) -> DrawResult {
    let heading = if heading.is_finite() { heading } else { 0.0 };
    let shape = arrow_shape(p, heading, len);
    if filled {
        painter.polygon(&shape, color.mix(1.0))?;
    } else {
        painter.polygon(&shape, WHITE.mix(1.0))?;
    }
    let mut outline = shape.clone();
    outline.push(shape[0]);
    let big = Rect {
        left: f64::MIN,
        top: f64::MIN,
        right: f64::MAX,
        bottom: f64::MAX,
    };
    let edge = if filled {
        BLACK.mix(0.6)
    } else {
        color.mix(1.0)
    };
    painter.polyline(&outline, edge, if filled { 1 } else { width }, None, &big)?;
    Ok(())
}

/// The box taken by an arrow at `q`.
pub(crate) fn arrow_box(q: Pt, m: &Metrics) -> Rect {
    Rect {
        left: q.0,
        top: q.1,
        right: q.0,
        bottom: q.1,
    }
    .inflate(arrow_len(m) * 0.5)
}

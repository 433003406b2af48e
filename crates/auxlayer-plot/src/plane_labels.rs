//! Where a plane view writes its robots' labels: beside each end pose, off everything
//! drawn (paths, rays, arrows and the other labels).

use crate::geom::{self, Pt, Rect};
use crate::paint::{Anchor, DrawResult, Painter};
use crate::style::Metrics;
use plotters::prelude::*;

/// Candidate places for the label of a robot at pixel `p`: outwards from the centre (off
/// the circle), inwards, behind and ahead of the arrow; best first.
pub(crate) fn label_spots(
    p: Pt,
    heading: f64,
    centre: Option<Pt>,
    text_h: f64,
    m: &Metrics,
) -> Vec<(Pt, Anchor)> {
    let radial = match centre {
        Some(c) if (p.0 - c.0).hypot(p.1 - c.1) > 1.0 => {
            let l = (p.0 - c.0).hypot(p.1 - c.1);
            ((p.0 - c.0) / l, (p.1 - c.1) / l)
        }
        _ => (0.0, -1.0),
    };
    let heading = if heading.is_finite() { heading } else { 0.0 };
    let ahead = (heading.cos(), -heading.sin());
    let off = arrow_len(m) * 0.55 + 6.0 * m.s;
    [radial, (-radial.0, -radial.1), (-ahead.0, -ahead.1), ahead]
        .into_iter()
        .map(|d| {
            if d.0 > 0.35 {
                ((p.0 + d.0 * off, p.1 + d.1 * off), Anchor::CenterLeft)
            } else if d.0 < -0.35 {
                ((p.0 + d.0 * off, p.1 + d.1 * off), Anchor::CenterRight)
            } else {
                let o = off + text_h / 2.0;
                ((p.0 + d.0 * o, p.1 + d.1 * o), Anchor::Center)
            }
        })
        .collect()
}

pub(crate) fn label_size(m: &Metrics) -> f64 {
    m.legend * 0.85
}

pub(crate) fn arrow_len(m: &Metrics) -> f64 {
    26.0 * m.s
}

/// Farther places for a label, when the near ones of [`label_spots`] all meet something
/// drawn: rings of 24 directions around `p`, nearest ring first.
fn far_spots(p: Pt, m: &Metrics) -> Vec<(Pt, Anchor)> {
    let step = (arrow_len(m) * 0.55 + 6.0 * m.s) * 0.5;
    let mut out = Vec::new();
    for ring in 3..=24 {
        let r = step * f64::from(ring);
        for k in 0..24 {
            let a = f64::from(k) * std::f64::consts::TAU / 24.0;
            let d = (a.cos(), -a.sin());
            let anchor = if d.0 > 0.35 {
                Anchor::CenterLeft
            } else if d.0 < -0.35 {
                Anchor::CenterRight
            } else {
                Anchor::Center
            };
            out.push(((p.0 + d.0 * r, p.1 + d.1 * r), anchor));
        }
    }
    out
}

/// The distance from `p` to the nearest point of `b`.
fn distance(b: &Rect, p: Pt) -> f64 {
    let dx = (b.left - p.0).max(p.0 - b.right).max(0.0);
    let dy = (b.top - p.1).max(p.1 - b.bottom).max(0.0);
    dx.hypot(dy)
}

/// A robot's label: its text, the pixel position and heading of the pose it is written
/// beside, and what it names on the plane (its path and its circle, as pixel polylines).
pub(crate) struct LabelItem<'a> {
    /// The robot's index in the scene.
    pub robot: usize,
    pub text: &'a str,
    pub at: Pt,
    pub heading: f64,
    pub home: Vec<Vec<Pt>>,
}

/// How far (pixels) a label's box may stand from its robot's path or circle.
pub(crate) fn near_home(m: &Metrics) -> f64 {
    2.0 * arrow_len(m)
}

/// The distance from `b` to the nearest vertex of `lines` (infinite when there is none).
pub(crate) fn distance_to(b: &Rect, lines: &[Vec<Pt>]) -> f64 {
    lines
        .iter()
        .flatten()
        .map(|p| distance(b, *p))
        .fold(f64::INFINITY, f64::min)
}

/// Draws robot labels and adds them to `occupied`: each at the first of its places,
/// nearest first, that is inside the plot, meets nothing drawn (`occupied`: paths, rays,
/// arrows, the other labels; and the `circles`), stands within [`near_home`] of what it
/// names (its robot's path and end pose) and nearer it than any other robot's; else at
/// the place that hides nothing of `occupied` and troubles the least, else near the
/// pose where it covers the least. Returns the boxes drawn, each with its robot's index.
pub(crate) fn place_labels<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    items: &[LabelItem<'_>],
    centre: Option<Pt>,
    rect: &Rect,
    occupied: &mut Vec<Vec<Pt>>,
    circles: &[Vec<Pt>],
    m: &Metrics,
) -> DrawResult<Vec<(usize, Rect)>> {
    let size = label_size(m);
    let pad = (size * 0.2).max(2.0);
    let mut boxes = Vec::new();
    let near = near_home(m);
    for (i, item) in items.iter().enumerate() {
        let (text, q, heading) = (item.text, item.at, item.heading);
        if text.is_empty() {
            continue;
        }
        let (w, h) = painter.text_size(text, size)?;
        let mut best: Option<(f64, f64, Pt, Anchor)> = None;
        let spots = label_spots(q, heading, centre, h, m)
            .into_iter()
            .chain(far_spots(q, m));
        for (k, (at, anchor)) in spots.enumerate() {
            // The white box drawn under the text, and a pixel more.
            let b = anchor.boxed(at, w, h).inflate(pad + 1.0);
            let outside = if rect.contains((b.left, b.top)) && rect.contains((b.right, b.bottom)) {
                0.0
            } else {
                1e6
            };
            // A label nearer another robot's end pose than its own would name that one.
            let own = distance(&b, q);
            let home = distance_to(&b, &item.home);
            let ambiguous = items.iter().enumerate().any(|(j, other)| {
                let o = other.at;
                // (Robots ending at the same place share their labels' places.)
                j != i
                    && (o.0 - q.0).hypot(o.1 - q.1) > 2.0
                    && if home.is_finite() {
                        // Nearer another robot's path or circle than its own.
                        distance_to(&b, &other.home) < home
                    } else {
                        distance(&b, o) <= own
                    }
            });
            // Far from what it names, a label reads as another robot's.
            let astray = if home.is_finite() && home > near {
                1e3 + home
            } else {
                0.0
            };
            // What must not be hidden (paths, rays, arrows, labels) before what had
            // better not be (a circle, where it may name the wrong robot).
            let hard = outside
                + occupied
                    .iter()
                    .map(|p| geom::covered_length(p, &b))
                    .sum::<f64>();
            let soft = astray
                + if ambiguous { 1e3 } else { 0.0 }
                + circles
                    .iter()
                    .map(|p| geom::covered_length(p, &b))
                    .sum::<f64>();
            if hard == 0.0 && soft == 0.0 {
                best = Some((0.0, 0.0, at, anchor));
                break;
            }
            // A place that hides nothing, the least troublesome; while none is found,
            // among the near places one clearly better than the first.
            let near = k < 4;
            let better = match best {
                None => true,
                Some((bh, bs, _, _)) => {
                    if hard == 0.0 {
                        bh > 0.0 || soft < bs
                    } else {
                        near && bh > 0.0 && hard < bh * 0.8 - 1.0
                    }
                }
            };
            if better {
                best = Some((hard, soft, at, anchor));
            }
        }
        if let Some((_, _, at, anchor)) = best {
            let b = painter.boxed_text(text, at, size, anchor)?;
            occupied.extend(geom::rect_marks(&b));
            boxes.push((item.robot, b));
        }
    }
    Ok(boxes)
}

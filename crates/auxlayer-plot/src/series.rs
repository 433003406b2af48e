//! Drawing a series on a panel: lines, markers and event stems, noting what they cover.

use crate::geom::{self, Mapper, Pt, Rect};
use crate::model::{Marker, Series, Style};
use crate::paint::{DrawResult, Painter};
use crate::style::{pattern, series_points, Metrics, MAX_MARKERS};
use plotters::prelude::*;
use std::collections::HashSet;

/// Points of a series at which its markers go: every shown point of a short series,
/// otherwise points at least `gap` pixels apart along x, starting `phase` (a fraction of
/// `gap`) in, so that the markers of coinciding curves do not hide each other.
pub(crate) fn marker_points(
    mapper: &Mapper,
    s: &Series,
    rect: &Rect,
    gap: f64,
    phase: f64,
) -> Vec<Pt> {
    let pts = distinct_pixels(mapper, s, rect);
    if pts.len() <= 30 {
        return pts;
    }
    let mut out: Vec<Pt> = Vec::new();
    let mut next = pts.first().map_or(0.0, |p| p.0) + phase * gap;
    for p in pts {
        if p.0 >= next {
            out.push(p);
            next = p.0 + gap;
        }
    }
    out
}

/// The outline of a marker centred on `c` with "radius" `r`.
pub(crate) fn marker_shape(marker: Marker, c: Pt, r: f64) -> Option<Vec<Pt>> {
    match marker {
        Marker::Circle => None,
        Marker::Square => {
            let q = r * 0.85;
            Some(vec![
                (c.0 - q, c.1 - q),
                (c.0 + q, c.1 - q),
                (c.0 + q, c.1 + q),
                (c.0 - q, c.1 + q),
            ])
        }
        Marker::Triangle => Some(vec![
            (c.0, c.1 - 1.15 * r),
            (c.0 + r, c.1 + 0.6 * r),
            (c.0 - r, c.1 + 0.6 * r),
        ]),
        Marker::Diamond => Some(vec![
            (c.0, c.1 - 1.2 * r),
            (c.0 + r, c.1),
            (c.0, c.1 + 1.2 * r),
            (c.0 - r, c.1),
        ]),
    }
}

/// Draws one hollow marker (white inside, outlined in `color`).
pub(crate) fn draw_marker<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    marker: Marker,
    c: Pt,
    color: RGBColor,
    m: &Metrics,
) -> DrawResult {
    let r = 6.0 * m.s.max(0.75);
    let w = m.px(2.0);
    match marker_shape(marker, c, r) {
        None => {
            painter.circle(c, r, WHITE.mix(1.0), true, 1)?;
            painter.circle(c, r, color.mix(1.0), false, w)?;
        }
        Some(shape) => {
            painter.polygon(&shape, WHITE.mix(1.0))?;
            let mut outline = shape.clone();
            outline.push(shape[0]);
            let clip = Rect {
                left: f64::MIN,
                top: f64::MIN,
                right: f64::MAX,
                bottom: f64::MAX,
            };
            painter.polyline(&outline, color.mix(1.0), w, None, &clip)?;
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_markers<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    s: &Series,
    mapper: &Mapper,
    rect: &Rect,
    color: RGBColor,
    marker: Marker,
    index: usize,
    m: &Metrics,
    occupied: &mut Vec<Vec<Pt>>,
) -> DrawResult {
    let gap = 48.0 * m.s;
    let phase = (index % 3) as f64 / 3.0;
    let points = if s.style == Style::Markers {
        distinct_pixels(mapper, s, rect)
    } else {
        marker_points(mapper, s, rect, gap, phase)
    };
    for p in points {
        draw_marker(painter, marker, p, color, m)?;
        occupied.extend(geom::rect_marks(
            &Rect {
                left: p.0,
                top: p.1,
                right: p.0,
                bottom: p.1,
            }
            .inflate(6.0 * m.s),
        ));
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_series<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    s: &Series,
    style: Style,
    mapper: &Mapper,
    rect: &Rect,
    color: RGBColor,
    width: u32,
    m: &Metrics,
    occupied: &mut Vec<Vec<Pt>>,
) -> DrawResult {
    let rgba = color.mix(1.0);
    match style {
        Style::Solid | Style::Dashed | Style::DashDot | Style::Dotted => {
            let pat = pattern(style, width, m.s);
            for poly in geom::to_polylines(mapper, &s.x, &s.y) {
                let poly = geom::decimate(&poly);
                if poly.len() == 1 {
                    // An isolated point between gaps: show it as a dot.
                    if rect.contains(poly[0]) {
                        painter.circle(poly[0], f64::from(width), rgba, true, 1)?;
                        occupied.push(poly);
                    }
                    continue;
                }
                let drawn = painter.polyline(&poly, rgba, width, pat.as_deref(), rect)?;
                occupied.extend(drawn);
            }
        }
        Style::Markers if s.marker.is_some() => {}
        Style::Markers => {
            let r = (2.0 + f64::from(width)) * m.s.max(0.75);
            for p in distinct_pixels(mapper, s, rect) {
                painter.circle(p, r, rgba, true, 1)?;
                occupied.push(vec![p]);
            }
        }
        Style::Stems => {
            let base = if mapper.y.log {
                rect.bottom
            } else {
                mapper
                    .map_y(0.0)
                    .unwrap_or(rect.bottom)
                    .clamp(rect.top, rect.bottom)
            };
            // One stem per pixel column and direction, to the farthest tip.
            let cols = (rect.width().ceil() as usize) + 1;
            let mut ext: Vec<(f64, f64)> = vec![(base, base); cols];
            let mut tips = Vec::new();
            for (x, y) in series_points(s) {
                let Some((px, py)) = mapper.map(x, y) else {
                    continue;
                };
                if px < rect.left || px > rect.right {
                    continue;
                }
                let c = ((px - rect.left).round() as usize).min(cols - 1);
                let pyc = py.clamp(rect.top, rect.bottom);
                ext[c].0 = ext[c].0.min(pyc);
                ext[c].1 = ext[c].1.max(pyc);
                if py >= rect.top && py <= rect.bottom {
                    tips.push((px, py));
                }
            }
            // Where stems stand closer than a few pixels they would merge into a filled
            // area: there only their tips are drawn, and a stem only where it stands apart.
            let has: Vec<bool> = ext
                .iter()
                .map(|&(up, down)| (up - base).abs() >= 0.5 || (down - base).abs() >= 0.5)
                .collect();
            let gap = stem_gap(m);
            for (c, &(up, down)) in ext.iter().enumerate() {
                let lo = c.saturating_sub(gap);
                let hi = (c + gap).min(cols - 1);
                if !has[c] || (lo..=hi).any(|k| k != c && has[k]) {
                    continue;
                }
                let x = rect.left + c as f64;
                for tip in [up, down] {
                    if (tip - base).abs() >= 0.5 {
                        painter.line((x, base), (x, tip), rgba, width)?;
                        occupied.push(vec![(x, base), (x, tip)]);
                    }
                }
            }
            let r = (2.0 + f64::from(width)) * m.s.max(0.75);
            for p in dedupe_cap(tips) {
                painter.circle(p, r, rgba, true, 1)?;
                occupied.push(vec![p]);
            }
        }
    }
    Ok(())
}

/// Closest two stems stand, in pixel columns, before only their tips are drawn.
pub(crate) fn stem_gap(m: &Metrics) -> usize {
    (3.0 * m.s).round().max(3.0) as usize
}

pub(crate) fn distinct_pixels(mapper: &Mapper, s: &Series, rect: &Rect) -> Vec<Pt> {
    let pts = series_points(s)
        .filter_map(|(x, y)| mapper.map(x, y))
        .filter(|p| rect.contains(*p))
        .collect();
    dedupe_cap(pts)
}

/// Keeps one point per pixel, in order, and at most [`MAX_MARKERS`] (evenly strided).
pub(crate) fn dedupe_cap(pts: Vec<Pt>) -> Vec<Pt> {
    let mut seen = HashSet::new();
    let uniq: Vec<Pt> = pts
        .into_iter()
        .filter(|p| seen.insert((p.0.round() as i64, p.1.round() as i64)))
        .collect();
    if uniq.len() <= MAX_MARKERS {
        return uniq;
    }
    let stride = uniq.len().div_ceil(MAX_MARKERS);
    uniq.into_iter().step_by(stride).collect()
}

//! A panel's legend: its entries (the labelled series, and the reference lines when the
//! legend stands beside the plot), its size, where it goes and how it is drawn.

use crate::geom::{self, Pt, Rect};
use crate::model::{Legend, Marker, Panel, Style};
use crate::paint::{Anchor, DrawResult, Painter};
use crate::series::draw_marker;
use crate::style::{assign_looks, pattern, Metrics};
use plotters::prelude::*;

/// Legend entry: text, colour, style, line width in pixels and marker.
pub(crate) struct Entry {
    pub text: String,
    pub color: RGBColor,
    pub style: Style,
    pub width: u32,
    pub marker: Option<Marker>,
}

/// Colour of the reference lines.
pub(crate) const REF_COLOR: RGBColor = RGBColor(80, 80, 80);

/// Line style of a panel's `k`-th reference line: they differ when several are drawn.
pub(crate) fn ref_style(k: usize) -> Style {
    [Style::Dashed, Style::Dotted, Style::DashDot][k % 3]
}

/// Whether a panel names its reference lines in its legend beside the plot (rather than
/// beside the lines, where they would hide data).
pub(crate) fn refs_in_legend(panel: &Panel) -> bool {
    panel.legend == Legend::Right
}

/// The legend entries of a panel, in drawing order, with their colours; with the legend
/// beside the plot, the labelled reference lines follow the series.
pub(crate) fn legend_entries(panel: &Panel, m: &Metrics) -> Vec<Entry> {
    let refs = panel
        .ref_lines
        .iter()
        .enumerate()
        .filter(|(_, r)| refs_in_legend(panel) && !r.label.is_empty())
        .map(|(k, r)| Entry {
            text: r.label.clone(),
            color: REF_COLOR,
            style: ref_style(k),
            width: m.px(2.0),
            marker: None,
        })
        .collect::<Vec<_>>();
    panel
        .all_series()
        .zip(assign_looks(panel))
        .filter_map(|((s, on_right), look)| {
            s.label.as_ref().map(|l| Entry {
                text: if on_right {
                    format!("{l} (right axis)")
                } else {
                    l.clone()
                },
                color: RGBColor(look.color.0, look.color.1, look.color.2),
                style: look.style,
                width: m.px(f64::from(s.width.max(1))),
                marker: look.marker,
            })
        })
        .chain(refs)
        .collect()
}

/// How many entries a column of a legend beside the plot holds so that it is at most
/// `max_h` pixels tall: a legend of many agents is set in columns instead of running off
/// the picture.
pub(crate) fn rows_within(n: usize, max_h: f64, m: &Metrics) -> usize {
    let (size, pad) = (m.legend, 10.0 * m.s);
    let row = size * 1.45;
    let fit = ((max_h - 2.0 * pad + (row - size)) / row).floor();
    (fit.max(1.0) as usize).min(n.max(1))
}

/// Size of a legend box of `rows` entries a column: width, height.
pub(crate) fn legend_size<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[Entry],
    m: &Metrics,
    rows: usize,
) -> DrawResult<(f64, f64)> {
    let size = m.legend;
    let pad = 10.0 * m.s;
    let sample = 38.0 * m.s;
    let row = size * 1.45;
    let mut text_w: f64 = 0.0;
    for e in entries {
        text_w = text_w.max(painter.text_size(&e.text, size)?.0);
    }
    let rows = rows.clamp(1, entries.len().max(1));
    let cols = entries.len().div_ceil(rows).max(1);
    Ok((
        pad + cols as f64 * (sample + text_w + 2.0 * pad),
        pad * 2.0 + row * rows as f64 - (row - size),
    ))
}

pub(crate) fn draw_legend<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[Entry],
    rect: &Rect,
    occupied: &[Vec<Pt>],
    refs: &[Vec<Pt>],
    m: &Metrics,
) -> DrawResult<Rect> {
    let (bw, bh) = legend_size(painter, entries, m, entries.len())?;
    let boxr = geom::place_box(rect, bw, bh, 10.0 * m.s, |b| {
        // Hiding a reference line matters less than hiding data.
        occupied
            .iter()
            .map(|p| geom::covered_length(p, b))
            .sum::<f64>()
            + 0.3 * refs.iter().map(|p| geom::covered_length(p, b)).sum::<f64>()
    });
    draw_legend_at(painter, entries, &boxr, m, entries.len())?;
    Ok(boxr)
}

/// Draws the legend box `boxr` with its entries, `rows` a column.
pub(crate) fn draw_legend_at<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[Entry],
    boxr: &Rect,
    m: &Metrics,
    rows: usize,
) -> DrawResult {
    let size = m.legend;
    let pad = 10.0 * m.s;
    let sample = 38.0 * m.s;
    let row = size * 1.45;
    let rows = rows.clamp(1, entries.len().max(1));
    let cols = entries.len().div_ceil(rows).max(1);
    let col_w = (boxr.right - boxr.left - pad) / cols as f64;
    painter.rect(boxr, WHITE.mix(0.85), Some(RGBColor(0, 0, 0).mix(0.35)))?;
    for (k, e) in entries.iter().enumerate() {
        let (x, y) = (boxr.left + col_w * (k / rows) as f64, boxr.top);
        let cy = y + pad + row * (k % rows) as f64 + size / 2.0;
        let (sx0, sx1) = (x + pad, x + pad + sample);
        let c = e.color.mix(1.0);
        let clip = boxr.inflate(1000.0);
        match e.style {
            Style::Markers => {
                if e.marker.is_none() {
                    let r = (2.0 + f64::from(e.width)) * m.s.max(0.75);
                    painter.circle(((sx0 + sx1) / 2.0, cy), r, c, true, 1)?;
                }
            }
            Style::Stems => {
                let r = (2.0 + f64::from(e.width)) * m.s.max(0.75);
                let xm = (sx0 + sx1) / 2.0;
                painter.line((xm, cy + size * 0.45), (xm, cy - size * 0.3), c, e.width)?;
                painter.circle((xm, cy - size * 0.3), r, c, true, 1)?;
            }
            _ => {
                let pat = pattern(e.style, e.width, m.s);
                painter.polyline(&[(sx0, cy), (sx1, cy)], c, e.width, pat.as_deref(), &clip)?;
            }
        }
        if let Some(marker) = e.marker {
            draw_marker(painter, marker, ((sx0 + sx1) / 2.0, cy), e.color, m)?;
        }
        painter.text(&e.text, (sx1 + pad, cy), size, Anchor::CenterLeft)?;
    }
    Ok(())
}

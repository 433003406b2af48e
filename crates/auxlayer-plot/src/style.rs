//! What every drawing shares: sizes for a picture's width, series colours, dash patterns
//! and the finite points of a series. Imported by the figure, its series and legends
//! and the plane view; imports none of them.

use crate::model::{Panel, Series, Style};
use crate::paint::{palette, PALETTE};
use plotters::prelude::*;
use std::collections::HashSet;

/// Most markers (distinct pixels) drawn for one series.
pub const MAX_MARKERS: usize = 50_000;

/// Font sizes and lengths for a picture of a given width.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Metrics {
    pub s: f64,
    pub title: f64,
    pub label: f64,
    pub tick: f64,
    pub legend: f64,
}

impl Metrics {
    pub fn for_width(w: u32) -> Self {
        let s = (f64::from(w) / 1200.0).clamp(0.5, 4.0);
        Metrics {
            s,
            title: 28.0 * s,
            label: 22.0 * s,
            tick: 18.0 * s,
            legend: 18.0 * s,
        }
    }

    pub fn px(&self, v: f64) -> u32 {
        (v * self.s).round().max(1.0) as u32
    }
}

/// Colours for the series of a panel (left then right axis): explicit indices are kept,
/// the others take the next palette entry not used explicitly.
pub(crate) fn assign_colors(panel: &Panel) -> Vec<RGBColor> {
    let explicit: HashSet<usize> = panel
        .all_series()
        .filter_map(|(s, _)| s.color.map(|c| c % PALETTE.len()))
        .collect();
    let mut next = 0usize;
    let mut taken_auto = 0usize;
    panel
        .all_series()
        .map(|(s, _)| match s.color {
            Some(c) => palette(c),
            None => {
                if explicit.len() + taken_auto < PALETTE.len() {
                    while explicit.contains(&(next % PALETTE.len())) {
                        next += 1;
                    }
                }
                let c = palette(next);
                next += 1;
                taken_auto += 1;
                c
            }
        })
        .collect()
}

/// Dash pattern for a line style at line width `w`.
pub(crate) fn pattern(style: Style, w: u32, s: f64) -> Option<Vec<f64>> {
    let u = f64::from(w).max(1.5 * s);
    match style {
        Style::Dashed => Some(vec![6.0 * u, 4.0 * u]),
        Style::DashDot => Some(vec![6.0 * u, 2.5 * u, u, 2.5 * u]),
        Style::Dotted => Some(vec![u, 2.0 * u]),
        _ => None,
    }
}

pub(crate) fn series_points(s: &Series) -> impl Iterator<Item = (f64, f64)> + '_ {
    s.x.iter()
        .zip(&s.y)
        .map(|(&x, &y)| (x, y))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

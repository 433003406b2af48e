//! What every drawing shares: sizes for a picture's width, series colours, dash patterns
//! and the finite points of a series. Imported by the figure, its series and legends
//! and the plane view; imports none of them.

use crate::model::{Marker, Panel, Series, Style};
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

/// The line styles a line series may take, in the order tried when its requested look is
/// taken by an earlier series of the panel.
pub(crate) const LINE_STYLES: [Style; 4] =
    [Style::Solid, Style::Dashed, Style::DashDot, Style::Dotted];

/// The markers a line series may take, in the same way (none first).
const LINE_MARKERS: [Option<Marker>; 5] = [
    None,
    Some(Marker::Circle),
    Some(Marker::Square),
    Some(Marker::Triangle),
    Some(Marker::Diamond),
];

/// How many line series of one panel [`assign_looks`] can tell apart: every colour of the
/// palette, with each line style and each marker (160).
pub const DISTINCT_LINES: usize = PALETTE.len() * LINE_STYLES.len() * LINE_MARKERS.len();

/// What tells two line series apart: colour, line style, marker.
type LookKey = ((u8, u8, u8), Style, Option<Marker>);

/// How a series is drawn: its colour, line style and marker, after [`assign_looks`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeriesLook {
    /// The colour, as red, green, blue.
    pub color: (u8, u8, u8),
    /// The style drawn (for a line series, possibly another dash than requested).
    pub style: Style,
    /// The marker drawn on its points.
    pub marker: Option<Marker>,
}

/// The look of every series of a panel (left then right axis): the colours of
/// [`assign_colors`], and the style and marker each series asks for, except that a line
/// series whose colour, style and marker are those of an earlier line series of the
/// panel (colours repeat past the palette's 8, and callers cycle their own colours) takes
/// the first of the other line styles, then the markers, then the next colours that no
/// earlier line series has: up to [`DISTINCT_LINES`] line series look different. Series
/// whose looks do not collide are drawn as asked, so a panel of a few series is
/// unchanged.
pub(crate) fn assign_looks(panel: &Panel) -> Vec<SeriesLook> {
    let colors = assign_colors(panel);
    let mut taken: HashSet<LookKey> = HashSet::new();
    panel
        .all_series()
        .zip(colors)
        .map(|((s, _), c)| {
            let asked = SeriesLook {
                color: (c.0, c.1, c.2),
                style: s.style,
                marker: s.marker,
            };
            if !s.style.is_line() {
                return asked;
            }
            let key = |l: &SeriesLook| (l.color, l.style, l.marker);
            let look = if taken.contains(&key(&asked)) {
                let c0 = PALETTE.iter().position(|&p| p == asked.color).unwrap_or(0);
                let s0 = LINE_STYLES
                    .iter()
                    .position(|&x| x == asked.style)
                    .unwrap_or(0);
                let m0 = LINE_MARKERS
                    .iter()
                    .position(|&x| x == asked.marker)
                    .unwrap_or(0);
                let (ns, nm) = (LINE_STYLES.len(), LINE_MARKERS.len());
                (1..DISTINCT_LINES)
                    .map(|a| {
                        // A colour given by the caller outside the palette is kept
                        // through the styles and markers before the palette's are tried.
                        let ci = a / (ns * nm);
                        let color = if ci == 0 {
                            asked.color
                        } else {
                            PALETTE[(c0 + ci) % PALETTE.len()]
                        };
                        SeriesLook {
                            color,
                            style: LINE_STYLES[(s0 + a % ns) % ns],
                            marker: LINE_MARKERS[(m0 + (a / ns) % nm) % nm],
                        }
                    })
                    .find(|l| !taken.contains(&key(l)))
                    .unwrap_or(asked)
            } else {
                asked
            };
            taken.insert(key(&look));
            look
        })
        .collect()
}

/// Robot `i`'s path in the plane view: its palette colour, solid for the first eight, then dashed,
/// dash-dotted and dotted in turn, so that no two robots of 32 look alike.
pub(crate) fn robot_look(i: usize) -> SeriesLook {
    let style = LINE_STYLES[(i / PALETTE.len()) % LINE_STYLES.len()];
    let (c, marker) = (PALETTE[i % PALETTE.len()], None);
    SeriesLook {
        color: c,
        style,
        marker,
    }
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

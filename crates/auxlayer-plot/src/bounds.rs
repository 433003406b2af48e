//! The ranges a figure's panels are drawn with and the box their data spans on them.

use crate::axis::Axis;
use crate::figure::{x_range, y_range};
use crate::model::{Figure, Style};
use crate::style::series_points;

/// The ranges of one panel as drawn: its axes and the box the data spans on them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanelBounds {
    /// The x axis, `(lo, hi)`.
    pub x_axis: (f64, f64),
    /// The left y axis, `(lo, hi)`.
    pub y_axis: (f64, f64),
    /// Whether the left y axis is logarithmic.
    pub log_y: bool,
    /// Smallest and largest x of the shown points of the left-axis series, and of the
    /// vertical reference lines (`None` without any series point).
    pub data_x: Option<(f64, f64)>,
    /// Smallest and largest y of the same points (a stem counts from its base) and of
    /// the horizontal reference lines.
    pub data_y: Option<(f64, f64)>,
}

impl PanelBounds {
    /// The fractions of the x and the y axis that the data's bounding box spans, each in
    /// the axis' own scale (decades on a logarithmic axis); 0 without data.
    pub fn fill(&self) -> (f64, f64) {
        let frac = |axis: Axis, d: Option<(f64, f64)>| {
            d.map_or(0.0, |(lo, hi)| {
                let f = axis.frac(hi) - axis.frac(lo);
                if f.is_finite() {
                    f
                } else {
                    0.0
                }
            })
        };
        let x = Axis::linear(self.x_axis.0, self.x_axis.1);
        let y = if self.log_y {
            Axis::log(self.y_axis.0, self.y_axis.1)
        } else {
            Axis::linear(self.y_axis.0, self.y_axis.1)
        };
        (frac(x, self.data_x), frac(y, self.data_y))
    }
}

/// The axes of every panel as [`render`](crate::figure::render) draws them, with the box of their data.
pub(crate) fn panel_bounds(fig: &Figure) -> Vec<PanelBounds> {
    let xa = x_range(fig);
    fig.panels
        .iter()
        .map(|panel| {
            let ya = y_range(
                panel.series.iter(),
                &panel.ref_lines,
                panel.y_range,
                panel.log_y,
                &xa,
            );
            let (mut x0, mut x1, mut y0, mut y1) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            );
            for s in &panel.series {
                let stems = s.style == Style::Stems && !ya.log;
                for (x, y) in series_points(s) {
                    if x < xa.lo || x > xa.hi || (ya.log && y <= 0.0) {
                        continue;
                    }
                    let y = y.clamp(ya.lo, ya.hi);
                    (x0, x1) = (x0.min(x), x1.max(x));
                    (y0, y1) = (y0.min(y), y1.max(y));
                    if stems {
                        let base = 0.0f64.clamp(ya.lo, ya.hi);
                        (y0, y1) = (y0.min(base), y1.max(base));
                    }
                }
            }
            // Reference lines are content too (a bound drawn far below the data).
            for r in panel.ref_lines.iter().filter(|r| r.value.is_finite()) {
                if r.horizontal && (!ya.log || r.value > 0.0) {
                    let v = r.value.clamp(ya.lo, ya.hi);
                    (y0, y1) = (y0.min(v), y1.max(v));
                } else if !r.horizontal && x0 <= x1 {
                    let v = r.value.clamp(xa.lo, xa.hi);
                    (x0, x1) = (x0.min(v), x1.max(v));
                }
            }
            let some = |lo: f64, hi: f64| (lo <= hi).then_some((lo, hi));
            PanelBounds {
                x_axis: (xa.lo, xa.hi),
                y_axis: (ya.lo, ya.hi),
                log_y: ya.log,
                data_x: some(x0, x1),
                data_y: some(y0, y1),
            }
        })
        .collect()
}

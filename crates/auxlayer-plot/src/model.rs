//! The plain data that describes a figure: series, reference lines, panels.

use crate::error::PlotError;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Style {
    /// Continuous line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Alternating dashes and dots.
    DashDot,
    /// Dots.
    Dotted,
    /// One filled circle per point, no line.
    Markers,
    /// A vertical line from 0 to y at each x with a small marker on top (event plots).
    Stems,
}

impl Style {
    /// Whether the series is drawn as a connected line (and so decimated per pixel column).
    pub fn is_line(self) -> bool {
        matches!(
            self,
            Style::Solid | Style::Dashed | Style::DashDot | Style::Dotted
        )
    }
}

/// A marker shape drawn on the points of a series (hollow, in the series' colour), so
/// that curves drawn on top of each other can still be told apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Marker {
    /// A circle.
    Circle,
    /// A square.
    Square,
    /// A triangle pointing up.
    Triangle,
    /// A diamond.
    Diamond,
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// Inside the plot area, in the spot that hides the least data.
    #[default]
    Inside,
    /// Outside the plot area, to its right (the plot area of every panel of the figure
    /// then shrinks by the widest such legend, so that the panels stay aligned).
    Right,
    /// No legend.
    Hidden,
}

/// One data series: paired x and y values with a drawing style.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; `None` keeps the series out of the legend.
    pub label: Option<String>,
    /// Abscissae, same length as `y`.
    pub x: Vec<f64>,
    /// Ordinates; NaN or infinite points are skipped (a line breaks there).
    pub y: Vec<f64>,
    /// How the series is drawn.
    pub style: Style,
    /// Index into [`PALETTE`](crate::PALETTE) (taken modulo its length); `None` takes the
    /// next colour not used explicitly in the panel.
    pub color: Option<usize>,
    /// Line width in pixels at 1200 px figure width (markers scale with it).
    pub width: u32,
    /// Marker shape drawn on the points: on every point of a short series, and spaced
    /// along a long one (each series of a panel starting at a different offset, so that
    /// coinciding curves show all their markers).
    pub marker: Option<Marker>,
    /// Drawing order within the panel: a series of greater depth is drawn before (under)
    /// one of smaller depth, series of equal depth in the panel's order; the legend keeps
    /// the panel's order. 0 by default.
    pub depth: i32,
}

fn label_of(label: impl Into<String>) -> Option<String> {
    let label = label.into();
    if label.is_empty() {
        None
    } else {
        Some(label)
    }
}

impl Series {
    /// A solid line; an empty `label` keeps it out of the legend.
    pub fn line(label: impl Into<String>, x: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Series {
            label: label_of(label),
            x: x.into(),
            y: y.into(),
            style: Style::Solid,
            color: None,
            width: 2,
            marker: None,
            depth: 0,
        }
    }

    /// A step curve: `y[k]` holds from `x[k]` to `x[k + 1]`, and the last value to
    /// `until` (the horizon; ignored when it is not beyond the last `x`), so that a
    /// cumulative count reads its total up to the end of the run and not only to its
    /// last event. A solid line otherwise, as [`Series::line`].
    pub fn steps(
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        until: f64,
    ) -> Self {
        let (x, y): (Vec<f64>, Vec<f64>) = (x.into(), y.into());
        let n = x.len().min(y.len());
        let mut sx = Vec::with_capacity(2 * n + 1);
        let mut sy = Vec::with_capacity(2 * n + 1);
        for k in 0..n {
            if k > 0 {
                sx.push(x[k]);
                sy.push(y[k - 1]);
            }
            sx.push(x[k]);
            sy.push(y[k]);
        }
        if n > 0 && until > x[n - 1] {
            sx.push(until);
            sy.push(y[n - 1]);
        }
        Series::line(label, sx, sy)
    }

    /// Stems from 0 to y with a marker on top, for event plots.
    pub fn stems(label: impl Into<String>, x: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Series {
            style: Style::Stems,
            width: 1,
            ..Series::line(label, x, y)
        }
    }

    /// One marker per point, no line.
    pub fn markers(
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        Series {
            style: Style::Markers,
            ..Series::line(label, x, y)
        }
    }

    /// Sets the drawing style.
    #[must_use]
    pub fn style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// Sets the palette index of the colour.
    #[must_use]
    pub fn color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }

    /// Sets the line width in pixels (at 1200 px figure width).
    #[must_use]
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// Draws a marker shape on the points (see [`Series::marker`](Series#structfield.marker)).
    #[must_use]
    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }

    /// Sets the drawing depth (see [`Series::depth`](Series#structfield.depth)): a
    /// greater one is drawn under the others without moving in the legend.
    #[must_use]
    pub fn depth(mut self, depth: i32) -> Self {
        self.depth = depth;
        self
    }

    /// Sets or replaces the legend label (an empty one removes it).
    #[must_use]
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label_of(label);
        self
    }

    pub(crate) fn label_text(&self) -> String {
        self.label.clone().unwrap_or_else(|| "unlabelled".into())
    }
}

/// A horizontal (y = value) or vertical (x = value) reference line with a text label,
/// e.g. the leader's state, the attacker's target or a MIET bound.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    /// Position on the left y axis (horizontal) or on the x axis (vertical).
    pub value: f64,
    /// Text written beside the line; may be empty.
    pub label: String,
    /// `true` for y = value, `false` for x = value.
    pub horizontal: bool,
}

impl RefLine {
    /// A horizontal line y = `value`.
    pub fn horizontal(value: f64, label: impl Into<String>) -> Self {
        RefLine {
            value,
            label: label.into(),
            horizontal: true,
        }
    }

    /// A vertical line x = `value`.
    pub fn vertical(value: f64, label: impl Into<String>) -> Self {
        RefLine {
            value,
            label: label.into(),
            horizontal: false,
        }
    }
}

/// One plot area of a figure with its own y axis (and optionally a right-hand one).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Caption above the panel.
    pub title: Option<String>,
    /// Left axis label, with its unit.
    pub y_label: String,
    /// Series on the left axis.
    pub series: Vec<Series>,
    /// Reference lines (horizontal ones on the left axis).
    pub ref_lines: Vec<RefLine>,
    /// Fixed left-axis range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic left axis; points with y <= 0 are then skipped.
    pub log_y: bool,
    /// Optional right-hand axis: its label and its series (linear, fitted to its data).
    pub y2: Option<(String, Vec<Series>)>,
    /// Where the legend goes.
    pub legend: Legend,
}

impl Panel {
    /// An empty panel with the given left-axis label.
    pub fn new(y_label: impl Into<String>) -> Self {
        Panel {
            y_label: y_label.into(),
            ..Panel::default()
        }
    }

    /// Sets the caption.
    #[must_use]
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Adds a series on the left axis.
    #[must_use]
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a reference line.
    #[must_use]
    pub fn ref_line(mut self, line: RefLine) -> Self {
        self.ref_lines.push(line);
        self
    }

    /// Adds a horizontal reference line y = `value`.
    #[must_use]
    pub fn hline(self, value: f64, label: impl Into<String>) -> Self {
        self.ref_line(RefLine::horizontal(value, label))
    }

    /// Adds a vertical reference line x = `value`.
    #[must_use]
    pub fn vline(self, value: f64, label: impl Into<String>) -> Self {
        self.ref_line(RefLine::vertical(value, label))
    }

    /// Fixes the left-axis range.
    #[must_use]
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets where the legend goes.
    #[must_use]
    pub fn legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }

    /// Makes the left axis logarithmic (or linear again).
    #[must_use]
    pub fn log_y(mut self, log: bool) -> Self {
        self.log_y = log;
        self
    }

    /// Sets the right-hand axis label (keeping any series already on it).
    #[must_use]
    pub fn y2_label(mut self, label: impl Into<String>) -> Self {
        let label = label.into();
        match &mut self.y2 {
            Some((l, _)) => *l = label,
            None => self.y2 = Some((label, Vec::new())),
        }
        self
    }

    /// Adds a series on the right-hand axis (whose label is empty until set).
    #[must_use]
    pub fn y2_series(mut self, series: Series) -> Self {
        self.y2
            .get_or_insert_with(|| (String::new(), Vec::new()))
            .1
            .push(series);
        self
    }

    /// All series, left axis first, with `true` for those on the right axis.
    pub(crate) fn all_series(&self) -> impl Iterator<Item = (&Series, bool)> {
        self.series.iter().map(|s| (s, false)).chain(
            self.y2
                .iter()
                .flat_map(|(_, v)| v.iter().map(|s| (s, true))),
        )
    }
}

/// A figure: a title, a shared x axis and one or more panels stacked vertically.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above all panels.
    pub title: String,
    /// Label of the shared x axis, with its unit (drawn under the bottom panel).
    pub x_label: String,
    /// Panels from top to bottom.
    pub panels: Vec<Panel>,
    /// Width in pixels; 0 means 1200.
    pub width: u32,
    /// Height in pixels; 0 picks one from the width and the number of panels
    /// (700 for one panel at 1200 wide, 350 more per extra panel).
    pub height: u32,
    /// Fixed x range shared by all panels; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Whether every panel gets the x axis label (by default only the bottom one).
    pub x_label_each: bool,
}

/// Default figure width in pixels.
pub const DEFAULT_WIDTH: u32 = 1200;

impl Figure {
    /// An empty figure, 1200 px wide, with automatic height.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            panels: Vec::new(),
            width: DEFAULT_WIDTH,
            height: 0,
            x_range: None,
            x_label_each: false,
        }
    }

    /// Writes the x axis label under every panel, not only under the bottom one (for
    /// panels far apart, whose shared axis would otherwise go unnamed on the upper ones).
    #[must_use]
    pub fn x_label_each(mut self, each: bool) -> Self {
        self.x_label_each = each;
        self
    }

    /// Adds a panel below the existing ones.
    #[must_use]
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets the picture size in pixels (0 keeps the automatic choice for that side).
    #[must_use]
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// Fixes the shared x range.
    #[must_use]
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// The size actually used, once 0 has been replaced by the defaults.
    pub fn pixel_size(&self) -> (u32, u32) {
        let w = if self.width == 0 {
            DEFAULT_WIDTH
        } else {
            self.width
        };
        let h = if self.height == 0 {
            let extra = self.panels.len().saturating_sub(1) as u64;
            let w = u64::from(w);
            (w * 7 / 12 + extra * w * 7 / 24).min(u64::from(MAX_SIDE)) as u32
        } else {
            self.height
        };
        (w, h)
    }

    /// Checks the figure before anything is drawn.
    pub(crate) fn validate(&self) -> Result<(), PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::NoPanels {
                figure: self.title.clone(),
            });
        }
        let (w, h) = self.pixel_size();
        check_size(w, h, 200, 150)?;
        if let Some((lo, hi)) = self.x_range {
            check_range("x", lo, hi, false)?;
        }
        for (p, panel) in self.panels.iter().enumerate() {
            if let Some((lo, hi)) = panel.y_range {
                check_range(&format!("y of panel {p}"), lo, hi, panel.log_y)?;
            }
            for (i, (s, _)) in panel.all_series().enumerate() {
                check_series(s, p, i)?;
            }
        }
        Ok(())
    }
}

/// Largest side accepted for any picture, in pixels.
pub const MAX_SIDE: u32 = 16_000;

pub(crate) fn check_size(w: u32, h: u32, min_w: u32, min_h: u32) -> Result<(), PlotError> {
    let reason = if w < min_w || h < min_h {
        Some("too small to lay out axes and text")
    } else if w > MAX_SIDE || h > MAX_SIDE {
        Some("larger than 16000 pixels")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(PlotError::InvalidSize {
            width: w,
            height: h,
            reason,
        }),
        None => Ok(()),
    }
}

fn check_range(axis: &str, lo: f64, hi: f64, log: bool) -> Result<(), PlotError> {
    let reason = if !lo.is_finite() || !hi.is_finite() {
        Some("ends must be finite")
    } else if lo > hi {
        Some("lower end is above the upper end")
    } else if log && lo <= 0.0 {
        Some("a logarithmic axis needs a positive lower end")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(PlotError::InvalidRange {
            axis: axis.into(),
            lo,
            hi,
            reason,
        }),
        None => Ok(()),
    }
}

fn check_series(s: &Series, panel: usize, series: usize) -> Result<(), PlotError> {
    if s.x.len() != s.y.len() {
        return Err(PlotError::LengthMismatch {
            panel,
            series,
            label: s.label_text(),
            x_len: s.x.len(),
            y_len: s.y.len(),
        });
    }
    if s.x.is_empty() {
        return Err(PlotError::EmptySeries {
            panel,
            series,
            label: s.label_text(),
        });
    }
    if !s
        .x
        .iter()
        .zip(&s.y)
        .any(|(x, y)| x.is_finite() && y.is_finite())
    {
        return Err(PlotError::NoFiniteData {
            panel,
            series,
            label: s.label_text(),
            len: s.x.len(),
        });
    }
    Ok(())
}

//! Rendering of a [`Figure`]: stacked panels sharing an x axis.

use crate::axis::{fit_range, Axis};
use crate::geom::{self, Mapper, Pt, Rect};
use crate::layout::{PanelLayout, PixelBox};
use crate::model::{Figure, Legend, Marker, Panel, RefLine, Series, Style};
use crate::paint::{de, font, palette, Anchor, DrawResult, Painter, PALETTE};
use plotters::coord::Shift;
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

/// Legend entry: text, colour, style, line width in pixels and marker.
struct Entry {
    text: String,
    color: RGBColor,
    style: Style,
    width: u32,
    marker: Option<Marker>,
}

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

/// The axes of every panel as [`render`] draws them, with the box of their data.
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

/// Colour of the reference lines.
const REF_COLOR: RGBColor = RGBColor(80, 80, 80);

/// Line style of a panel's `k`-th reference line: they differ when several are drawn.
fn ref_style(k: usize) -> Style {
    [Style::Dashed, Style::Dotted, Style::DashDot][k % 3]
}

/// Whether a panel names its reference lines in its legend beside the plot (rather than
/// beside the lines, where they would hide data).
fn refs_in_legend(panel: &Panel) -> bool {
    panel.legend == Legend::Right
}

/// The legend entries of a panel, in drawing order, with their colours; with the legend
/// beside the plot, the labelled reference lines follow the series.
fn legend_entries(panel: &Panel, m: &Metrics) -> Vec<Entry> {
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
        .zip(assign_colors(panel))
        .filter_map(|((s, on_right), color)| {
            s.label.as_ref().map(|l| Entry {
                text: if on_right {
                    format!("{l} (right axis)")
                } else {
                    l.clone()
                },
                color,
                style: s.style,
                width: m.px(f64::from(s.width.max(1))),
                marker: s.marker,
            })
        })
        .chain(refs)
        .collect()
}

/// Size of a legend box: width, height.
fn legend_size<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[Entry],
    m: &Metrics,
) -> DrawResult<(f64, f64)> {
    let size = m.legend;
    let pad = 10.0 * m.s;
    let sample = 38.0 * m.s;
    let row = size * 1.45;
    let mut text_w: f64 = 0.0;
    for e in entries {
        text_w = text_w.max(painter.text_size(&e.text, size)?.0);
    }
    Ok((
        pad * 3.0 + sample + text_w,
        pad * 2.0 + row * entries.len() as f64 - (row - size),
    ))
}

/// Colours for the series of a panel (left then right axis): explicit indices are kept,
/// the others take the next palette entry not used explicitly.
fn assign_colors(panel: &Panel) -> Vec<RGBColor> {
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

fn series_points(s: &Series) -> impl Iterator<Item = (f64, f64)> + '_ {
    s.x.iter()
        .zip(&s.y)
        .map(|(&x, &y)| (x, y))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

fn x_range(fig: &Figure) -> Axis {
    if let Some((lo, hi)) = fig.x_range {
        let (lo, hi) = fit_range(lo, hi, false, false);
        return Axis::linear(lo, hi);
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut only_points = true;
    for p in &fig.panels {
        for (s, _) in p.all_series() {
            only_points &= !s.style.is_line();
            for (x, _) in series_points(s) {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        for r in p
            .ref_lines
            .iter()
            .filter(|r| !r.horizontal && r.value.is_finite())
        {
            lo = lo.min(r.value);
            hi = hi.max(r.value);
        }
    }
    let (lo, hi) = fit_range(lo, hi, false, only_points);
    Axis::linear(lo, hi)
}

fn y_range<'a>(
    series: impl Iterator<Item = &'a Series>,
    refs: &[RefLine],
    fixed: Option<(f64, f64)>,
    log: bool,
    x: &Axis,
) -> Axis {
    let make = |(lo, hi): (f64, f64)| {
        if log {
            Axis::log(lo, hi)
        } else {
            Axis::linear(lo, hi)
        }
    };
    if let Some((lo, hi)) = fixed {
        return make(fit_range(lo, hi, log, false));
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut any_stems = false;
    for s in series {
        any_stems |= s.style == Style::Stems;
        for (px, py) in series_points(s) {
            if px < x.lo || px > x.hi || (log && py <= 0.0) {
                continue;
            }
            lo = lo.min(py);
            hi = hi.max(py);
        }
    }
    for r in refs.iter().filter(|r| r.horizontal && r.value.is_finite()) {
        if !log || r.value > 0.0 {
            lo = lo.min(r.value);
            hi = hi.max(r.value);
        }
    }
    if any_stems && !log && lo.is_finite() {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    make(fit_range(lo, hi, log, true))
}

/// Axes of one panel, fixed before anything is drawn so that panels can be aligned.
struct PanelAxes {
    y: Axis,
    y2: Option<Axis>,
    n_y: usize,
}

/// Draws the whole figure on `root`; returns what each panel drew where.
pub(crate) fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> DrawResult<Vec<PanelLayout>> {
    let (w, _) = fig.pixel_size();
    let m = Metrics::for_width(w);
    let painter = Painter::new(root);
    root.fill(&WHITE).map_err(de)?;

    let top = if fig.title.is_empty() {
        m.s * 8.0
    } else {
        let (_, th) = painter.text_size(&fig.title, m.title)?;
        painter.text(
            &fig.title,
            (f64::from(w) / 2.0, 10.0 * m.s),
            m.title,
            Anchor::TopCenter,
        )?;
        th + 22.0 * m.s
    };
    let body = root.margin(top.round() as i32, (6.0 * m.s) as i32, 0, 0);
    let areas = body.split_evenly((fig.panels.len(), 1));
    let xa = x_range(fig);

    // Same label-area widths on every panel, so that the plot areas line up.
    let mut axes = Vec::with_capacity(fig.panels.len());
    let (mut left_w, mut right_w): (f64, f64) = (0.0, 0.0);
    for (panel, area) in fig.panels.iter().zip(&areas) {
        let y = y_range(
            panel.series.iter(),
            &panel.ref_lines,
            panel.y_range,
            panel.log_y,
            &xa,
        );
        let y2 = panel
            .y2
            .as_ref()
            .map(|(_, s)| y_range(s.iter(), &[], None, false, &xa));
        let n_y = ((f64::from(area.dim_in_pixel().1) / (55.0 * m.s)) as usize).clamp(2, 10);
        for t in y.tick_labels(n_y) {
            left_w = left_w.max(painter.text_size(&t, m.tick)?.0);
        }
        if let Some(a2) = &y2 {
            for t in a2.tick_labels(n_y) {
                right_w = right_w.max(painter.text_size(&t, m.tick)?.0);
            }
        }
        axes.push(PanelAxes { y, y2, n_y });
    }
    let any_y2 = axes.iter().any(|a| a.y2.is_some());
    let mut legend_w: f64 = 0.0;
    for panel in fig.panels.iter().filter(|p| p.legend == Legend::Right) {
        let entries = legend_entries(panel, &m);
        if !entries.is_empty() {
            legend_w = legend_w.max(legend_size(&painter, &entries, &m)?.0 + 16.0 * m.s);
        }
    }
    let layout = Layout {
        left: left_w + m.label * 1.3 + 18.0 * m.s,
        right: if any_y2 {
            right_w + m.label * 1.3 + 18.0 * m.s
        } else {
            0.0
        },
        legend: legend_w,
    };
    let last = fig.panels.len() - 1;
    let mut drawn = Vec::with_capacity(fig.panels.len());
    for (i, ((panel, area), ax)) in fig.panels.iter().zip(&areas).zip(&axes).enumerate() {
        drawn.push(draw_panel(
            &painter,
            area,
            panel,
            fig,
            &xa,
            ax,
            &layout,
            (i == 0, i == last),
            &m,
        )?);
    }
    root.present().map_err(de)?;
    Ok(drawn)
}

/// Label-area widths shared by the panels, and the room kept right of them for legends.
struct Layout {
    left: f64,
    right: f64,
    legend: f64,
}

#[allow(clippy::too_many_arguments)]
fn draw_panel<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    fig: &Figure,
    xa: &Axis,
    axes: &PanelAxes,
    layout: &Layout,
    (first, bottom): (bool, bool),
    m: &Metrics,
) -> DrawResult<PanelLayout> {
    let mut out = PanelLayout::default();
    let (aw, _) = area.dim_in_pixel();
    let (ya, y2a, n_y) = (axes.y, axes.y2, axes.n_y);
    let y2 = panel.y2.as_ref();
    let n_x = ((f64::from(aw) / (130.0 * m.s)) as usize).clamp(3, 12);
    let x_desc = bottom || fig.x_label_each;
    let bottom_area = m.tick * 1.6 + if x_desc { m.label * 1.6 } else { 0.0 };

    // The caption is drawn over the plot area (not over the whole panel, whose right
    // part may hold the legend), so room is kept for it above.
    let caption = match &panel.title {
        Some(t) => Some((t, painter.text_size(t, m.label)?)),
        None => None,
    };
    // Below another panel, the caption keeps well clear of that panel's tick labels, so
    // that it reads as this panel's title and not as the x axis label of the one above.
    let above = if first { 8.0 * m.s } else { 30.0 * m.s };
    let top = 10.0 * m.s + caption.map_or(0.0, |(_, (_, th))| above + th);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(top.round() as u32)
        .margin_left(m.px(8.0))
        .margin_right(
            (if layout.right > 0.0 {
                8.0 * m.s
            } else {
                30.0 * m.s
            } + layout.legend)
                .round() as u32,
        )
        .x_label_area_size(bottom_area.round() as u32)
        .y_label_area_size(layout.left.round() as u32);
    if layout.right > 0.0 {
        builder.right_y_label_area_size(layout.right.round() as u32);
    }
    let chart = builder.build_cartesian_2d(*xa, ya).map_err(de)?;
    let mut chart = chart.set_secondary_coord(*xa, y2a.unwrap_or(Axis::linear(0.0, 1.0)));

    let fx = |v: &f64| xa.format(*v, n_x);
    let fy = |v: &f64| ya.format(*v, n_y);
    let grid = RGBColor(0, 0, 0);
    {
        let mut mesh = chart.configure_mesh();
        mesh.x_labels(n_x)
            .y_labels(n_y)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(font(m.tick))
            .axis_desc_style(font(m.label))
            .y_desc(panel.y_label.as_str())
            .bold_line_style(grid.mix(0.16).stroke_width(1))
            .light_line_style(grid.mix(0.05).stroke_width(1))
            .axis_style(BLACK.stroke_width(m.px(1.0)))
            .set_all_tick_mark_size(m.px(6.0))
            .max_light_lines(10);
        if x_desc {
            mesh.x_desc(fig.x_label.as_str());
        }
        mesh.draw().map_err(de)?;
    }
    if let (Some((label, _)), Some(a2)) = (y2, y2a) {
        let f2 = move |v: &f64| a2.format(*v, n_y);
        chart
            .configure_secondary_axes()
            .y_labels(n_y)
            .y_label_formatter(&f2)
            .label_style(font(m.tick))
            .axis_desc_style(font(m.label))
            .y_desc(label.as_str())
            .axis_style(BLACK.stroke_width(m.px(1.0)))
            .set_all_tick_mark_size(m.px(6.0))
            .draw()
            .map_err(de)?;
    }

    let corner = |c: (i32, i32)| (f64::from(c.0), f64::from(c.1));
    let lo = corner(chart.backend_coord(&(xa.lo, ya.lo)));
    let hi = corner(chart.backend_coord(&(xa.hi, ya.hi)));
    let left = Mapper {
        x: *xa,
        y: ya,
        px: (lo.0, hi.0),
        py: (lo.1, hi.1),
    };
    let right = y2a.map(|a2| {
        let lo2 = corner(chart.borrow_secondary().backend_coord(&(xa.lo, a2.lo)));
        let hi2 = corner(chart.borrow_secondary().backend_coord(&(xa.hi, a2.hi)));
        Mapper {
            x: *xa,
            y: a2,
            px: (lo2.0, hi2.0),
            py: (lo2.1, hi2.1),
        }
    });
    let rect = left.rect();
    out.plot = Some(PixelBox::from(rect));
    if let Some((t, (tw, th))) = caption {
        let (xr, yr) = area.get_pixel_range();
        let (al, ar) = (f64::from(xr.start), f64::from(xr.end));
        let half = tw / 2.0 + 4.0 * m.s;
        let cx = (rect.left + rect.right) / 2.0;
        let cx = if ar - al > 2.0 * half {
            cx.clamp(al + half, ar - half)
        } else {
            (al + ar) / 2.0
        };
        let at = (cx, f64::from(yr.start) + above);
        painter.text(t, at, m.label, Anchor::TopCenter)?;
        out.title = Some(PixelBox::from(Anchor::TopCenter.boxed(at, tw, th)));
    }

    // Reference lines under the data (over it when stems would hide them: a bound under
    // dense event stems), their labels over it.
    let ref_color = REF_COLOR.mix(1.0);
    let ref_w = m.px(2.0);
    let segs: Vec<(&RefLine, Pt, Pt)> = panel
        .ref_lines
        .iter()
        .filter_map(|r| {
            let seg = if r.horizontal {
                left.map_y(r.value)
                    .map(|y| ((rect.left, y), (rect.right, y)))
            } else {
                left.map_x(r.value)
                    .map(|x| ((x, rect.top), (x, rect.bottom)))
            };
            seg.map(|(a, b)| (r, a, b))
        })
        .collect();
    let refs_over = panel.series.iter().any(|s| s.style == Style::Stems);
    let mut shown: Vec<usize> = Vec::new();
    let mut ref_drawn: Vec<Vec<Pt>> = Vec::new();
    let mut draw_refs = |shown: &mut Vec<usize>| -> DrawResult {
        for (k, &(r, a, b)) in segs.iter().enumerate() {
            let style = ref_style(
                panel
                    .ref_lines
                    .iter()
                    .position(|x| std::ptr::eq(x, r))
                    .unwrap_or(k),
            );
            let pat = pattern(style, ref_w, m.s);
            let drawn = painter.polyline(&[a, b], ref_color, ref_w, pat.as_deref(), &rect)?;
            if drawn.is_empty() {
                continue;
            }
            ref_drawn.extend(drawn);
            shown.push(k);
        }
        Ok(())
    };
    if !refs_over {
        draw_refs(&mut shown)?;
    }

    let colors = assign_colors(panel);
    let mut occupied: Vec<Vec<Pt>> = Vec::new();
    for (k, ((s, on_right), color)) in panel.all_series().zip(colors).enumerate() {
        let mapper = if on_right {
            right.as_ref().unwrap_or(&left)
        } else {
            &left
        };
        let width = m.px(f64::from(s.width.max(1)));
        let start = occupied.len();
        draw_series(painter, s, mapper, &rect, color, width, m, &mut occupied)?;
        if s.style == Style::Stems {
            out.stems.extend(
                occupied[start..]
                    .iter()
                    .filter(|p| p.len() == 2)
                    .map(|p| [p[0], p[1]]),
            );
        }
        if let Some(marker) = s.marker {
            draw_markers(
                painter,
                s,
                mapper,
                &rect,
                color,
                marker,
                k,
                m,
                &mut occupied,
            )?;
        }
    }
    if refs_over {
        draw_refs(&mut shown)?;
    }
    out.data = occupied.clone();
    let ref_labels: Vec<(&RefLine, Pt, Pt)> = shown.iter().map(|&k| segs[k]).collect();
    let entries = legend_entries(panel, m);

    for (r, a, b) in ref_labels {
        if r.label.is_empty() || refs_in_legend(panel) {
            continue;
        }
        let size = m.legend * 0.9;
        let gap = 6.0 * m.s;
        let (tw, th) = painter.text_size(&r.label, size)?;
        // Beside the line near an end, wherever it hides the least data.
        let spots = if r.horizontal {
            let y = a.1;
            [
                ((rect.left + 2.0 * gap, y - gap), Anchor::BottomLeft),
                ((rect.right - 2.0 * gap, y - gap), Anchor::BottomRight),
                ((rect.left + 2.0 * gap, y + gap), Anchor::TopLeft),
                ((rect.right - 2.0 * gap, y + gap), Anchor::TopRight),
            ]
        } else {
            let (x, top, bot) = (a.0, a.1.min(b.1), a.1.max(b.1));
            [
                ((x + gap, top + gap), Anchor::TopLeft),
                ((x - gap, top + gap), Anchor::TopRight),
                ((x + gap, bot - gap), Anchor::BottomLeft),
                ((x - gap, bot - gap), Anchor::BottomRight),
            ]
        };
        let mut best: Option<(f64, Pt, Anchor)> = None;
        for (at, anchor) in spots {
            let bx = anchor.boxed(at, tw, th);
            if !(bx.left >= rect.left
                && bx.right <= rect.right
                && bx.top >= rect.top
                && bx.bottom <= rect.bottom)
            {
                continue;
            }
            let c: f64 = occupied.iter().map(|p| geom::covered_length(p, &bx)).sum();
            match best {
                Some((bc, _, _)) if c >= bc * 0.8 - 1.0 => {}
                _ => best = Some((c, at, anchor)),
            }
        }
        let (at, anchor) = best.map_or(spots[0], |(_, at, an)| (at, an));
        let bx = painter.boxed_text(&r.label, at, size, anchor)?;
        occupied.extend(geom::rect_marks(&bx));
        out.ref_labels.push(PixelBox::from(bx));
    }

    if !entries.is_empty() {
        match panel.legend {
            Legend::Inside => {
                let at = draw_legend(painter, &entries, &rect, &occupied, &ref_drawn, m)?;
                out.legend = Some(PixelBox::from(at));
            }
            Legend::Right => {
                let (bw, bh) = legend_size(painter, &entries, m)?;
                let (xr, _) = area.get_pixel_range();
                let left = f64::from(xr.end) - layout.legend + 8.0 * m.s;
                let at = Rect {
                    left,
                    top: rect.top,
                    right: left + bw,
                    bottom: rect.top + bh,
                };
                draw_legend_at(painter, &entries, &at, m)?;
                out.legend = Some(PixelBox::from(at));
            }
            Legend::Hidden => {}
        }
    }
    Ok(out)
}

/// Points of a series at which its markers go: every shown point of a short series,
/// otherwise points at least `gap` pixels apart along x, starting `phase` (a fraction of
/// `gap`) in, so that the markers of coinciding curves do not hide each other.
fn marker_points(mapper: &Mapper, s: &Series, rect: &Rect, gap: f64, phase: f64) -> Vec<Pt> {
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
fn marker_shape(marker: Marker, c: Pt, r: f64) -> Option<Vec<Pt>> {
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
fn draw_marker<DB: DrawingBackend>(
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
fn draw_markers<DB: DrawingBackend>(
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
fn draw_series<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    s: &Series,
    mapper: &Mapper,
    rect: &Rect,
    color: RGBColor,
    width: u32,
    m: &Metrics,
    occupied: &mut Vec<Vec<Pt>>,
) -> DrawResult {
    let rgba = color.mix(1.0);
    match s.style {
        Style::Solid | Style::Dashed | Style::DashDot | Style::Dotted => {
            let pat = pattern(s.style, width, m.s);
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

fn distinct_pixels(mapper: &Mapper, s: &Series, rect: &Rect) -> Vec<Pt> {
    let pts = series_points(s)
        .filter_map(|(x, y)| mapper.map(x, y))
        .filter(|p| rect.contains(*p))
        .collect();
    dedupe_cap(pts)
}

/// Keeps one point per pixel, in order, and at most [`MAX_MARKERS`] (evenly strided).
fn dedupe_cap(pts: Vec<Pt>) -> Vec<Pt> {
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

fn draw_legend<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[Entry],
    rect: &Rect,
    occupied: &[Vec<Pt>],
    refs: &[Vec<Pt>],
    m: &Metrics,
) -> DrawResult<Rect> {
    let (bw, bh) = legend_size(painter, entries, m)?;
    let boxr = geom::place_box(rect, bw, bh, 10.0 * m.s, |b| {
        // Hiding a reference line matters less than hiding data.
        occupied
            .iter()
            .map(|p| geom::covered_length(p, b))
            .sum::<f64>()
            + 0.3 * refs.iter().map(|p| geom::covered_length(p, b)).sum::<f64>()
    });
    draw_legend_at(painter, entries, &boxr, m)?;
    Ok(boxr)
}

/// Draws the legend box `boxr` with its entries.
fn draw_legend_at<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[Entry],
    boxr: &Rect,
    m: &Metrics,
) -> DrawResult {
    let size = m.legend;
    let pad = 10.0 * m.s;
    let sample = 38.0 * m.s;
    let row = size * 1.45;
    let (x, y) = (boxr.left, boxr.top);
    painter.rect(boxr, WHITE.mix(0.85), Some(RGBColor(0, 0, 0).mix(0.35)))?;
    for (k, e) in entries.iter().enumerate() {
        let cy = y + pad + row * k as f64 + size / 2.0;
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

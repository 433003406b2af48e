//! Rendering of a [`Figure`]: stacked panels sharing an x axis.

use crate::axis::{fit_range, Axis};
use crate::geom::{self, Mapper, Pt, Rect};
use crate::layout::{PanelLayout, PixelBox};
use crate::legend::{
    draw_legend, draw_legend_at, legend_entries, legend_size, ref_style, refs_in_legend,
    rows_within, REF_COLOR,
};
use crate::model::{Figure, Legend, Panel, RefLine, Series, Style};
use crate::paint::{de, font, Anchor, DrawResult, Painter, LINE_SPACING};
use crate::series::{draw_markers, draw_series};
use crate::style::{assign_looks, pattern, series_points, Metrics};
use plotters::coord::Shift;
use plotters::prelude::*;

pub(crate) fn x_range(fig: &Figure) -> Axis {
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

pub(crate) fn y_range<'a>(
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
        let title = painter.title(&fig.title, f64::from(w), m.title, m.s)?;
        title.bottom - title.top + 22.0 * m.s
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
    for (panel, area) in fig.panels.iter().zip(&areas) {
        if panel.legend != Legend::Right {
            continue;
        }
        let entries = legend_entries(panel, &m);
        if !entries.is_empty() {
            let rows = right_rows(entries.len(), area, &m);
            legend_w = legend_w.max(legend_size(&painter, &entries, &m, rows)?.0 + 16.0 * m.s);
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

/// Entries a column of a legend beside the plot of a panel drawn in `area`: at most
/// the height the plot takes at the least (seven tenths of its area; the rest holds the
/// caption and the x axis' labels).
fn right_rows<DB: DrawingBackend>(n: usize, area: &DrawingArea<DB, Shift>, m: &Metrics) -> usize {
    rows_within(n, 0.7 * f64::from(area.dim_in_pixel().1), m)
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

    let margin_right = if layout.right > 0.0 {
        8.0 * m.s
    } else {
        30.0 * m.s
    } + layout.legend;
    // The caption is drawn over the plot area (not over the whole panel, whose right
    // part may hold the legend), so room is kept for it above; one too wide for the plot
    // is broken into lines that fit it.
    let plot_w = f64::from(aw) - m.px(8.0) as f64 - layout.left - layout.right - margin_right;
    let caption = match &panel.title {
        Some(t) => Some(painter.lines(t, plot_w, m.label)?),
        None => None,
    };
    // Below another panel, the caption keeps well clear of that panel's tick labels, so
    // that it reads as this panel's title and not as the x axis label of the one above.
    let above = if first { 8.0 * m.s } else { 30.0 * m.s };
    let top = 10.0 * m.s + caption.as_ref().map_or(0.0, |c| above + c.h);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(top.round() as u32)
        .margin_left(m.px(8.0))
        .margin_right(margin_right.round() as u32)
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
    if let Some(c) = caption {
        let (xr, yr) = area.get_pixel_range();
        let (al, ar) = (f64::from(xr.start), f64::from(xr.end));
        let half = c.w / 2.0 + 4.0 * m.s;
        let cx = (rect.left + rect.right) / 2.0;
        let cx = if ar - al > 2.0 * half {
            cx.clamp(al + half, ar - half)
        } else {
            (al + ar) / 2.0
        };
        let mut y = f64::from(yr.start) + above;
        let mut bx: Option<Rect> = None;
        for (line, (lw, lh)) in &c.lines {
            let at = (cx, y);
            painter.text(line, at, m.label, Anchor::TopCenter)?;
            let b = Anchor::TopCenter.boxed(at, *lw, *lh);
            bx = Some(bx.map_or(b, |u| u.union(&b)));
            y += lh * LINE_SPACING;
        }
        out.title = bx.map(PixelBox::from);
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
    let mut ref_styles: Vec<Style> = Vec::new();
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
            ref_styles.push(style);
            shown.push(k);
        }
        Ok(())
    };
    if !refs_over {
        draw_refs(&mut shown)?;
    }

    let looks = assign_looks(panel);
    out.looks = looks.clone();
    let mut occupied: Vec<Vec<Pt>> = Vec::new();
    // Deeper series first (under the others); the legend keeps the panel's order.
    let mut drawn: Vec<_> = panel.all_series().zip(looks).enumerate().collect();
    drawn.sort_by_key(|(_, ((s, _), _))| std::cmp::Reverse(s.depth));
    for (k, ((s, on_right), look)) in drawn {
        let color = RGBColor(look.color.0, look.color.1, look.color.2);
        let mapper = if on_right {
            right.as_ref().unwrap_or(&left)
        } else {
            &left
        };
        let width = m.px(f64::from(s.width.max(1)));
        let start = occupied.len();
        draw_series(
            painter,
            s,
            look.style,
            mapper,
            &rect,
            color,
            width,
            m,
            &mut occupied,
        )?;
        if s.style == Style::Stems {
            out.stems.extend(
                occupied[start..]
                    .iter()
                    .filter(|p| p.len() == 2)
                    .map(|p| [p[0], p[1]]),
            );
        }
        if let Some(marker) = look.marker {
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
    out.ref_styles = ref_styles;
    let ref_labels: Vec<(&RefLine, Pt, Pt)> = shown.iter().map(|&k| segs[k]).collect();
    // A line with an empty label is named nowhere: neither beside it nor in the legend.
    out.unnamed_refs = ref_labels
        .iter()
        .filter(|(r, _, _)| r.label.is_empty())
        .count();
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
                let rows = right_rows(entries.len(), area, m);
                let (bw, bh) = legend_size(painter, &entries, m, rows)?;
                let (xr, _) = area.get_pixel_range();
                let left = f64::from(xr.end) - layout.legend + 8.0 * m.s;
                let at = Rect {
                    left,
                    top: rect.top,
                    right: left + bw,
                    bottom: rect.top + bh,
                };
                draw_legend_at(painter, &entries, &at, m, rows)?;
                out.legend = Some(PixelBox::from(at));
            }
            Legend::Hidden => {}
        }
    }
    Ok(out)
}

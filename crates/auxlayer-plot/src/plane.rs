//! Plane views of robots moving on concentric circles: still pictures and animations.

use crate::arrow::{arrow_box, draw_arrow};
use crate::axis::{fit_range, Axis};
use crate::geom::{self, Mapper, Pt, Rect};
use crate::layout::{PanelLayout, PixelBox};
use crate::paint::{de, font, palette, tint, Anchor, DrawResult, Painter};
use crate::plane_labels::{arrow_len, label_size, label_spots, place_labels, LabelItem};
use crate::style::{pattern, robot_look, Metrics};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Position and heading of a robot in the plane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Heading in radians, counter-clockwise from the +x axis.
    pub heading: f64,
}

impl Pose {
    /// A pose from its parts.
    pub fn new(x: f64, y: f64, heading: f64) -> Self {
        Pose { x, y, heading }
    }

    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

/// A still plane view: circles, the robots' paths and their start and end poses.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlaneScene {
    /// Title above the picture.
    pub title: String,
    /// Radii of the concentric circles centred on the origin.
    pub circles: Vec<f64>,
    /// One path per robot (robot i is drawn in palette colour i, or that of
    /// `numbers[i]`).
    pub paths: Vec<Vec<(f64, f64)>>,
    /// Start pose per robot, drawn as a hollow arrow.
    pub starts: Vec<Pose>,
    /// End pose per robot, drawn as a filled arrow.
    pub ends: Vec<Pose>,
    /// Name per robot, for the legend and beside the end pose.
    pub labels: Vec<String>,
    /// Angle in radians of a ray drawn from the centre (the leader's state).
    pub leader_angle: Option<f64>,
    /// Angle in radians of a second ray, dotted (the attacker's target).
    pub target_angle: Option<f64>,
    /// Unit of both axes, e.g. `"m"` (the axes read `x [m]`, `y [m]`); empty for none.
    pub unit: String,
    /// Side of the square picture in pixels; 0 means 900.
    pub size: u32,
    /// Each robot's own number, 0-based, which sets its colour and dash, so that a
    /// robot keeps its look when others are left out; empty: 0, 1, 2, ... in order.
    pub numbers: Vec<usize>,
}

impl PlaneScene {
    /// The look (palette colour and dash) of the scene's robot `i`.
    pub(crate) fn look(&self, i: usize) -> usize {
        self.numbers.get(i).copied().unwrap_or(i)
    }
}

/// One moment of an animation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Time in seconds, written on the frame.
    pub t: f64,
    /// Pose per robot.
    pub poses: Vec<Pose>,
}

/// Default side of a plane view in pixels.
pub const DEFAULT_PLANE_SIZE: u32 = 900;

fn side(size: u32) -> u32 {
    if size == 0 {
        DEFAULT_PLANE_SIZE
    } else {
        size
    }
}

/// Largest distance from the origin of everything to be shown.
fn extent<'a>(
    circles: &[f64],
    points: impl Iterator<Item = &'a (f64, f64)>,
    poses: &[&Pose],
) -> f64 {
    let mut r: f64 = 0.0;
    for c in circles.iter().filter(|c| c.is_finite()) {
        r = r.max(c.abs());
    }
    for p in points.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        r = r.max(p.0.hypot(p.1));
    }
    for p in poses.iter().filter(|p| p.is_finite()) {
        r = r.max(p.x.hypot(p.y));
    }
    if r > 0.0 && r.is_finite() {
        r
    } else {
        1.0
    }
}

/// The common frame of a plane picture: title, axes with equal scaling, circles and the
/// leader ray. Returns the mapping from plane to pixels and the plot rectangle.
/// What every plane picture shows besides the robots: circles, rays and the axis unit.
struct Backdrop<'a> {
    circles: &'a [f64],
    leader_angle: Option<f64>,
    target_angle: Option<f64>,
    unit: &'a str,
}

impl<'a> Backdrop<'a> {
    fn of(scene: &'a PlaneScene) -> Self {
        Backdrop {
            circles: &scene.circles,
            leader_angle: scene.leader_angle,
            target_angle: scene.target_angle,
            unit: &scene.unit,
        }
    }
}

/// The frame of a plane picture as drawn: the mapping from plane to pixels, the plot
/// rectangle and the rays (as pixel polylines, so that labels can keep off them).
struct Drawn {
    mapper: Mapper,
    rect: Rect,
    rays: Vec<Vec<Pt>>,
    /// Each circle of the scene as drawn (empty for one not drawn), in the scene's order.
    circles: Vec<Vec<Pt>>,
    /// The title's box.
    title: Option<Rect>,
}

fn axis_name(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

fn target_pattern(m: &Metrics) -> [f64; 2] {
    [3.0 * m.s, 4.0 * m.s]
}

fn target_color() -> RGBColor {
    RGBColor(170, 20, 40)
}

#[allow(clippy::too_many_arguments)]
fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    painter: &Painter<'_, DB>,
    title: &str,
    title_left: bool,
    back: &Backdrop<'_>,
    reach: f64,
    legend_w: f64,
    m: &Metrics,
) -> DrawResult<Drawn> {
    let circles = back.circles;
    root.fill(&WHITE).map_err(de)?;
    let (w, _) = root.dim_in_pixel();
    let (top, title_box) = if title.is_empty() {
        (8.0 * m.s, None)
    } else {
        let at = (16.0 * m.s, 10.0 * m.s);
        let b = if title_left {
            painter.text(title, at, m.title, Anchor::TopLeft)?;
            let (tw, th) = painter.text_size(title, m.title)?;
            Anchor::TopLeft.boxed(at, tw, th)
        } else {
            painter.title(title, f64::from(w), m.title, m.s)?
        };
        (b.bottom + 12.0 * m.s, Some(b))
    };
    let body = root.margin(top.round() as i32, 0, 0, 0);

    let half = reach * 1.12;
    let probe = Axis::linear(-half, half);
    let n = 7;
    let mut tick_w: f64 = 0.0;
    for t in probe.tick_labels(n) {
        tick_w = tick_w.max(painter.text_size(&t, m.tick)?.0);
    }
    let left_area = (tick_w + m.label * 1.3 + 18.0 * m.s).round() as u32;
    let bottom_area = (m.tick * 1.6 + m.label * 1.6).round() as u32;
    let configure = |b: &mut ChartBuilder<'_, '_, DB>| {
        b.margin_top(m.px(8.0))
            .margin_right((24.0 * m.s + legend_w).round() as u32)
            .margin_left(m.px(8.0))
            .margin_bottom(m.px(8.0))
            .x_label_area_size(bottom_area)
            .y_label_area_size(left_area);
    };
    // Measure the plotting area, then choose ranges with equal units per pixel.
    let (pw, ph) = {
        let mut b = ChartBuilder::on(&body);
        configure(&mut b);
        let c = b
            .build_cartesian_2d(Axis::linear(0.0, 1.0), Axis::linear(0.0, 1.0))
            .map_err(de)?;
        let d = c.plotting_area().dim_in_pixel();
        (f64::from(d.0.max(1)), f64::from(d.1.max(1)))
    };
    let (hx, hy) = if pw >= ph {
        (half * pw / ph, half)
    } else {
        (half, half * ph / pw)
    };
    let (xlo, xhi) = fit_range(-hx, hx, false, false);
    let (ylo, yhi) = fit_range(-hy, hy, false, false);
    let (xa, ya) = (Axis::linear(xlo, xhi), Axis::linear(ylo, yhi));
    let mut b = ChartBuilder::on(&body);
    configure(&mut b);
    let mut chart = b.build_cartesian_2d(xa, ya).map_err(de)?;
    let nx = ((pw / (110.0 * m.s)) as usize).clamp(3, 10);
    let ny = ((ph / (90.0 * m.s)) as usize).clamp(3, 10);
    let fx = |v: &f64| xa.format(*v, nx);
    let fy = |v: &f64| ya.format(*v, ny);
    chart
        .configure_mesh()
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(font(m.tick))
        .axis_desc_style(font(m.label))
        .x_desc(axis_name("x", back.unit))
        .y_desc(axis_name("y", back.unit))
        .bold_line_style(BLACK.mix(0.1).stroke_width(1))
        .light_line_style(BLACK.mix(0.0))
        .axis_style(BLACK.stroke_width(m.px(1.0)))
        .set_all_tick_mark_size(m.px(6.0))
        .draw()
        .map_err(de)?;
    let corner = |c: (i32, i32)| (f64::from(c.0), f64::from(c.1));
    let lo = corner(chart.backend_coord(&(xlo, ylo)));
    let hi = corner(chart.backend_coord(&(xhi, yhi)));
    let mapper = Mapper {
        x: xa,
        y: ya,
        px: (lo.0, hi.0),
        py: (lo.1, hi.1),
    };
    let rect = mapper.rect();

    let grey = RGBColor(90, 90, 90);
    let mut drawn_circles = Vec::new();
    for &r in circles {
        if !(r.is_finite() && r > 0.0) {
            drawn_circles.push(Vec::new());
            continue;
        }
        // About one vertex every 3 pixels.
        let px_r = r * (mapper.px.1 - mapper.px.0).abs() / (xhi - xlo);
        let steps = ((2.0 * std::f64::consts::PI * px_r / 3.0).ceil() as u32).clamp(24, 2000);
        let pts: Vec<Pt> = (0..=steps)
            .filter_map(|k| {
                let a = f64::from(k) / f64::from(steps) * std::f64::consts::TAU;
                mapper.map(r * a.cos(), r * a.sin())
            })
            .collect();
        painter.polyline(&pts, tint(grey, 0.4), m.px(1.5), None, &rect)?;
        drawn_circles.push(pts);
    }
    if let Some(o) = mapper.map(0.0, 0.0) {
        let d = 5.0 * m.s;
        painter.line((o.0 - d, o.1), (o.0 + d, o.1), tint(grey, 0.8), m.px(1.0))?;
        painter.line((o.0, o.1 - d), (o.0, o.1 + d), tint(grey, 0.8), m.px(1.0))?;
    }
    let mut rays = Vec::new();
    let r = reach * 1.06;
    for (angle, target) in [(back.leader_angle, false), (back.target_angle, true)] {
        let Some(a) = angle.filter(|a| a.is_finite()) else {
            continue;
        };
        if let (Some(o), Some(e)) = (mapper.map(0.0, 0.0), mapper.map(r * a.cos(), r * a.sin())) {
            let (color, pat) = if target {
                (target_color().mix(1.0), target_pattern(m))
            } else {
                (tint(grey, 1.0), leader_pattern(m))
            };
            painter.polyline(&[o, e], color, m.px(2.0), Some(&pat), &rect)?;
            rays.push(vec![o, e]);
        }
    }
    Ok(Drawn {
        mapper,
        rect,
        rays,
        circles: drawn_circles,
        title: title_box,
    })
}

fn leader_pattern(m: &Metrics) -> [f64; 2] {
    [10.0 * m.s, 6.0 * m.s]
}

/// Size of the legend box and its rows.
struct LegendLayout {
    w: f64,
    h: f64,
    pad: f64,
    sample: f64,
    row: f64,
    size: f64,
}

/// What a legend row shows.
#[derive(Clone, Copy)]
enum Key {
    /// A robot of look `i` ([`PlaneScene::look`]): a filled arrow in its colour.
    Robot(usize),
    /// A hollow arrow: the start pose.
    Start,
    /// A filled grey arrow: the end pose.
    End,
    /// The leader's ray.
    Leader,
    /// The attacker's target ray.
    Target,
}

/// The legend rows: robots, then what the arrows and rays mean.
fn legend_entries<'a>(
    scene: &'a PlaneScene,
    poses: bool,
    back: &Backdrop<'_>,
) -> Vec<(Key, std::borrow::Cow<'a, str>)> {
    let labels = &scene.labels;
    let mut out: Vec<(Key, std::borrow::Cow<'a, str>)> = labels
        .iter()
        .enumerate()
        .map(|(i, l)| (Key::Robot(scene.look(i)), l.as_str().into()))
        .collect();
    if poses && !labels.is_empty() {
        out.push((Key::Start, "start pose (hollow)".into()));
        out.push((Key::End, "end pose (filled)".into()));
    }
    if back.leader_angle.is_some() {
        out.push((Key::Leader, "leader ray (angle x0)".into()));
    }
    if back.target_angle.is_some() {
        out.push((Key::Target, "attack target ray (angle x_ad)".into()));
    }
    out
}

fn legend_layout<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[(Key, std::borrow::Cow<'_, str>)],
    m: &Metrics,
) -> DrawResult<LegendLayout> {
    let size = m.legend * 0.9;
    let pad = 8.0 * m.s;
    let sample = 26.0 * m.s;
    let row = size * 1.4;
    let mut tw: f64 = 0.0;
    for (_, l) in entries {
        tw = tw.max(painter.text_size(l, size)?.0);
    }
    Ok(LegendLayout {
        w: pad * 3.0 + sample + tw,
        h: pad * 2.0 + row * entries.len() as f64 - (row - size),
        pad,
        sample,
        row,
        size,
    })
}

/// Places the legend in the emptiest spot given what is drawn.
fn legend_spot(rect: &Rect, lay: &LegendLayout, occupied: &[Vec<Pt>], m: &Metrics) -> Rect {
    geom::place_box(rect, lay.w, lay.h, 8.0 * m.s, |b| {
        occupied.iter().map(|p| geom::covered_length(p, b)).sum()
    })
}

/// Legend box listing robots by colour, the arrows and the rays, at `at`.
fn draw_legend<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    entries: &[(Key, std::borrow::Cow<'_, str>)],
    lay: &LegendLayout,
    at: &Rect,
    m: &Metrics,
) -> DrawResult {
    if entries.is_empty() {
        return Ok(());
    }
    painter.rect(at, WHITE.mix(0.85), Some(BLACK.mix(0.35)))?;
    let (x, y) = (at.left, at.top);
    let grey = RGBColor(90, 90, 90);
    for (k, (key, l)) in entries.iter().enumerate() {
        let cy = y + lay.pad + lay.row * k as f64 + lay.size / 2.0;
        let xm = x + lay.pad + lay.sample / 2.0;
        let (a, b) = ((x + lay.pad, cy), (x + lay.pad + lay.sample, cy));
        let len = lay.sample * 0.8;
        match *key {
            Key::Robot(i) => {
                if let Some(p) = pattern(robot_look(i).style, m.px(2.0), m.s) {
                    painter.polyline(&[a, b], tint(palette(i), 0.85), m.px(2.0), Some(&p), at)?;
                }
                draw_arrow(painter, (xm, cy), 0.0, len, palette(i), true, 1)?
            }
            Key::Start => draw_arrow(painter, (xm, cy), 0.0, len, grey, false, m.px(2.0))?,
            Key::End => draw_arrow(painter, (xm, cy), 0.0, len, grey, true, 1)?,
            Key::Leader => {
                let pat = [lay.sample * 0.3, lay.sample * 0.2];
                painter.polyline(
                    &[a, b],
                    tint(grey, 1.0),
                    m.px(2.0),
                    Some(&pat),
                    &at.inflate(1e4),
                )?;
            }
            Key::Target => {
                let pat = target_pattern(m);
                let c = target_color().mix(1.0);
                painter.polyline(&[a, b], c, m.px(2.0), Some(&pat), &at.inflate(1e4))?;
            }
        }
        let tx = x + lay.pad * 2.0 + lay.sample;
        painter.text(l, (tx, cy), lay.size, Anchor::CenterLeft)?;
    }
    Ok(())
}

/// Font sizes for a square picture of side `side`.
fn plane_metrics(side: u32) -> Metrics {
    Metrics::for_width((f64::from(side) * 1.5) as u32)
}

fn render_scene<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &PlaneScene,
) -> DrawResult<PanelLayout> {
    let m = plane_metrics(side(scene.size));
    let painter = Painter::new(root);
    let poses: Vec<&Pose> = scene.starts.iter().chain(&scene.ends).collect();
    let reach = extent(&scene.circles, scene.paths.iter().flatten(), &poses);
    let back = Backdrop::of(scene);
    // The legend goes beside the plane, where it hides no path (an overshoot beyond the
    // circles included); the plane keeps equal scales in the narrower area.
    let entries = legend_entries(scene, true, &back);
    let lay = if entries.is_empty() {
        None
    } else {
        Some(legend_layout(&painter, &entries, &m)?)
    };
    let legend_w = lay.as_ref().map_or(0.0, |l| l.w + 8.0 * m.s);
    let Drawn {
        mapper,
        rect,
        rays,
        circles,
        title,
    } = draw_frame(
        root,
        &painter,
        &scene.title,
        false,
        &back,
        reach,
        legend_w,
        &m,
    )?;
    // The rays count as drawn, so that no label is written over them.
    let mut occupied: Vec<Vec<Pt>> = rays;
    let width = m.px(2.0);
    let mut paths: Vec<Vec<Pt>> = Vec::new();
    let mut own_paths: Vec<Vec<Vec<Pt>>> = vec![Vec::new(); scene.paths.len()];
    let mut path_of = Vec::new();
    for (i, path) in scene.paths.iter().enumerate() {
        let xs: Vec<f64> = path.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = path.iter().map(|p| p.1).collect();
        for poly in geom::to_polylines(&mapper, &xs, &ys) {
            let poly = thin(&poly);
            let look = scene.look(i);
            let dash = pattern(robot_look(look).style, width, m.s);
            let drawn = painter.polyline(
                &poly,
                tint(palette(look), 0.85),
                width,
                dash.as_deref(),
                &rect,
            )?;
            occupied.extend(drawn);
            // The whole path (its dashes' gaps too), as a reader follows it.
            let whole = geom::clip_polyline(&poly, &rect);
            own_paths[i].extend(whole.iter().cloned());
            path_of.extend(std::iter::repeat(i).take(whole.len()));
            paths.extend(whole);
        }
    }
    let len = arrow_len(&m);
    let inside = |p: &Pose| mapper.map(p.x, p.y).filter(|q| rect.contains(*q));
    for (i, p) in scene.starts.iter().enumerate() {
        if let Some(q) = inside(p) {
            draw_arrow(
                &painter,
                q,
                p.heading,
                len,
                palette(scene.look(i)),
                false,
                m.px(2.0),
            )?;
            occupied.extend(geom::rect_marks(&arrow_box(q, &m)));
        }
    }
    let mut items = Vec::new();
    for (i, p) in scene.ends.iter().enumerate() {
        if let Some(q) = inside(p) {
            draw_arrow(&painter, q, p.heading, len, palette(scene.look(i)), true, 1)?;
            occupied.extend(geom::rect_marks(&arrow_box(q, &m)));
            if let Some(l) = scene.labels.get(i) {
                // What the label names: the robot's path and its end pose.
                let mut home = own_paths.get(i).cloned().unwrap_or_default();
                home.push(vec![q]);
                items.push(LabelItem {
                    robot: i,
                    text: l.as_str(),
                    at: q,
                    heading: p.heading,
                    home,
                });
            }
        }
    }
    let centre = mapper.map(0.0, 0.0);
    let data = occupied.clone();
    // A label keeps off a dashed path's gaps too, and off the circles where it can.
    occupied.extend(paths.iter().cloned());
    let labels = place_labels(&painter, &items, centre, &rect, &mut occupied, &circles, &m)?;
    let mut out = PanelLayout {
        plot: Some(PixelBox::from(rect)),
        data,
        paths,
        path_of,
        label_of: labels.iter().map(|(i, _)| *i).collect(),
        labels: labels.into_iter().map(|(_, b)| PixelBox::from(b)).collect(),
        looks: (0..scene.paths.len())
            .map(|i| robot_look(scene.look(i)))
            .collect(),
        title: title.map(PixelBox::from),
        ..PanelLayout::default()
    };
    if let Some(lay) = lay {
        let left = rect.right + 24.0 * m.s;
        let at = Rect {
            left,
            top: rect.top,
            right: left + lay.w,
            bottom: rect.top + lay.h,
        };
        draw_legend(&painter, &entries, &lay, &at, &m)?;
        out.legend = Some(PixelBox::from(at));
    }
    root.present().map_err(de)?;
    Ok(out)
}

/// Drops points closer than half a pixel to the previous kept one.
fn thin(points: &[Pt]) -> Vec<Pt> {
    let mut out: Vec<Pt> = Vec::with_capacity(points.len().min(4096));
    for &p in points {
        match out.last() {
            Some(l) if (p.0 - l.0).abs() < 0.5 && (p.1 - l.1).abs() < 0.5 => {}
            _ => out.push(p),
        }
    }
    if let (Some(&l), Some(&p)) = (out.last(), points.last()) {
        if l != p {
            out.push(p);
        }
    }
    out
}

/// What every frame of an animation shares.
pub(crate) struct Animation<'a> {
    scene: &'a PlaneScene,
    frames: &'a [Frame],
    reach: f64,
    trail: usize,
    metrics: Metrics,
    /// Legend position, chosen on the first frame from the whole animation and kept.
    legend: std::cell::Cell<Option<Rect>>,
}

impl<'a> Animation<'a> {
    pub fn new(scene: &'a PlaneScene, frames: &'a [Frame]) -> Self {
        let poses: Vec<&Pose> = frames.iter().flat_map(|f| &f.poses).collect();
        Animation {
            scene,
            frames,
            reach: extent(&scene.circles, std::iter::empty(), &poses),
            trail: (frames.len() / 12).clamp(3, 25),
            metrics: plane_metrics(side(scene.size)),
            legend: std::cell::Cell::new(None),
        }
    }

    /// Draws frame `k`.
    pub fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        k: usize,
    ) -> DrawResult {
        let painter = Painter::new(root);
        let m = self.metrics;
        let frame = &self.frames[k];
        let t = if frame.t.is_finite() {
            format!("t = {:.2} s", frame.t)
        } else {
            "t = ?".to_string()
        };
        let back = Backdrop::of(self.scene);
        let Drawn {
            mapper,
            rect,
            rays,
            circles,
            ..
        } = draw_frame(root, &painter, &t, true, &back, self.reach, 0.0, &m)?;
        let first = k.saturating_sub(self.trail);
        for i in 0..frame.poses.len() {
            let pts: Vec<Pt> = self.frames[first..=k]
                .iter()
                .filter_map(|f| f.poses.get(i))
                .filter_map(|p| mapper.map(p.x, p.y))
                .collect();
            let look = self.scene.look(i);
            painter.polyline(&pts, tint(palette(look), 0.45), m.px(3.0), None, &rect)?;
        }
        let len = arrow_len(&m);
        let mut occupied: Vec<Vec<Pt>> = rays;
        let mut items = Vec::new();
        for (i, p) in frame.poses.iter().enumerate() {
            if let Some(q) = mapper.map(p.x, p.y).filter(|q| rect.contains(*q)) {
                draw_arrow(
                    &painter,
                    q,
                    p.heading,
                    len,
                    palette(self.scene.look(i)),
                    true,
                    1,
                )?;
                occupied.extend(geom::rect_marks(&arrow_box(q, &m)));
                if let Some(l) = self.scene.labels.get(i) {
                    items.push(LabelItem {
                        robot: i,
                        text: l.as_str(),
                        at: q,
                        heading: p.heading,
                        home: vec![vec![q]],
                    });
                }
            }
        }
        let centre = mapper.map(0.0, 0.0);
        place_labels(&painter, &items, centre, &rect, &mut occupied, &circles, &m)?;
        let entries = legend_entries(self.scene, false, &back);
        if !entries.is_empty() {
            let lay = legend_layout(&painter, &entries, &m)?;
            let at = match self.legend.get() {
                Some(at) => at,
                None => {
                    let occupied = self.occupancy(&painter, &mapper, &rect, &m)?;
                    let at = legend_spot(&rect, &lay, &occupied, &m);
                    self.legend.set(Some(at));
                    at
                }
            };
            draw_legend(&painter, &entries, &lay, &at, &m)?;
        }
        root.present().map_err(de)
    }

    /// Everything the robots and their labels cover over the whole animation.
    fn occupancy<DB: DrawingBackend>(
        &self,
        painter: &Painter<'_, DB>,
        mapper: &Mapper,
        rect: &Rect,
        m: &Metrics,
    ) -> DrawResult<Vec<Vec<Pt>>> {
        let centre = mapper.map(0.0, 0.0);
        let stride = self.frames.len().div_ceil(400).max(1);
        let mut out = Vec::new();
        for a in [self.scene.leader_angle, self.scene.target_angle]
            .into_iter()
            .flatten()
            .filter(|a| a.is_finite())
        {
            let r = self.reach * 1.06;
            if let (Some(o), Some(e)) = (centre, mapper.map(r * a.cos(), r * a.sin())) {
                out.push(vec![o, e]);
            }
        }
        for f in self.frames.iter().step_by(stride) {
            for (i, p) in f.poses.iter().enumerate() {
                let Some(q) = mapper.map(p.x, p.y).filter(|q| rect.contains(*q)) else {
                    continue;
                };
                out.extend(geom::rect_marks(&arrow_box(q, m)));
                if let Some(l) = self.scene.labels.get(i) {
                    let (w, h) = painter.text_size(l, label_size(m))?;
                    // Labels usually take the first place offered.
                    if let Some(&(at, anchor)) = label_spots(q, p.heading, centre, h, m).first() {
                        out.extend(geom::rect_marks(&anchor.boxed(at, w, h)));
                    }
                }
            }
        }
        Ok(out)
    }
}

pub(crate) fn render_plane<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &PlaneScene,
) -> DrawResult<PanelLayout> {
    render_scene(root, scene)
}

pub(crate) fn plane_side(size: u32) -> u32 {
    side(size)
}

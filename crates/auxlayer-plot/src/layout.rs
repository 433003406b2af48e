//! Where a drawing put things: the boxes of every text drawn and, per panel, of its plot
//! area, caption, legend and reference-line labels, with the data drawn in it, so that a
//! test can check a figure's layout (no caption among another panel's tick labels, no
//! legend over data, no label over a stem) on the geometry the picture was drawn with.

use crate::geom::{self, Rect};
pub use crate::style::SeriesLook;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};
use std::cell::RefCell;
use std::rc::Rc;

/// An axis-aligned box in pixels (y grows downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelBox {
    /// Left edge.
    pub left: f64,
    /// Top edge.
    pub top: f64,
    /// Right edge.
    pub right: f64,
    /// Bottom edge.
    pub bottom: f64,
}

impl PixelBox {
    /// Whether the two boxes share more than their edges.
    pub fn overlaps(&self, other: &PixelBox) -> bool {
        self.left < other.right
            && other.left < self.right
            && self.top < other.bottom
            && other.top < self.bottom
    }

    /// Whether `p` lies inside the box or on its edge.
    pub fn contains(&self, p: (f64, f64)) -> bool {
        self.rect().contains(p)
    }

    /// Length in pixels of the parts of a polyline inside the box (a single point counts
    /// as one pixel).
    pub fn covered(&self, polyline: &[(f64, f64)]) -> f64 {
        geom::covered_length(polyline, &self.rect())
    }

    /// The distance from the box to the point `p` (0 inside it).
    pub fn distance(&self, p: (f64, f64)) -> f64 {
        let dx = (self.left - p.0).max(p.0 - self.right).max(0.0);
        let dy = (self.top - p.1).max(p.1 - self.bottom).max(0.0);
        dx.hypot(dy)
    }

    /// The box grown by `d` pixels on every side.
    pub fn inflate(&self, d: f64) -> PixelBox {
        PixelBox::from(self.rect().inflate(d))
    }

    fn rect(&self) -> Rect {
        Rect {
            left: self.left,
            top: self.top,
            right: self.right,
            bottom: self.bottom,
        }
    }
}

impl From<Rect> for PixelBox {
    fn from(r: Rect) -> Self {
        PixelBox {
            left: r.left,
            top: r.top,
            right: r.right,
            bottom: r.bottom,
        }
    }
}

/// One text as drawn: its string and its box.
#[derive(Debug, Clone, PartialEq)]
pub struct TextBox {
    /// The text.
    pub text: String,
    /// Where it was drawn.
    pub area: PixelBox,
}

/// What one panel drew where.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PanelLayout {
    /// The plot area (inside the axes).
    pub plot: Option<PixelBox>,
    /// The caption's box.
    pub title: Option<PixelBox>,
    /// The legend's box.
    pub legend: Option<PixelBox>,
    /// The boxes of the reference lines' labels.
    pub ref_labels: Vec<PixelBox>,
    /// The dash of each reference line drawn, in the panel's order of its lines (those
    /// outside the plot left out).
    pub ref_styles: Vec<crate::model::Style>,
    /// How many of the reference lines drawn are named nowhere (an empty label: no text
    /// beside the line and no legend entry), so that a test can ask that a reader be told
    /// what each line is.
    pub unnamed_refs: usize,
    /// The data as drawn (clipped to the plot area): lines, markers' outlines, stems.
    pub data: Vec<Vec<(f64, f64)>>,
    /// The stems alone, each from its base to its tip.
    pub stems: Vec<[(f64, f64); 2]>,
    /// A plane view's robot paths, each as the polyline a reader follows (whole, though
    /// drawn dashed), clipped to the plot area; empty for a figure's panel.
    pub paths: Vec<Vec<(f64, f64)>>,
    /// The robot (its index in the scene) of each of [`paths`](Self::paths).
    pub path_of: Vec<usize>,
    /// A plane view's robot labels, each as the box drawn under its text; empty for a
    /// figure's panel.
    pub labels: Vec<PixelBox>,
    /// The robot (its index in the scene) each of [`labels`](Self::labels) names.
    pub label_of: Vec<usize>,
    /// How each series was drawn (left then right axis, in the panel's order): colour,
    /// line style and marker, as its legend entry shows it.
    pub looks: Vec<SeriesLook>,
}

/// What a figure drew where.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FigureLayout {
    /// Every text drawn (titles, tick labels, axis labels, legends, reference labels).
    pub texts: Vec<TextBox>,
    /// The panels from top to bottom.
    pub panels: Vec<PanelLayout>,
}

impl FigureLayout {
    /// The texts whose box overlaps `area`, other than those inside `except`.
    pub fn texts_over(&self, area: &PixelBox, except: &PixelBox) -> Vec<&TextBox> {
        self.texts
            .iter()
            .filter(|t| t.area.overlaps(area))
            .filter(|t| {
                !(t.area.left >= except.left - 0.5
                    && t.area.right <= except.right + 0.5
                    && t.area.top >= except.top - 0.5
                    && t.area.bottom <= except.bottom + 0.5)
            })
            .collect()
    }
}

/// The box a backend's text occupies, drawn at `pos` with `style`, from its measured size.
fn text_box<B: DrawingBackend, S: BackendTextStyle>(
    backend: &B,
    text: &str,
    style: &S,
    pos: BackendCoord,
) -> Option<PixelBox> {
    let (w, h) = backend.estimate_text_size(text, style).ok()?;
    let (w, h) = (f64::from(w), f64::from(h));
    let dx = match style.anchor().h_pos {
        HPos::Left => 0.0,
        HPos::Center => -w / 2.0,
        HPos::Right => -w,
    };
    let dy = match style.anchor().v_pos {
        VPos::Top => 0.0,
        VPos::Center => -h / 2.0,
        VPos::Bottom => -h,
    };
    let trans = style.transform();
    let corners = [(dx, dy), (dx + w, dy), (dx, dy + h), (dx + w, dy + h)]
        .map(|(x, y)| trans.transform(x.round() as i32, y.round() as i32));
    let xs = corners.map(|c| f64::from(pos.0 + c.0));
    let ys = corners.map(|c| f64::from(pos.1 + c.1));
    let fold = |v: [f64; 4], f: fn(f64, f64) -> f64, init: f64| v.into_iter().fold(init, f);
    Some(PixelBox {
        left: fold(xs, f64::min, f64::INFINITY),
        right: fold(xs, f64::max, f64::NEG_INFINITY),
        top: fold(ys, f64::min, f64::INFINITY),
        bottom: fold(ys, f64::max, f64::NEG_INFINITY),
    })
}

/// A backend that draws through `B` and notes the box of every text drawn.
pub(crate) struct Record<B> {
    pub inner: B,
    pub texts: Rc<RefCell<Vec<TextBox>>>,
}

impl<B: DrawingBackend> DrawingBackend for Record<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.inner.estimate_text_size(text, style)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !text.trim().is_empty() {
            if let Some(area) = text_box(&self.inner, text, style, pos) {
                self.texts.borrow_mut().push(TextBox {
                    text: text.to_string(),
                    area,
                });
            }
        }
        self.inner.draw_text(text, style, pos)
    }
}

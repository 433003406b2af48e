//! Thin drawing helpers over a plotters drawing area in backend pixel coordinates.

use crate::geom::{self, Pt, Rect};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// The colour-blind-safe palette (Okabe and Ito) that series colours index into.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (0, 0, 0),       // black
    (240, 228, 66),  // yellow
];

/// The palette colour for an index (taken modulo the palette length).
pub(crate) fn palette(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// An opaque colour between `c` (t = 1) and white (t = 0): unlike a translucent one it
/// does not darken where segments of a polyline overlap.
pub(crate) fn tint(c: RGBColor, t: f64) -> RGBAColor {
    let f = |v: u8| (f64::from(v) * t + 255.0 * (1.0 - t)).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2)).mix(1.0)
}

/// What a drawing call reports when the backend fails: its error, rendered as text
/// (plotters' errors are generic over the backend; [`crate::PlotError::Render`] carries
/// the text with the file or figure it was drawing).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DrawError(pub String);

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Result type of drawing calls.
pub(crate) type DrawResult<T = ()> = Result<T, DrawError>;

pub(crate) fn de(e: impl std::fmt::Display) -> DrawError {
    DrawError(e.to_string())
}

/// A text anchor.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Anchor {
    TopLeft,
    TopCenter,
    TopRight,
    CenterLeft,
    CenterRight,
    BottomLeft,
    BottomRight,
    Center,
}

impl Anchor {
    /// The box of a `w` x `h` text anchored at `at`.
    pub fn boxed(self, at: Pt, w: f64, h: f64) -> Rect {
        let (x0, y0) = match self {
            Anchor::TopLeft => (at.0, at.1),
            Anchor::TopCenter => (at.0 - w / 2.0, at.1),
            Anchor::TopRight => (at.0 - w, at.1),
            Anchor::CenterLeft => (at.0, at.1 - h / 2.0),
            Anchor::CenterRight => (at.0 - w, at.1 - h / 2.0),
            Anchor::BottomLeft => (at.0, at.1 - h),
            Anchor::BottomRight => (at.0 - w, at.1 - h),
            Anchor::Center => (at.0 - w / 2.0, at.1 - h / 2.0),
        };
        Rect {
            left: x0,
            top: y0,
            right: x0 + w,
            bottom: y0 + h,
        }
    }

    fn pos(self) -> Pos {
        let (h, v) = match self {
            Anchor::TopLeft => (HPos::Left, VPos::Top),
            Anchor::TopCenter => (HPos::Center, VPos::Top),
            Anchor::TopRight => (HPos::Right, VPos::Top),
            Anchor::CenterLeft => (HPos::Left, VPos::Center),
            Anchor::CenterRight => (HPos::Right, VPos::Center),
            Anchor::BottomLeft => (HPos::Left, VPos::Bottom),
            Anchor::BottomRight => (HPos::Right, VPos::Bottom),
            Anchor::Center => (HPos::Center, VPos::Center),
        };
        Pos::new(h, v)
    }
}

/// The text style used everywhere: the embedded sans-serif font.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from(FontDesc::new(
        FontFamily::SansSerif,
        size,
        FontStyle::Normal,
    ))
    .color(&BLACK)
}

/// Draws on a whole-picture area whose coordinates are backend pixels.
pub(crate) struct Painter<'a, DB: DrawingBackend> {
    pub area: &'a DrawingArea<DB, Shift>,
}

impl<'a, DB: DrawingBackend> Painter<'a, DB> {
    pub fn new(area: &'a DrawingArea<DB, Shift>) -> Self {
        Painter { area }
    }

    /// Draws a polyline, optionally dashed, clipped to `clip`.
    pub fn polyline(
        &self,
        points: &[Pt],
        color: RGBAColor,
        width: u32,
        pattern: Option<&[f64]>,
        clip: &Rect,
    ) -> DrawResult<Vec<Vec<Pt>>> {
        let mut drawn = Vec::new();
        let style = ShapeStyle {
            color,
            filled: false,
            stroke_width: width.max(1),
        };
        for piece in geom::clip_polyline(points, clip) {
            let parts = match pattern {
                Some(p) => geom::dash(&piece, p),
                None => vec![piece.clone()],
            };
            for part in parts {
                let px = geom::to_pixels(&part);
                // A thick path is stroked with mitred joins, which shoot far past a vertex
                // where the line turns back (a decimated column of a chattering signal):
                // draw the runs between such vertices as separate paths instead.
                for run in split_at_reversals(&px, width) {
                    if run.len() > 1 {
                        self.area.draw(&PathElement::new(run, style)).map_err(de)?;
                    }
                }
            }
            drawn.push(piece);
        }
        Ok(drawn)
    }

    pub fn line(&self, a: Pt, b: Pt, color: RGBAColor, width: u32) -> DrawResult {
        let px = geom::to_pixels(&[a, b]);
        if px.len() > 1 {
            self.area
                .draw(&PathElement::new(px, color.stroke_width(width.max(1))))
                .map_err(de)?;
        }
        Ok(())
    }

    pub fn circle(&self, c: Pt, r: f64, color: RGBAColor, filled: bool, width: u32) -> DrawResult {
        let style = ShapeStyle {
            color,
            filled,
            stroke_width: width.max(1),
        };
        self.area
            .draw(&Circle::new(
                (c.0.round() as i32, c.1.round() as i32),
                r.round().max(1.0) as i32,
                style,
            ))
            .map_err(de)
    }

    pub fn polygon(&self, pts: &[Pt], color: RGBAColor) -> DrawResult {
        let px: Vec<(i32, i32)> = pts
            .iter()
            .map(|p| (p.0.round() as i32, p.1.round() as i32))
            .collect();
        self.area
            .draw(&Polygon::new(px, color.filled()))
            .map_err(de)
    }

    pub fn rect(&self, r: &Rect, fill: RGBAColor, border: Option<RGBAColor>) -> DrawResult {
        let corners = [
            (r.left.round() as i32, r.top.round() as i32),
            (r.right.round() as i32, r.bottom.round() as i32),
        ];
        self.area
            .draw(&Rectangle::new(corners, fill.filled()))
            .map_err(de)?;
        if let Some(b) = border {
            self.area
                .draw(&Rectangle::new(corners, b.stroke_width(1)))
                .map_err(de)?;
        }
        Ok(())
    }

    /// `text` at font `size` in lines that fit `width` ([`wrap`]).
    pub fn lines(&self, text: &str, width: f64, size: f64) -> DrawResult<Caption> {
        wrap(self, text, width, size)
    }

    /// A figure's title at font `size`, centred at the top of an area `width` wide and
    /// broken into lines that keep 16 pixels (times `scale`) clear of either edge; the
    /// box its lines fill.
    pub fn title(&self, text: &str, width: f64, size: f64, scale: f64) -> DrawResult<Rect> {
        let c = self.lines(text, width - 32.0 * scale, size)?;
        let top = 10.0 * scale;
        let mut y = top;
        for (line, (_, lh)) in &c.lines {
            self.text(line, (width / 2.0, y), size, Anchor::TopCenter)?;
            y += lh * LINE_SPACING;
        }
        Ok(Anchor::TopCenter.boxed((width / 2.0, top), c.w, c.h))
    }

    pub fn text_size(&self, text: &str, size: f64) -> DrawResult<(f64, f64)> {
        if text.is_empty() {
            return Ok((0.0, size));
        }
        let (w, h) = self
            .area
            .estimate_text_size(text, &font(size))
            .map_err(de)?;
        Ok((f64::from(w), f64::from(h)))
    }

    pub fn text(&self, text: &str, at: Pt, size: f64, anchor: Anchor) -> DrawResult {
        self.text_styled(text, at, font(size), anchor, false)
    }

    pub fn text_styled(
        &self,
        text: &str,
        at: Pt,
        style: TextStyle<'_>,
        anchor: Anchor,
        vertical: bool,
    ) -> DrawResult {
        if text.is_empty() {
            return Ok(());
        }
        let mut style = style.pos(anchor.pos());
        if vertical {
            style = style.transform(FontTransform::Rotate270);
        }
        self.area
            .draw_text(text, &style, (at.0.round() as i32, at.1.round() as i32))
            .map_err(de)
    }

    /// Text on a semi-opaque white box so that it stays legible over data.
    /// Returns the box drawn.
    pub fn boxed_text(&self, text: &str, at: Pt, size: f64, anchor: Anchor) -> DrawResult<Rect> {
        let (w, h) = self.text_size(text, size)?;
        let pad = (size * 0.2).max(2.0);
        let r = anchor.boxed(at, w, h).inflate(pad);
        if text.is_empty() {
            return Ok(r);
        }
        self.rect(&r, WHITE.mix(0.8), None)?;
        self.text(text, at, size, anchor)?;
        Ok(r)
    }
}

/// Splits a pixel path at vertices where it turns by more than 90 degrees (only for
/// strokes wider than one pixel, where joins are mitred); consecutive runs share the vertex.
fn split_at_reversals(px: &[(i32, i32)], width: u32) -> Vec<Vec<(i32, i32)>> {
    if width <= 1 || px.len() < 3 {
        return vec![px.to_vec()];
    }
    let mut runs = Vec::new();
    let mut cur = vec![px[0], px[1]];
    for w in px.windows(3) {
        let (a, b, c) = (w[0], w[1], w[2]);
        let (ux, uy) = (i64::from(b.0 - a.0), i64::from(b.1 - a.1));
        let (vx, vy) = (i64::from(c.0 - b.0), i64::from(c.1 - b.1));
        if ux * vx + uy * vy < 0 {
            runs.push(std::mem::replace(&mut cur, vec![b]));
        }
        cur.push(c);
    }
    runs.push(cur);
    runs
}

/// Line height of a caption of several lines, in heights of one line.
pub(crate) const LINE_SPACING: f64 = 1.25;

/// A caption as drawn: its lines with their sizes, its width and its height.
pub(crate) struct Caption {
    pub lines: Vec<(String, (f64, f64))>,
    pub w: f64,
    pub h: f64,
}

/// `text` at font `size` in as few lines as fit `width` (broken after a comma or a colon
/// outside parentheses where it can, else at a space; a single word wider than `width`
/// keeps its own line).
pub(crate) fn wrap<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    text: &str,
    width: f64,
    size: f64,
) -> DrawResult<Caption> {
    // A last line under two fifths of the longest (a lone word: "... for every" /
    // "beta)") has the lines balanced: as narrow as they can be set in no more lines.
    // Other lines keep their breaks after a comma or a colon.
    let mut lines = greedy(painter, text, width, size)?;
    let mut narrower = width;
    let mut longest: f64 = 0.0;
    for l in &lines {
        longest = longest.max(painter.text_size(l, size)?.0);
    }
    let last = painter
        .text_size(lines.last().map_or("", |l| l.as_str()), size)?
        .0;
    while lines.len() > 1 && last < 0.4 * longest {
        narrower *= 0.95;
        let tried = greedy(painter, text, narrower, size)?;
        let mut fit = true;
        for l in &tried {
            fit &= painter.text_size(l, size)?.0 <= narrower;
        }
        if tried.len() != lines.len() || !fit {
            break;
        }
        lines = tried;
    }
    let mut out = Caption {
        lines: Vec::with_capacity(lines.len()),
        w: 0.0,
        h: 0.0,
    };
    for (k, line) in lines.into_iter().enumerate() {
        let dim = painter.text_size(&line, size)?;
        out.w = out.w.max(dim.0);
        out.h += if k == 0 { dim.1 } else { dim.1 * LINE_SPACING };
        out.lines.push((line, dim));
    }
    Ok(out)
}

/// `text` broken greedily: each line the longest head that fits `width`.
fn greedy<DB: DrawingBackend>(
    painter: &Painter<'_, DB>,
    text: &str,
    width: f64,
    size: f64,
) -> DrawResult<Vec<String>> {
    let fits = |s: &str| -> DrawResult<bool> { Ok(painter.text_size(s, size)?.0 <= width) };
    let mut lines: Vec<String> = Vec::new();
    let mut rest = text.trim();
    while !rest.is_empty() {
        if fits(rest)? {
            lines.push(rest.to_string());
            break;
        }
        // The longest head ending at a break that fits: after ", " or ": " first, when
        // that fills at least half the line (else at a space). Not inside parentheses:
        // "(dashed, hollow markers)" stays on one line.
        let depth = |i: usize| {
            rest[..i].matches('(').count() as i64 - rest[..i].matches(')').count() as i64
        };
        // Nor beside an `=`: "beta = 5" stays on one line. (A no-break space, U+00A0,
        // keeps two words together too: "Table\u{a0}I".)
        let beside_equals = |i: usize| rest[..i].ends_with('=') || rest[i + 1..].starts_with('=');
        let breaks = |pat: &str| -> Vec<usize> {
            rest.match_indices(pat)
                .filter(|(i, _)| {
                    if pat == " " {
                        !beside_equals(*i)
                    } else {
                        depth(*i) <= 0
                    }
                })
                .map(|(i, _)| i + pat.len() - 1)
                .collect()
        };
        let mut cut = None;
        for (candidates, least) in [
            ([breaks(", "), breaks(": ")].concat(), 0.5 * width),
            (breaks(" "), 0.0),
        ] {
            let mut c = candidates;
            c.sort_unstable();
            for &i in c.iter().rev() {
                let head = rest[..i].trim_end();
                if fits(head)? {
                    if painter.text_size(head, size)?.0 >= least {
                        cut = Some(i);
                    }
                    break;
                }
            }
            if cut.is_some() {
                break;
            }
        }
        let i = match cut {
            Some(i) => i,
            // Nothing fits: the first word alone.
            None => rest.find(' ').unwrap_or(rest.len()),
        };
        lines.push(rest[..i].trim_end().to_string());
        rest = rest[i..].trim_start();
    }
    Ok(lines)
}

#[cfg(test)]
mod reversal_tests {
    use super::split_at_reversals;

    #[test]
    fn splits_where_the_path_turns_back() {
        let px = [(0, 0), (1, 10), (1, -10), (2, 0), (3, 0)];
        let runs = split_at_reversals(&px, 3);
        assert_eq!(
            runs,
            vec![
                vec![(0, 0), (1, 10)],
                vec![(1, 10), (1, -10)],
                vec![(1, -10), (2, 0), (3, 0)]
            ]
        );
        assert_eq!(split_at_reversals(&px, 1).len(), 1);
    }
}

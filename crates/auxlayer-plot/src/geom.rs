//! Pixel-space geometry: mapping, decimation, clipping and dash patterns.

use crate::axis::Axis;

/// A point in backend pixels (sub-pixel precision).
pub(crate) type Pt = (f64, f64);

/// An axis-aligned pixel rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
}

impl Rect {
    pub fn contains(&self, p: Pt) -> bool {
        p.0 >= self.left && p.0 <= self.right && p.1 >= self.top && p.1 <= self.bottom
    }

    pub fn width(&self) -> f64 {
        self.right - self.left
    }

    pub fn inflate(&self, d: f64) -> Rect {
        Rect {
            left: self.left - d,
            top: self.top - d,
            right: self.right + d,
            bottom: self.bottom + d,
        }
    }

    /// The smallest rectangle holding both.
    pub fn union(&self, o: &Rect) -> Rect {
        Rect {
            left: self.left.min(o.left),
            top: self.top.min(o.top),
            right: self.right.max(o.right),
            bottom: self.bottom.max(o.bottom),
        }
    }
}

/// Maps data coordinates on two axes to pixels.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mapper {
    pub x: Axis,
    pub y: Axis,
    /// Pixel x of `x.lo` and `x.hi`.
    pub px: (f64, f64),
    /// Pixel y of `y.lo` and `y.hi`.
    pub py: (f64, f64),
}

impl Mapper {
    pub fn map(&self, x: f64, y: f64) -> Option<Pt> {
        let (tx, ty) = (self.x.frac(x), self.y.frac(y));
        if tx.is_finite() && ty.is_finite() {
            Some((
                self.px.0 + tx * (self.px.1 - self.px.0),
                self.py.0 + ty * (self.py.1 - self.py.0),
            ))
        } else {
            None
        }
    }

    pub fn map_x(&self, x: f64) -> Option<f64> {
        let t = self.x.frac(x);
        t.is_finite()
            .then_some(self.px.0 + t * (self.px.1 - self.px.0))
    }

    pub fn map_y(&self, y: f64) -> Option<f64> {
        let t = self.y.frac(y);
        t.is_finite()
            .then_some(self.py.0 + t * (self.py.1 - self.py.0))
    }

    pub fn rect(&self) -> Rect {
        Rect {
            left: self.px.0.min(self.px.1),
            right: self.px.0.max(self.px.1),
            top: self.py.0.min(self.py.1),
            bottom: self.py.0.max(self.py.1),
        }
    }
}

/// Maps a series to pixel polylines, breaking at points that cannot be shown.
pub(crate) fn to_polylines(m: &Mapper, xs: &[f64], ys: &[f64]) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    for (&x, &y) in xs.iter().zip(ys) {
        match m.map(x, y) {
            Some(p) => cur.push(p),
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Min/max decimation: within each run of consecutive points falling in the same pixel
/// column, keeps the first, lowest, highest and last points, in their original order.
/// What is drawn is unchanged to the pixel; the point count becomes at most four per column.
pub(crate) fn decimate(points: &[Pt]) -> Vec<Pt> {
    if points.len() < 8 {
        return points.to_vec();
    }
    let mut out = Vec::with_capacity(points.len().min(8192));
    let mut i = 0;
    while i < points.len() {
        let col = points[i].0.floor();
        let start = i;
        let (mut imin, mut imax) = (i, i);
        i += 1;
        while i < points.len() && points[i].0.floor() == col {
            if points[i].1 < points[imin].1 {
                imin = i;
            }
            if points[i].1 > points[imax].1 {
                imax = i;
            }
            i += 1;
        }
        let end = i - 1;
        let mut keep = [start, imin, imax, end];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(points[k]);
                last = k;
            }
        }
    }
    out
}

/// Clips a segment to a rectangle (Liang-Barsky); `None` when it lies outside.
pub(crate) fn clip_segment(a: Pt, b: Pt, r: &Rect) -> Option<(Pt, Pt)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - r.left),
        (dx, r.right - a.0),
        (-dy, a.1 - r.top),
        (dy, r.bottom - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Clips a polyline to a rectangle, splitting it where it leaves and re-enters.
pub(crate) fn clip_polyline(points: &[Pt], r: &Rect) -> Vec<Vec<Pt>> {
    let mut out: Vec<Vec<Pt>> = Vec::new();
    if points.len() == 1 {
        if r.contains(points[0]) {
            out.push(points.to_vec());
        }
        return out;
    }
    let mut cur: Vec<Pt> = Vec::new();
    for w in points.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((a, b)) => {
                let joined = cur.last().is_some_and(|&l| l == a);
                if !joined {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Cuts a polyline into the "on" pieces of a repeating dash pattern (alternating on and off
/// lengths in pixels).
pub(crate) fn dash(points: &[Pt], pattern: &[f64]) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    if points.len() < 2 || pattern.is_empty() || pattern.iter().any(|&l| l <= 0.0) {
        if points.len() > 1 {
            out.push(points.to_vec());
        }
        return out;
    }
    let mut idx = 0usize;
    let mut left = pattern[0];
    let mut cur: Vec<Pt> = vec![points[0]];
    for w in points.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        loop {
            let d = (b.0 - a.0).hypot(b.1 - a.1);
            if d <= left {
                left -= d;
                if idx % 2 == 0 {
                    cur.push(b);
                }
                break;
            }
            let t = left / d;
            let p = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            if idx % 2 == 0 {
                cur.push(p);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![p];
            }
            a = p;
            idx = (idx + 1) % pattern.len();
            left = pattern[idx];
            if out.len() > 200_000 {
                return out;
            }
        }
    }
    if idx % 2 == 0 && cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Rounds to integer pixels, dropping consecutive duplicates.
pub(crate) fn to_pixels(points: &[Pt]) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(points.len());
    for &(x, y) in points {
        let p = (x.round() as i32, y.round() as i32);
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    out
}

/// Length of the parts of a polyline inside a rectangle (used to place legends).
pub(crate) fn covered_length(points: &[Pt], r: &Rect) -> f64 {
    if points.len() == 1 {
        return if r.contains(points[0]) { 1.0 } else { 0.0 };
    }
    points
        .windows(2)
        .filter_map(|w| clip_segment(w[0], w[1], r))
        .map(|(a, b)| (b.0 - a.0).hypot(b.1 - a.1).max(1.0))
        .sum()
}

/// The outline and diagonals of a rectangle, as polylines, so that a text box counts as
/// occupied space when a legend is placed.
pub(crate) fn rect_marks(r: &Rect) -> Vec<Vec<Pt>> {
    let (a, b, c, d) = (
        (r.left, r.top),
        (r.right, r.top),
        (r.right, r.bottom),
        (r.left, r.bottom),
    );
    vec![vec![a, b, c, d, a], vec![a, c], vec![b, d]]
}

/// Chooses where a `w` x `h` box goes inside `area` (inset by `inset`): the top-right
/// corner unless another place hides clearly less, as measured by `cover`.
pub(crate) fn place_box(
    area: &Rect,
    w: f64,
    h: f64,
    inset: f64,
    cover: impl Fn(&Rect) -> f64,
) -> Rect {
    let (l, r) = (area.left + inset, area.right - inset - w);
    let (t, b) = (area.top + inset, area.bottom - inset - h);
    let mid = |f: f64| t + (b - t) * f;
    let cx = (l + r) / 2.0;
    let spots = [
        (r, t),
        (l, t),
        (r, b),
        (l, b),
        (r, mid(0.5)),
        (l, mid(0.5)),
        (r, mid(0.25)),
        (l, mid(0.25)),
        (r, mid(0.75)),
        (l, mid(0.75)),
        (cx, t),
        (cx, b),
    ];
    let mut best: Option<(f64, Rect)> = None;
    for (x, y) in spots {
        let cand = Rect {
            left: x,
            top: y,
            right: x + w,
            bottom: y + h,
        };
        let c = cover(&cand);
        match best {
            Some((bc, _)) if c >= bc * 0.8 - 1.0 => {}
            _ => best = Some((c, cand)),
        }
    }
    best.map(|b| b.1).unwrap_or(Rect {
        left: l,
        top: t,
        right: l + w,
        bottom: t + h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect() -> Rect {
        Rect {
            left: 0.0,
            top: 0.0,
            right: 100.0,
            bottom: 100.0,
        }
    }

    #[test]
    fn decimation_keeps_extremes() {
        let pts: Vec<Pt> = (0..10_000)
            .map(|i| (i as f64 / 100.0, ((i * 7919) % 101) as f64))
            .collect();
        let d = decimate(&pts);
        assert!(d.len() <= 4 * 101, "{}", d.len());
        assert!(d.iter().any(|p| p.1 == 0.0));
        assert!(d.iter().any(|p| p.1 == 100.0));
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
    }

    #[test]
    fn clipping_splits() {
        let pts = vec![(-10.0, 50.0), (50.0, 50.0), (50.0, 150.0), (60.0, 50.0)];
        let parts = clip_polyline(&pts, &rect());
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0], vec![(0.0, 50.0), (50.0, 50.0), (50.0, 100.0)]);
        assert!(clip_segment((-5.0, -5.0), (-1.0, 200.0), &rect()).is_none());
    }

    #[test]
    fn dashes_alternate() {
        let pts = vec![(0.0, 0.0), (100.0, 0.0)];
        let d = dash(&pts, &[10.0, 10.0]);
        assert_eq!(d.len(), 5);
        assert_eq!(d[1], vec![(20.0, 0.0), (30.0, 0.0)]);
    }
}

//! Figures for the auxiliary-layer consensus simulations.
//!
//! The crate draws plain data, with no knowledge of the simulator:
//!
//! * [`Figure`]: one or more [`Panel`]s stacked vertically over a shared x axis, each with
//!   [`Series`] (lines, markers or event stems), [`RefLine`]s, an optional logarithmic axis
//!   and an optional right-hand axis; written by [`save`] as PNG and SVG, or returned by
//!   [`to_svg_string`] for inlining in a report.
//! * [`PlaneScene`]: robots on concentric circles with their paths and start and end
//!   headings ([`save_plane`], [`plane_svg_string`]), and [`save_animation`] for an animated
//!   GIF of [`Frame`]s.
//!
//! Text is rendered with an embedded copy of DejaVu Sans, so no system font or library is
//! needed. Long series are decimated per pixel column before drawing; NaN and infinite
//! points are skipped, and constant data gets a padded range.
//!
//! ```no_run
//! use auxlayer_plot::{save, Figure, Panel, Series, Style};
//! let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
//! let x: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
//! let fig = Figure::new("Follower states", "time t [s]").panel(
//!     Panel::new("state x [-]")
//!         .series(Series::line("x1", t.clone(), x.clone()))
//!         .series(Series::line("x2", t, x).style(Style::Dashed))
//!         .hline(0.0, "leader x0"),
//! );
//! let files = save(&fig, std::path::Path::new("out/states")).unwrap();
//! assert_eq!(files.len(), 2);
//! ```
#![warn(missing_docs)]

mod arrow;
mod axis;
mod bounds;
mod error;
mod figure;
mod geom;
mod gifenc;
mod layout;
mod legend;
mod model;
mod paint;
mod plane;
mod plane_labels;
mod series;
mod style;
mod text;

pub use auxlayer_core::number::{ascii_exponents, number};
pub use bounds::PanelBounds;
pub use error::PlotError;
pub use layout::{FigureLayout, PanelLayout, PixelBox, SeriesLook, TextBox};
pub use model::{Figure, Legend, Marker, Panel, RefLine, Series, Style, DEFAULT_WIDTH, MAX_SIDE};
pub use paint::PALETTE;
pub use plane::{Frame, PlaneScene, Pose, DEFAULT_PLANE_SIZE};
pub use style::{DISTINCT_LINES, MAX_MARKERS};

use plotters::prelude::*;
use plotters::style::register_font;
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use text::Crisp;

/// DejaVu Sans (see `assets/fonts/LICENSE-DejaVu.txt`).
pub(crate) static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font under the family names plotters asks for, once.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        ["sans-serif", "serif", "monospace"]
            .iter()
            .all(|family| register_font(family, FontStyle::Normal, FONT).is_ok())
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// `stem` with `.ext` appended (a dot already in the stem is kept).
fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn ensure_parent(path: &Path) -> Result<(), PlotError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
                path: dir.to_path_buf(),
                source,
            })
        }
        _ => Ok(()),
    }
}

fn write_svg(path: &Path, svg: &str) -> Result<(), PlotError> {
    std::fs::write(path, svg).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn png_of<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), PlotError>
where
    F: FnOnce(&DrawingArea<Crisp<BitMapBackend<'_>>, plotters::coord::Shift>) -> paint::DrawResult,
{
    ensure_parent(path)?;
    let root = Crisp(BitMapBackend::new(path, size)).into_drawing_area();
    draw(&root).map_err(|e| PlotError::render(path.display().to_string(), e))
}

fn svg_of<F>(size: (u32, u32), draw: F) -> Result<String, PlotError>
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> paint::DrawResult,
{
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        draw(&root).map_err(|e| PlotError::render("SVG string", e))?;
    }
    Ok(out)
}

/// Writes `stem.png` and `stem.svg` (creating the folder if needed) and returns both paths.
pub fn save(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    fig.validate()?;
    let png = with_ext(stem, "png");
    let svg = with_ext(stem, "svg");
    png_of(&png, fig.pixel_size(), |root| {
        figure::render(root, fig).map(drop)
    })?;
    let text = svg_of(fig.pixel_size(), |root| figure::render(root, fig).map(drop))?;
    write_svg(&svg, &text)?;
    Ok(vec![png, svg])
}

/// Renders the figure as an SVG document, e.g. to inline it in an HTML report.
pub fn to_svg_string(fig: &Figure) -> Result<String, PlotError> {
    ensure_font()?;
    fig.validate()?;
    svg_of(fig.pixel_size(), |root| figure::render(root, fig).map(drop))
}

/// Where the figure's PNG puts each text (a caption set in lines as one text, in the box
/// its lines fill), and per panel its plot area, caption, legend,
/// reference labels, data and stems (see [`FigureLayout`]), drawn in memory.
pub fn layout(fig: &Figure) -> Result<FigureLayout, PlotError> {
    ensure_font()?;
    fig.validate()?;
    let (w, h) = fig.pixel_size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    let texts = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let panels = {
        let backend = layout::Record {
            inner: Crisp(BitMapBackend::with_buffer(&mut rgb, (w, h))),
            texts: texts.clone(),
        };
        let root = backend.into_drawing_area();
        figure::render(&root, fig).map_err(|e| PlotError::render("layout", e))?
    };
    let mut texts = texts.take();
    // A caption set in lines is one text: its lines, drawn one by one, are reported as
    // the caption with the box they fill together.
    for (panel, drawn) in fig.panels.iter().zip(&panels) {
        if let (Some(caption), Some(area)) = (&panel.title, drawn.title) {
            let inside = |t: &TextBox| {
                let a = &t.area;
                // (The measured boxes of a line may round a pixel or two apart.)
                a.left >= area.left - 2.0
                    && a.right <= area.right + 2.0
                    && a.top >= area.top - 2.0
                    && a.bottom <= area.bottom + 2.0
                    && caption.contains(t.text.as_str())
            };
            let lines = texts.iter().filter(|t| inside(t)).count();
            if lines > 1 {
                let at = texts.iter().position(&inside).unwrap_or(texts.len());
                texts.retain(|t| !inside(t));
                texts.insert(
                    at.min(texts.len()),
                    TextBox {
                        text: caption.clone(),
                        area,
                    },
                );
            }
        }
    }
    Ok(FigureLayout { texts, panels })
}

/// The axes of every panel as they are drawn, with the box the data spans on them, so
/// that a test can check that the data fills the plot (see [`PanelBounds::fill`]).
pub fn bounds(fig: &Figure) -> Vec<PanelBounds> {
    bounds::panel_bounds(fig)
}

/// Writes a plane view as `stem.png` and `stem.svg` and returns both paths.
///
/// Both axes have the same scale; start poses are hollow arrows, end poses filled ones.
pub fn save_plane(scene: &PlaneScene, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    let side = plane::plane_side(scene.size);
    model::check_size(side, side, 200, 200)?;
    let png = with_ext(stem, "png");
    let svg = with_ext(stem, "svg");
    png_of(&png, (side, side), |root| {
        plane::render_plane(root, scene).map(drop)
    })?;
    let text = svg_of((side, side), |root| {
        plane::render_plane(root, scene).map(drop)
    })?;
    write_svg(&svg, &text)?;
    Ok(vec![png, svg])
}

/// Renders a plane view as an SVG document.
pub fn plane_svg_string(scene: &PlaneScene) -> Result<String, PlotError> {
    ensure_font()?;
    let side = plane::plane_side(scene.size);
    model::check_size(side, side, 200, 200)?;
    svg_of((side, side), |root| {
        plane::render_plane(root, scene).map(drop)
    })
}

/// Where a plane view puts its plot area, legend and drawn paths and arrows (see
/// [`PanelLayout`]; its ref labels and stems are left empty), drawn in memory.
pub fn plane_layout(scene: &PlaneScene) -> Result<PanelLayout, PlotError> {
    ensure_font()?;
    let side = plane::plane_side(scene.size);
    model::check_size(side, side, 200, 200)?;
    let mut rgb = vec![0u8; side as usize * side as usize * 3];
    let root = Crisp(BitMapBackend::with_buffer(&mut rgb, (side, side))).into_drawing_area();
    plane::render_plane(&root, scene).map_err(|e| PlotError::render("plane layout", e))
}

/// Writes an animated GIF (looping) of robots on the circles, one picture per frame, with
/// the time written as `t = 12.34 s` and each robot drawn as an arrow with a short trail.
///
/// From `scene` it takes the circles, the labels, the rays, the unit and the size (0 means
/// [`DEFAULT_PLANE_SIZE`]); its title, paths and poses are not used. The delay is stored
/// in hundredths of a second, as GIF requires.
pub fn save_animation(
    scene: &PlaneScene,
    frames: &[Frame],
    path: &Path,
    frame_delay_ms: u32,
) -> Result<PathBuf, PlotError> {
    ensure_font()?;
    let side = plane::plane_side(scene.size);
    model::check_size(side, side, 200, 200)?;
    if frames.is_empty() {
        return Err(PlotError::NoFrames {
            path: path.to_path_buf(),
        });
    }
    ensure_parent(path)?;
    let anim = plane::Animation::new(scene, frames);
    let target = || path.display().to_string();
    let file = std::fs::File::create(path).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let quant = gifenc::Quantizer::new();
    let dim = (side as u16, side as u16);
    let mut out = gifenc::GifWriter::new(
        std::io::BufWriter::new(file),
        dim,
        quant.palette(),
        frame_delay_ms,
    )
    .map_err(|e| PlotError::render(target(), e))?;
    let mut rgb = vec![0u8; side as usize * side as usize * 3];
    for k in 0..frames.len() {
        {
            let root =
                Crisp(BitMapBackend::with_buffer(&mut rgb, (side, side))).into_drawing_area();
            anim.render(&root, k)
                .map_err(|e| PlotError::render(target(), e))?;
        }
        out.frame(quant.indices(&rgb))
            .map_err(|e| PlotError::render(target(), e))?;
    }
    out.finish()
        .and_then(|mut w| w.flush())
        .map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(path.to_path_buf())
}

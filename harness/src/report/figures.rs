//! SVG figures for the wetcell validation reports.
//!
//! Two kinds of figure are drawn, both returned as an SVG document in a
//! `String`:
//!
//! * [`xy_figure`]: an x–y plot with points (optionally with vertical error
//!   bars), solid and dashed lines, horizontal tolerance bands, a legend and
//!   optional logarithmic axes. It redraws the study's figure 1 (bridge force
//!   against separation), figures 2a/2b (bulk cohesion `c` against
//!   `V_b^(1/3)` and `S_c`), 4a/4b (torque likewise), 5 (`T` and `T_macro`
//!   against `S_c`) and the nightly trend of a coefficient with its
//!   tolerance band.
//! * [`rz_map`]: a heat map of a scalar field (strain rate, pressure, ...) on
//!   an (r, z) grid with a colour bar and optional overlay markers (the
//!   shear-band centre, for instance).
//!
//! Text is emitted as SVG `<text>` elements with the generic
//! `font-family="sans-serif"`; the viewer picks the font. No font file is
//! read and no system font or fontconfig is needed to build or render:
//! `plotters` is used without any font backend (no `ttf`, no `ab_glyph`),
//! and its built-in text-size estimate (about 0.56 x font size per byte of
//! text) is only used for layout, so legend boxes and label areas are sized
//! approximately.
//!
//! Output is deterministic: the same input gives the same bytes.
//! Non-finite input values are skipped, never drawn, and each skip is
//! reported in [`Rendered::warnings`] and as an XML comment at the top of
//! the SVG.

#![warn(missing_docs)]

use std::fmt;
use std::path::{Path, PathBuf};

use plotters::coord::combinators::{BindKeyPoints, LogCoord, WithKeyPoints};
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// Errors from drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The input cannot be drawn (bad grid, bad axis range, zero size, ...).
    #[error("invalid figure input: {0}")]
    InvalidInput(String),
    /// The plotting library failed while drawing.
    #[error("figure rendering failed: {0}")]
    Render(String),
    /// Writing the SVG file failed.
    #[error("cannot write figure {}: {source}", path.display())]
    Io {
        /// The file that could not be written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

fn render_err<E: fmt::Display>(e: E) -> FigureError {
    FigureError::Render(e.to_string())
}

fn invalid(msg: impl Into<String>) -> FigureError {
    FigureError::InvalidInput(msg.into())
}

/// An SVG document together with the warnings raised while drawing it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rendered {
    /// The SVG document.
    pub svg: String,
    /// Human-readable notes about input that was not drawn (non-finite
    /// values, values outside a given axis range, non-positive values on a
    /// logarithmic axis, ...). Empty when everything was drawn.
    pub warnings: Vec<String>,
}

/// Where the legend box is placed inside the plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// Top left corner (the default; the study's trends rise to the right).
    #[default]
    UpperLeft,
    /// Top right corner.
    UpperRight,
    /// Bottom left corner.
    LowerLeft,
    /// Bottom right corner.
    LowerRight,
    /// No legend.
    Hidden,
}

impl LegendPosition {
    fn to_plotters(self) -> Option<SeriesLabelPosition> {
        match self {
            LegendPosition::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
            LegendPosition::UpperRight => Some(SeriesLabelPosition::UpperRight),
            LegendPosition::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
            LegendPosition::LowerRight => Some(SeriesLabelPosition::LowerRight),
            LegendPosition::Hidden => None,
        }
    }
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeriesKind {
    /// Markers at each point; the marker shape cycles with the colour index
    /// (circle, square, triangle, diamond) so series stay distinguishable in
    /// grey print.
    Points,
    /// A solid line through the points, in the order given.
    Line,
    /// A dashed line through the points, in the order given (used for the
    /// paper's fitted curves, drawn dotted in the study).
    DashedLine,
    /// A horizontal tolerance band between `lo` and `hi`: a lightly shaded
    /// area bounded by two dashed lines. It spans the x extent of the
    /// series' points (only their x values are used), or the whole x axis
    /// when the series has no finite point.
    Band {
        /// Lower edge of the band (y value).
        lo: f64,
        /// Upper edge of the band (y value).
        hi: f64,
    },
}

/// One data point: `(x, y, y_err)`. When `y_err` is `Some(e)` a vertical
/// error bar from `y - e` to `y + e` is drawn, whatever the series kind
/// (except [`SeriesKind::Band`], which ignores y).
pub type Point = (f64, f64, Option<f64>);

/// A named set of points drawn in one style.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; an empty name leaves the series out of the legend.
    pub name: String,
    /// How the series is drawn.
    pub kind: SeriesKind,
    /// The data, `(x, y, y_err)`.
    pub points: Vec<Point>,
    /// Index into the fixed palette (see [`palette`]); taken modulo its
    /// length. Index 0 is black, meant for the paper's reference curves.
    pub colour: usize,
}

impl Series {
    /// Markers with optional error bars.
    pub fn points(name: impl Into<String>, colour: usize, points: Vec<Point>) -> Self {
        Series {
            name: name.into(),
            kind: SeriesKind::Points,
            points,
            colour,
        }
    }

    /// A solid line through `(x, y)` pairs.
    pub fn line(name: impl Into<String>, colour: usize, xy: &[(f64, f64)]) -> Self {
        Series {
            name: name.into(),
            kind: SeriesKind::Line,
            points: xy.iter().map(|&(x, y)| (x, y, None)).collect(),
            colour,
        }
    }

    /// A dashed line through `(x, y)` pairs.
    pub fn dashed_line(name: impl Into<String>, colour: usize, xy: &[(f64, f64)]) -> Self {
        Series {
            name: name.into(),
            kind: SeriesKind::DashedLine,
            points: xy.iter().map(|&(x, y)| (x, y, None)).collect(),
            colour,
        }
    }

    /// A horizontal band from `lo` to `hi`; `x_extent` gives its x span, or
    /// `None` for the whole x axis.
    pub fn band(
        name: impl Into<String>,
        colour: usize,
        lo: f64,
        hi: f64,
        x_extent: Option<(f64, f64)>,
    ) -> Self {
        Series {
            name: name.into(),
            kind: SeriesKind::Band { lo, hi },
            points: x_extent
                .map(|(a, b)| vec![(a, 0.0, None), (b, 0.0, None)])
                .unwrap_or_default(),
            colour,
        }
    }
}

/// An x–y figure; build it with `XyFigure { title: ..., ..Default::default() }`.
#[derive(Debug, Clone, PartialEq)]
pub struct XyFigure {
    /// Title above the plot.
    pub title: String,
    /// X axis label, with its unit, e.g. `"V_b^(1/3) (m)"`.
    pub x_label: String,
    /// Y axis label, with its unit, e.g. `"c (Pa)"`.
    pub y_label: String,
    /// Logarithmic x axis (non-positive x values are then skipped).
    pub x_log: bool,
    /// Logarithmic y axis (non-positive y values are then skipped).
    pub y_log: bool,
    /// Fixed x range `(min, max)`; `None` fits the data with a 5 % margin.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range `(min, max)`; `None` fits the data (error bars and
    /// bands included) with a 5 % margin.
    pub y_range: Option<(f64, f64)>,
    /// The series, drawn in layers: bands, then lines, then error bars and
    /// markers. The legend lists them in this order.
    pub series: Vec<Series>,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Width and height in pixels.
    pub size: (u32, u32),
}

impl Default for XyFigure {
    fn default() -> Self {
        XyFigure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_log: false,
            y_log: false,
            x_range: None,
            y_range: None,
            series: Vec::new(),
            legend: LegendPosition::default(),
            size: (800, 560),
        }
    }
}

/// A set of overlay markers on an [`RzMap`] (e.g. the shear-band centre).
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Legend text; empty leaves it out of the legend.
    pub name: String,
    /// Marker positions `(r, z)`.
    pub points: Vec<(f64, f64)>,
}

/// A scalar field on an (r, z) grid.
#[derive(Debug, Clone, PartialEq)]
pub struct RzMap {
    /// Title above the map.
    pub title: String,
    /// Horizontal axis label with unit, default `"r (m)"`.
    pub r_label: String,
    /// Vertical axis label with unit, default `"z (m)"`.
    pub z_label: String,
    /// Cell edges in r, strictly increasing, `nr + 1` values.
    pub r_edges: Vec<f64>,
    /// Cell edges in z, strictly increasing, `nz + 1` values.
    pub z_edges: Vec<f64>,
    /// `values[iz][ir]`, `nz` rows of `nr` values; NaN marks an empty cell
    /// (left blank). Infinite values are treated as empty and warned about.
    pub values: Vec<Vec<f64>>,
    /// What the colour shows, e.g. `"strain rate"`.
    pub colour_label: String,
    /// Its unit, e.g. `"1/s"`; shown as `label (unit)`; may be empty.
    pub colour_unit: String,
    /// Logarithmic colour scale (non-positive values are then empty).
    pub log_colour: bool,
    /// Fixed colour range `(min, max)`; values outside are clamped to the
    /// end colours. `None` uses the finite data's min and max.
    pub value_range: Option<(f64, f64)>,
    /// Overlay marker sets, drawn white with a black outline; the marker
    /// shape cycles with the overlay's index.
    pub overlays: Vec<Overlay>,
    /// Legend placement for named overlays.
    pub legend: LegendPosition,
    /// Width and height in pixels (colour bar included).
    pub size: (u32, u32),
}

impl Default for RzMap {
    fn default() -> Self {
        RzMap {
            title: String::new(),
            r_label: "r (m)".to_string(),
            z_label: "z (m)".to_string(),
            r_edges: Vec::new(),
            z_edges: Vec::new(),
            values: Vec::new(),
            colour_label: String::new(),
            colour_unit: String::new(),
            log_colour: false,
            value_range: None,
            overlays: Vec::new(),
            legend: LegendPosition::UpperRight,
            size: (860, 520),
        }
    }
}

/// The series palette (Okabe–Ito, colour-blind safe, yellow left out):
/// black, blue, vermillion, bluish green, reddish purple, orange, sky blue,
/// grey. `index` is taken modulo 8.
pub fn palette(index: usize) -> (u8, u8, u8) {
    const P: [(u8, u8, u8); 8] = [
        (0, 0, 0),
        (0, 114, 178),
        (213, 94, 0),
        (0, 158, 115),
        (204, 121, 167),
        (230, 159, 0),
        (86, 180, 233),
        (120, 120, 120),
    ];
    P[index % P.len()]
}

fn palette_rgb(index: usize) -> RGBColor {
    let (r, g, b) = palette(index);
    RGBColor(r, g, b)
}

/// Viridis colour map, `t` in `[0, 1]` (clamped), linear between 11 stops.
fn viridis(t: f64) -> RGBColor {
    const V: [(f64, f64, f64); 11] = [
        (0.267004, 0.004874, 0.329415),
        (0.282623, 0.140926, 0.457517),
        (0.253935, 0.265254, 0.529983),
        (0.206756, 0.371758, 0.553117),
        (0.163625, 0.471133, 0.558148),
        (0.127568, 0.566949, 0.550556),
        (0.134692, 0.658636, 0.517649),
        (0.266941, 0.748751, 0.440573),
        (0.477504, 0.821444, 0.318195),
        (0.741388, 0.873449, 0.149561),
        (0.993248, 0.906157, 0.143936),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (V.len() - 1) as f64;
    let i = (s.floor() as usize).min(V.len() - 2);
    let f = s - i as f64;
    let mix = |a: f64, b: f64| ((a + (b - a) * f) * 255.0).round().clamp(0.0, 255.0) as u8;
    let (a, b) = (V[i], V[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

// ---------------------------------------------------------------------------
// Small numeric helpers.

/// Axis scale: the values plotters is given are data values, but margins,
/// clipping and colour interpolation happen in "display" space (log10 for a
/// logarithmic axis).
#[derive(Debug, Clone, Copy)]
struct Scale {
    log: bool,
}

impl Scale {
    fn fwd(self, v: f64) -> f64 {
        if self.log {
            v.log10()
        } else {
            v
        }
    }
    fn inv(self, t: f64) -> f64 {
        if self.log {
            10f64.powf(t)
        } else {
            t
        }
    }
    fn usable(self, v: f64) -> bool {
        v.is_finite() && (!self.log || v > 0.0)
    }
}

/// Tick label text: up to 6 significant digits, trailing zeros trimmed,
/// scientific notation outside `[1e-3, 1e5)`. Values within `zero_tol` of
/// zero print as `0` (hides float noise like 5.5e-17).
fn format_tick(v: f64, zero_tol: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs();
    if a == 0.0 || a <= zero_tol {
        return "0".to_string();
    }
    fn trim(s: &str) -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    }
    if (1e-3..1e5).contains(&a) {
        let mag = a.log10().floor() as i32;
        let decimals = (5 - mag).clamp(0, 9) as usize;
        trim(&format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim(m)),
            None => s,
        }
    }
}

/// Checks a range (given or computed): finite, increasing, positive on a
/// log axis, and with a span that is finite and not lost in rounding, so
/// that tick generation stays bounded.
fn check_range(name: &str, r: (f64, f64), scale: Scale) -> Result<(f64, f64), FigureError> {
    let (lo, hi) = r;
    if !lo.is_finite() || !hi.is_finite() || lo >= hi {
        return Err(invalid(format!(
            "{name} range ({lo:?}, {hi:?}) must be finite with min < max"
        )));
    }
    if scale.log && lo <= 0.0 {
        return Err(invalid(format!(
            "{name} range ({lo:?}, {hi:?}) must be positive on a logarithmic axis"
        )));
    }
    let (a, b) = (scale.fwd(lo), scale.fwd(hi));
    let span = b - a;
    if !span.is_finite() || span <= 1e-12 * a.abs().max(b.abs()) {
        return Err(invalid(format!(
            "{name} range ({lo:?}, {hi:?}) is too wide or too narrow to draw"
        )));
    }
    Ok((lo, hi))
}

/// Range from data values (already filtered for the scale) with a 5 %
/// margin in display space; `None` when there is no value.
fn auto_range(values: &[f64], scale: Scale) -> Option<(f64, f64)> {
    let mut it = values.iter().map(|&v| scale.fwd(v));
    let first = it.next()?;
    let (lo, hi) = it.fold((first, first), |(a, b), v| (a.min(v), b.max(v)));
    let (plo, phi) = if hi - lo > 1e-9 * lo.abs().max(hi.abs()) {
        let m = 0.05 * (hi - lo);
        (lo - m, hi + m)
    } else if scale.log {
        (lo - 0.5, hi + 0.5)
    } else {
        let m = if lo != 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - m, hi + m)
    };
    // Fall back to the bare data range where the margin would overflow
    // (or underflow to zero on a log axis).
    let (a, b) = (scale.inv(plo), scale.inv(phi));
    if (phi - plo).is_finite() && scale.usable(a) && scale.usable(b) {
        Some((a, b))
    } else {
        Some((scale.inv(lo), scale.inv(hi)))
    }
}

/// Display-space rectangle for clipping.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Bounds {
    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// Liang–Barsky clipping of one segment; endpoints inside are returned
/// bit-for-bit unchanged so that pieces can be joined again.
fn clip_segment(p: (f64, f64), q: (f64, f64), b: &Bounds) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (pk, qk) in [
        (-dx, p.0 - b.x0),
        (dx, b.x1 - p.0),
        (-dy, p.1 - b.y0),
        (dy, b.y1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let r = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            (p.0 + t * dx, p.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Clips a display-space polyline into the visible pieces (each >= 2 points).
fn clip_polyline(run: &[(f64, f64)], b: &Bounds) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in run.windows(2) {
        match clip_segment(w[0], w[1], b) {
            Some((a, c)) => {
                if cur.last() == Some(&a) {
                    cur.push(c);
                } else {
                    if cur.len() >= 2 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur = vec![a, c];
                }
            }
            None => {
                if cur.len() >= 2 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Inserts the warnings as an XML comment right after the `<svg ...>` tag.
fn embed_warnings(svg: String, warnings: &[String]) -> String {
    if warnings.is_empty() {
        return svg;
    }
    let Some(start) = svg.find("<svg") else {
        return svg;
    };
    let Some(end) = svg[start..].find('>').map(|e| start + e + 1) else {
        return svg;
    };
    let mut note = String::from("\n<!-- wetcell figure warnings:\n");
    for w in warnings {
        note.push_str("  ");
        note.push_str(&w.replace("--", "- -"));
        note.push('\n');
    }
    note.push_str("-->");
    let mut out = String::with_capacity(svg.len() + note.len());
    out.push_str(&svg[..end]);
    out.push_str(&note);
    out.push_str(&svg[end..]);
    out
}

fn check_size(size: (u32, u32), min: (u32, u32)) -> Result<(), FigureError> {
    if size.0 < min.0 || size.1 < min.1 || size.0 > 20_000 || size.1 > 20_000 {
        return Err(invalid(format!(
            "figure size {}x{} must be between {}x{} and 20000x20000 pixels",
            size.0, size.1, min.0, min.1
        )));
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Markers (shared by data points, legends and overlays).

const FONT: &str = "sans-serif";
const TITLE_SIZE: u32 = 24;
const DESC_SIZE: u32 = 18;
const LABEL_SIZE: u32 = 15;

/// What a [`Glyph`] draws, in pixels around its anchor.
#[derive(Debug, Clone, Copy)]
enum GlyphKind {
    /// Marker of `shape % 4` (circle, square, triangle, diamond), radius
    /// `r`, filled with `fill` and outlined with `stroke`.
    Marker {
        shape: usize,
        r: i32,
        fill: RGBColor,
        stroke: RGBColor,
    },
    /// Legend sample of a solid line, starting at the anchor.
    Line(RGBColor),
    /// Legend sample of a dashed line, starting at the anchor.
    Dashed(RGBColor),
    /// Legend sample of a band, starting at the anchor.
    Band(RGBColor),
}

/// A small pixel-sized element anchored at one coordinate (data markers,
/// legend samples). Implemented directly on the backend so that it carries
/// no lifetime (plotters' `DynElement` would force the backend to be
/// `'static`).
#[derive(Debug, Clone, Copy)]
struct Glyph<C> {
    at: [C; 1],
    kind: GlyphKind,
}

fn marker<C>(at: C, shape: usize, r: i32, fill: RGBColor, stroke: RGBColor) -> Glyph<C> {
    Glyph {
        at: [at],
        kind: GlyphKind::Marker {
            shape,
            r,
            fill,
            stroke,
        },
    }
}

impl<'b, C> PointCollection<'b, C> for &'b Glyph<C> {
    type Point = &'b C;
    type IntoIter = &'b [C; 1];
    fn point_iter(self) -> &'b [C; 1] {
        &self.at
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for Glyph<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        b: &mut DB,
        _parent_dim: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let poly = |b: &mut DB,
                    pts: &[(i32, i32)],
                    fill: RGBColor,
                    stroke: RGBColor|
         -> Result<(), DrawingErrorKind<DB::ErrorType>> {
            let abs: Vec<BackendCoord> = pts.iter().map(|&(dx, dy)| (x + dx, y + dy)).collect();
            b.fill_polygon(abs.iter().copied(), &fill.filled())?;
            b.draw_path(
                abs.iter().copied().chain(std::iter::once(abs[0])),
                &stroke.stroke_width(1),
            )
        };
        match self.kind {
            GlyphKind::Marker {
                shape,
                r,
                fill,
                stroke,
            } => match shape % 4 {
                0 => {
                    let ru = r.max(1) as u32;
                    b.draw_circle((x, y), ru, &fill.filled(), true)?;
                    b.draw_circle((x, y), ru, &stroke.stroke_width(1), false)
                }
                1 => poly(b, &[(-r, -r), (r, -r), (r, r), (-r, r)], fill, stroke),
                2 => {
                    let h = r + 1;
                    poly(b, &[(0, -h), (h, h - 1), (-h, h - 1)], fill, stroke)
                }
                _ => {
                    let h = r + 1;
                    poly(b, &[(0, -h), (h, 0), (0, h), (-h, 0)], fill, stroke)
                }
            },
            GlyphKind::Line(c) => b.draw_line((x, y), (x + 24, y), &c.stroke_width(2)),
            GlyphKind::Dashed(c) => {
                b.draw_line((x, y), (x + 9, y), &c.stroke_width(2))?;
                b.draw_line((x + 15, y), (x + 24, y), &c.stroke_width(2))
            }
            GlyphKind::Band(c) => {
                b.draw_rect((x, y - 6), (x + 24, y + 6), &c.mix(0.15).filled(), true)?;
                b.draw_line((x, y - 6), (x + 24, y - 6), &c.stroke_width(1))?;
                b.draw_line((x, y + 6), (x + 24, y + 6), &c.stroke_width(1))
            }
        }
    }
}

// ---------------------------------------------------------------------------
// x–y figure.

/// A series after filtering and clipping, in data coordinates.
struct PreparedSeries {
    name: String,
    kind: SeriesKind,
    colour: usize,
    /// Visible markers with their (clamped) error-bar ends and whether each
    /// end is the true end (a cap is drawn) or clamped to the axis.
    marks: Vec<Mark>,
    /// Visible line pieces.
    pieces: Vec<Vec<(f64, f64)>>,
    /// Band rectangle `(x0, x1, lo, hi)`, clamped to the axes.
    band: Option<(f64, f64, f64, f64)>,
}

struct Mark {
    x: f64,
    y: f64,
    bar: Option<(f64, bool, f64, bool)>,
}

/// Draws an x–y figure and returns the SVG text.
///
/// Non-finite values are skipped; use [`xy_figure_with_warnings`] to get
/// the list of what was skipped (it is also embedded in the SVG as an XML
/// comment). Errors on an unusable axis range or figure size.
pub fn xy_figure(fig: &XyFigure) -> Result<String, FigureError> {
    xy_figure_with_warnings(fig).map(|r| r.svg)
}

/// Like [`xy_figure`], also returning the warnings.
pub fn xy_figure_with_warnings(fig: &XyFigure) -> Result<Rendered, FigureError> {
    check_size(fig.size, (200, 150))?;
    let sx = Scale { log: fig.x_log };
    let sy = Scale { log: fig.y_log };
    let mut warnings = Vec::new();

    // 1. Filter each series: runs of usable points (a skipped point breaks a
    //    line), error bars, band edges.
    struct Clean {
        runs: Vec<Vec<(f64, f64, Option<f64>)>>,
        band: Option<(f64, f64)>,
        band_x: Option<(f64, f64)>,
    }
    let mut cleaned = Vec::with_capacity(fig.series.len());
    let mut xs_all = Vec::new();
    let mut ys_all = Vec::new();
    for (si, s) in fig.series.iter().enumerate() {
        let label = if s.name.is_empty() {
            format!("series #{si}")
        } else {
            format!("series '{}'", s.name)
        };
        let mut runs: Vec<Vec<(f64, f64, Option<f64>)>> = vec![Vec::new()];
        let mut band = None;
        let mut band_x = None;
        let (mut bad_xy, mut bad_log, mut bad_err) = (0usize, 0usize, 0usize);
        if let SeriesKind::Band { lo, hi } = s.kind {
            if lo.is_finite() && hi.is_finite() {
                let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
                band = Some((lo, hi));
                for v in [lo, hi] {
                    if sy.usable(v) {
                        ys_all.push(v);
                    }
                }
            } else {
                warnings.push(format!(
                    "{label}: band edges ({lo}, {hi}) are not finite; band not drawn"
                ));
            }
            let xs: Vec<f64> = s
                .points
                .iter()
                .map(|p| p.0)
                .filter(|&x| {
                    let ok = sx.usable(x);
                    if !ok {
                        bad_xy += 1;
                    }
                    ok
                })
                .collect();
            if let (Some(a), Some(b)) = (
                xs.iter().copied().reduce(f64::min),
                xs.iter().copied().reduce(f64::max),
            ) {
                band_x = Some((a, b));
                xs_all.extend([a, b]);
            }
        } else {
            for &(x, y, e) in &s.points {
                if !x.is_finite() || !y.is_finite() {
                    bad_xy += 1;
                    runs.push(Vec::new());
                    continue;
                }
                if !sx.usable(x) || !sy.usable(y) {
                    bad_log += 1;
                    runs.push(Vec::new());
                    continue;
                }
                let e = match e {
                    Some(e) if e.is_finite() && e >= 0.0 => Some(e),
                    Some(_) => {
                        bad_err += 1;
                        None
                    }
                    None => None,
                };
                xs_all.push(x);
                ys_all.push(y);
                if let Some(e) = e {
                    for v in [y - e, y + e] {
                        if sy.usable(v) {
                            ys_all.push(v);
                        }
                    }
                }
                if let Some(r) = runs.last_mut() {
                    r.push((x, y, e));
                }
            }
        }
        runs.retain(|r| !r.is_empty());
        if bad_xy > 0 {
            warnings.push(format!(
                "{label}: {bad_xy} point(s) with non-finite x or y skipped"
            ));
        }
        if bad_log > 0 {
            warnings.push(format!(
                "{label}: {bad_log} point(s) with non-positive value on a logarithmic axis skipped"
            ));
        }
        if bad_err > 0 {
            warnings.push(format!(
                "{label}: {bad_err} error bar(s) that are negative or non-finite not drawn"
            ));
        }
        cleaned.push(Clean { runs, band, band_x });
    }

    // 2. Axis ranges.
    let default_range = |s: Scale| if s.log { (1.0, 10.0) } else { (0.0, 1.0) };
    let xr = match fig.x_range {
        Some(r) => check_range("x", r, sx)?,
        None => check_range(
            "x (from the data)",
            auto_range(&xs_all, sx).unwrap_or_else(|| {
                warnings.push("no finite x data; x axis range is a placeholder".to_string());
                default_range(sx)
            }),
            sx,
        )?,
    };
    let yr = match fig.y_range {
        Some(r) => check_range("y", r, sy)?,
        None => check_range(
            "y (from the data)",
            auto_range(&ys_all, sy).unwrap_or_else(|| {
                warnings.push("no finite y data; y axis range is a placeholder".to_string());
                default_range(sy)
            }),
            sy,
        )?,
    };
    let bounds = Bounds {
        x0: sx.fwd(xr.0),
        x1: sx.fwd(xr.1),
        y0: sy.fwd(yr.0),
        y1: sy.fwd(yr.1),
    };

    // 3. Clip to the ranges.
    let mut prepared = Vec::with_capacity(cleaned.len());
    for (s, c) in fig.series.iter().zip(cleaned) {
        let mut marks = Vec::new();
        let mut pieces = Vec::new();
        let mut outside = 0usize;
        for run in &c.runs {
            for &(x, y, e) in run {
                if !bounds.contains((sx.fwd(x), sy.fwd(y))) {
                    outside += 1;
                    continue;
                }
                let bar = e.map(|e| {
                    let lo = y - e;
                    let hi = y + e;
                    let lo_ok = sy.usable(lo) && lo >= yr.0;
                    let hi_ok = hi <= yr.1;
                    (
                        if lo_ok { lo } else { yr.0 },
                        lo_ok,
                        if hi_ok { hi } else { yr.1 },
                        hi_ok,
                    )
                });
                marks.push(Mark { x, y, bar });
            }
            if matches!(s.kind, SeriesKind::Line | SeriesKind::DashedLine) {
                let disp: Vec<(f64, f64)> =
                    run.iter().map(|p| (sx.fwd(p.0), sy.fwd(p.1))).collect();
                for piece in clip_polyline(&disp, &bounds) {
                    pieces.push(
                        piece
                            .into_iter()
                            .map(|(x, y)| (sx.inv(x), sy.inv(y)))
                            .collect(),
                    );
                }
            }
        }
        if outside > 0 && s.kind == SeriesKind::Points {
            warnings.push(format!(
                "series '{}': {outside} point(s) outside the axis range not drawn",
                s.name
            ));
        }
        if !matches!(s.kind, SeriesKind::Points) {
            marks.retain(|m| m.bar.is_some());
        }
        let band = c.band.and_then(|(lo, hi)| {
            let (x0, x1) = c.band_x.unwrap_or(xr);
            let (x0, x1) = (x0.max(xr.0), x1.min(xr.1));
            let lo = if sy.usable(lo) { lo.max(yr.0) } else { yr.0 };
            let hi = hi.min(yr.1);
            (x0 <= x1 && lo <= hi).then_some((x0, x1, lo, hi))
        });
        prepared.push(PreparedSeries {
            name: s.name.clone(),
            kind: s.kind,
            colour: s.colour,
            marks,
            pieces,
            band,
        });
    }

    // 4. Draw.
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        match (fig.x_log, fig.y_log) {
            (false, false) => draw_xy(&root, fig, &prepared, xr, yr, lin(xr), lin(yr))?,
            (true, false) => draw_xy(&root, fig, &prepared, xr, yr, log(xr), lin(yr))?,
            (false, true) => draw_xy(&root, fig, &prepared, xr, yr, lin(xr), log(yr))?,
            (true, true) => draw_xy(&root, fig, &prepared, xr, yr, log(xr), log(yr))?,
        }
        root.present().map_err(render_err)?;
    }
    Ok(Rendered {
        svg: embed_warnings(svg, &warnings),
        warnings,
    })
}

fn lin(r: (f64, f64)) -> RangedCoordf64 {
    (r.0..r.1).into()
}

/// A logarithmic axis with its own ticks: plotters' default log ticks are
/// powers of ten only, which leaves a range like 1..8 unlabelled.
fn log(r: (f64, f64)) -> WithKeyPoints<LogCoord<f64>> {
    let coord: LogCoord<f64> = (r.0..r.1).log_scale().into();
    let (bold, light) = log_ticks(r.0, r.1);
    coord.with_key_points(bold).with_light_points(light)
}

/// `m * 10^d`, parsed from its decimal text so that it is the double
/// nearest the decimal value (prints back as e.g. `2e-4`).
fn decimal(m: u32, d: i32) -> f64 {
    format!("{m}e{d}").parse().unwrap_or(f64::NAN)
}

/// Major and minor tick positions for a log axis over `[lo, hi]`
/// (`0 < lo < hi`): the densest of 1..9 (at most 8 labels), 1-2-5 or 1 per
/// decade (at most 10 labels), every k-th decade for very wide ranges, and plain linear
/// ticks when the range is too narrow for two of those.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let d0 = lo.log10().floor() as i32;
    let d1 = hi.log10().ceil() as i32;
    let within = |v: &f64| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12);
    let gen_ticks = |mults: &[u32], every: i32| -> Vec<f64> {
        (d0..=d1)
            .filter(|d| (d - d0) % every == 0)
            .flat_map(|d| mults.iter().map(move |&m| decimal(m, d)))
            .filter(within)
            .collect()
    };
    let all: [u32; 9] = [1, 2, 3, 4, 5, 6, 7, 8, 9];
    let light = if d1 - d0 <= 12 {
        gen_ticks(&all, 1)
    } else {
        gen_ticks(&[1], 1)
    };
    for (mults, max) in [(&all[..], 8), (&[1, 2, 5][..], 10), (&[1][..], 10)] {
        let t = gen_ticks(mults, 1);
        if t.len() <= max {
            if t.len() >= 2 {
                return (t, light);
            }
            break;
        }
    }
    if d1 - d0 > 10 {
        let every = (d1 - d0 + 8) / 9;
        return (gen_ticks(&[1], every), light);
    }
    // Narrow range: linear ticks with a 1-2-5 step.
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let step = mag
        * if norm < 1.5 {
            1.0
        } else if norm < 3.0 {
            2.0
        } else if norm < 7.0 {
            5.0
        } else {
            10.0
        };
    let k0 = (lo / step).ceil() as i64;
    let k1 = (hi / step).floor() as i64;
    ((k0..=k1).map(|k| k as f64 * step).collect(), Vec::new())
}

fn draw_xy<XS, YS>(
    root: &DrawingArea<SVGBackend<'_>, Shift>,
    fig: &XyFigure,
    series: &[PreparedSeries],
    xr: (f64, f64),
    yr: (f64, f64),
    xspec: XS,
    yspec: YS,
) -> Result<(), FigureError>
where
    XS: AsRangedCoord<Value = f64>,
    YS: AsRangedCoord<Value = f64>,
    XS::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    YS::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption(&fig.title, (FONT, TITLE_SIZE))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(84)
        .build_cartesian_2d(xspec, yspec)
        .map_err(render_err)?;

    let xtol = 1e-9 * (xr.1 - xr.0).abs();
    let ytol = 1e-9 * (yr.1 - yr.0).abs();
    let xfmt = move |v: &f64| format_tick(*v, xtol);
    let yfmt = move |v: &f64| format_tick(*v, ytol);
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .x_labels(8)
        .y_labels(8)
        .axis_desc_style((FONT, DESC_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(245, 245, 245))
        .draw()
        .map_err(render_err)?;

    // Layer 1: bands.
    for s in series {
        if let Some((x0, x1, lo, hi)) = s.band {
            let c = palette_rgb(s.colour);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    vec![(x0, lo), (x1, lo), (x1, hi), (x0, hi)],
                    c.mix(0.15).filled(),
                )))
                .map_err(render_err)?;
            for y in [lo, hi] {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(x0, y), (x1, y)],
                        8,
                        5,
                        c.stroke_width(2),
                    ))
                    .map_err(render_err)?;
            }
        }
    }
    // Layer 2: lines.
    for s in series {
        let c = palette_rgb(s.colour);
        for piece in &s.pieces {
            match s.kind {
                SeriesKind::Line => {
                    chart
                        .draw_series(LineSeries::new(piece.iter().copied(), c.stroke_width(2)))
                        .map_err(render_err)?;
                }
                SeriesKind::DashedLine => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            piece.iter().copied(),
                            9,
                            6,
                            c.stroke_width(2),
                        ))
                        .map_err(render_err)?;
                }
                _ => {}
            }
        }
    }
    // Layer 3: error bars, then markers.
    for s in series {
        let c = palette_rgb(s.colour);
        let style = c.stroke_width(1);
        for m in &s.marks {
            if let Some((lo, lo_cap, hi, hi_cap)) = m.bar {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(m.x, lo), (m.x, hi)],
                        style,
                    )))
                    .map_err(render_err)?;
                for (v, cap) in [(lo, lo_cap), (hi, hi_cap)] {
                    if cap {
                        chart
                            .draw_series(std::iter::once(
                                EmptyElement::at((m.x, v))
                                    + PathElement::new(vec![(-4, 0), (4, 0)], style),
                            ))
                            .map_err(render_err)?;
                    }
                }
            }
        }
        if s.kind == SeriesKind::Points {
            chart
                .draw_series(
                    s.marks
                        .iter()
                        .map(|m| marker((m.x, m.y), s.colour, 4, c, WHITE)),
                )
                .map_err(render_err)?;
        }
    }

    // Legend, in input order.
    let pos = fig.legend.to_plotters();
    let any_named = series.iter().any(|s| !s.name.is_empty());
    if let (Some(pos), true) = (pos, any_named) {
        for s in series.iter().filter(|s| !s.name.is_empty()) {
            let c = palette_rgb(s.colour);
            let kind = s.kind;
            let shape = s.colour;
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(render_err)?
                .label(s.name.as_str())
                .legend(move |(x, y)| Glyph {
                    at: [(x, y)],
                    kind: match kind {
                        SeriesKind::Points => {
                            return marker((x + 12, y), shape, 4, c, WHITE);
                        }
                        SeriesKind::Line => GlyphKind::Line(c),
                        SeriesKind::DashedLine => GlyphKind::Dashed(c),
                        SeriesKind::Band { .. } => GlyphKind::Band(c),
                    },
                });
        }
        chart
            .configure_series_labels()
            .position(pos)
            .margin(12)
            .legend_area_size(30)
            .label_font((FONT, LABEL_SIZE))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(render_err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// (r, z) map.

const COLOUR_BAR_WIDTH: u32 = 150;
const COLOUR_STEPS: usize = 128;

/// Draws an (r, z) heat map with a colour bar and returns the SVG text.
///
/// Errors when the grid is malformed (fewer than two edges, non-finite or
/// non-increasing edges, `values` not `nz` rows of `nr`) or a given colour
/// range is unusable. Empty (NaN) cells are left blank; see
/// [`rz_map_with_warnings`] for what else was skipped.
pub fn rz_map(map: &RzMap) -> Result<String, FigureError> {
    rz_map_with_warnings(map).map(|r| r.svg)
}

/// Like [`rz_map`], also returning the warnings.
pub fn rz_map_with_warnings(map: &RzMap) -> Result<Rendered, FigureError> {
    check_size(map.size, (COLOUR_BAR_WIDTH + 200, 200))?;
    for (name, e) in [("r_edges", &map.r_edges), ("z_edges", &map.z_edges)] {
        if e.len() < 2 {
            return Err(invalid(format!(
                "{name} needs at least 2 values, got {}",
                e.len()
            )));
        }
        if let Some(i) = e.iter().position(|v| !v.is_finite()) {
            return Err(invalid(format!("{name}[{i}] = {} is not finite", e[i])));
        }
        if let Some(i) = e.windows(2).position(|w| w[1] <= w[0]) {
            return Err(invalid(format!(
                "{name} must be strictly increasing: [{i}] = {}, [{}] = {}",
                e[i],
                i + 1,
                e[i + 1]
            )));
        }
    }
    let nr = map.r_edges.len() - 1;
    let nz = map.z_edges.len() - 1;
    if map.values.len() != nz {
        return Err(invalid(format!(
            "values has {} rows, z_edges gives {nz} cells",
            map.values.len()
        )));
    }
    if let Some((iz, row)) = map.values.iter().enumerate().find(|(_, r)| r.len() != nr) {
        return Err(invalid(format!(
            "values[{iz}] has {} entries, r_edges gives {nr} cells",
            row.len()
        )));
    }
    let cs = Scale {
        log: map.log_colour,
    };
    let mut warnings = Vec::new();
    let (mut n_inf, mut n_nonpos) = (0usize, 0usize);
    let mut finite = Vec::new();
    for row in &map.values {
        for &v in row {
            if v.is_nan() {
                continue;
            }
            if v.is_infinite() {
                n_inf += 1;
            } else if cs.log && v <= 0.0 {
                n_nonpos += 1;
            } else {
                finite.push(v);
            }
        }
    }
    if n_inf > 0 {
        warnings.push(format!("{n_inf} infinite cell value(s) left empty"));
    }
    if n_nonpos > 0 {
        warnings.push(format!(
            "{n_nonpos} non-positive cell value(s) left empty on the logarithmic colour scale"
        ));
    }
    let (vmin, vmax) = match map.value_range {
        Some(r) => check_range("colour", r, cs)?,
        None => {
            let lo = finite.iter().copied().reduce(f64::min);
            let hi = finite.iter().copied().reduce(f64::max);
            match (lo, hi) {
                (Some(lo), Some(hi)) if hi - lo > 1e-9 * lo.abs().max(hi.abs()) => (lo, hi),
                (Some(v), Some(_)) => {
                    if cs.log {
                        (v / 2.0, v * 2.0)
                    } else {
                        let m = if v != 0.0 { 0.1 * v.abs() } else { 1.0 };
                        (v - m, v + m)
                    }
                }
                _ => {
                    warnings.push("map has no finite value; colour range is a placeholder".into());
                    if cs.log {
                        (1.0, 10.0)
                    } else {
                        (0.0, 1.0)
                    }
                }
            }
        }
    };
    let (vmin, vmax) = check_range("colour (from the data)", (vmin, vmax), cs)?;
    let (t0, t1) = (cs.fwd(vmin), cs.fwd(vmax));
    let norm = move |v: f64| (cs.fwd(v) - t0) / (t1 - t0);

    let linear = Scale { log: false };
    let rr = check_range("r", (map.r_edges[0], map.r_edges[nr]), linear)?;
    let zr = check_range("z", (map.z_edges[0], map.z_edges[nz]), linear)?;
    let mut overlays: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (k, o) in map.overlays.iter().enumerate() {
        let label = if o.name.is_empty() {
            format!("overlay #{k}")
        } else {
            format!("overlay '{}'", o.name)
        };
        let (mut bad, mut out) = (0usize, 0usize);
        let pts = o
            .points
            .iter()
            .copied()
            .filter(|&(r, z)| {
                if !r.is_finite() || !z.is_finite() {
                    bad += 1;
                    false
                } else if r < rr.0 || r > rr.1 || z < zr.0 || z > zr.1 {
                    out += 1;
                    false
                } else {
                    true
                }
            })
            .collect();
        if bad > 0 {
            warnings.push(format!("{label}: {bad} non-finite point(s) skipped"));
        }
        if out > 0 {
            warnings.push(format!(
                "{label}: {out} point(s) outside the grid not drawn"
            ));
        }
        overlays.push((o.name.clone(), pts));
    }

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, map.size).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        let body = root
            .titled(&map.title, (FONT, TITLE_SIZE))
            .map_err(render_err)?;
        let (w, _) = body.dim_in_pixel();
        let (main, bar) = body.split_horizontally(w.saturating_sub(COLOUR_BAR_WIDTH));

        let mut chart = ChartBuilder::on(&main)
            .margin(12)
            .x_label_area_size(56)
            .y_label_area_size(84)
            .build_cartesian_2d(lin(rr), lin(zr))
            .map_err(render_err)?;
        let rtol = 1e-9 * (rr.1 - rr.0);
        let ztol = 1e-9 * (zr.1 - zr.0);
        let rfmt = move |v: &f64| format_tick(*v, rtol);
        let zfmt = move |v: &f64| format_tick(*v, ztol);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&map.r_label)
            .y_desc(&map.z_label)
            .x_label_formatter(&rfmt)
            .y_label_formatter(&zfmt)
            .axis_desc_style((FONT, DESC_SIZE))
            .label_style((FONT, LABEL_SIZE))
            .draw()
            .map_err(render_err)?;

        let cells = map.values.iter().enumerate().flat_map(|(iz, row)| {
            row.iter().enumerate().filter_map(move |(ir, &v)| {
                if !v.is_finite() || (cs.log && v <= 0.0) {
                    return None;
                }
                let corners = [
                    (map.r_edges[ir], map.z_edges[iz]),
                    (map.r_edges[ir + 1], map.z_edges[iz + 1]),
                ];
                Some(Rectangle::new(corners, viridis(norm(v)).filled()))
            })
        });
        chart.draw_series(cells).map_err(render_err)?;
        // Frame around the plotting area.
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(rr.0, zr.0), (rr.1, zr.1)],
                BLACK.stroke_width(1),
            )))
            .map_err(render_err)?;

        for (k, (name, pts)) in overlays.iter().enumerate() {
            let anno = chart
                .draw_series(pts.iter().map(|&p| marker(p, k, 3, WHITE, BLACK)))
                .map_err(render_err)?;
            if !name.is_empty() {
                anno.label(name.as_str())
                    .legend(move |(x, y)| marker((x + 12, y), k, 4, WHITE, BLACK));
            }
        }
        let named = overlays.iter().any(|(n, _)| !n.is_empty());
        if let (Some(pos), true) = (map.legend.to_plotters(), named) {
            chart
                .configure_series_labels()
                .position(pos)
                .margin(10)
                .legend_area_size(28)
                .label_font((FONT, LABEL_SIZE))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(render_err)?;
        }

        let clabel = if map.colour_unit.is_empty() {
            map.colour_label.clone()
        } else {
            format!("{} ({})", map.colour_label, map.colour_unit)
        };
        if cs.log {
            draw_colour_bar(&bar, &clabel, cs, (vmin, vmax), log((vmin, vmax)))?;
        } else {
            draw_colour_bar(&bar, &clabel, cs, (vmin, vmax), lin((vmin, vmax)))?;
        }
        root.present().map_err(render_err)?;
    }
    Ok(Rendered {
        svg: embed_warnings(svg, &warnings),
        warnings,
    })
}

fn draw_colour_bar<YS>(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    label: &str,
    cs: Scale,
    (vmin, vmax): (f64, f64),
    yspec: YS,
) -> Result<(), FigureError>
where
    YS: AsRangedCoord<Value = f64>,
    YS::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_left(6)
        .x_label_area_size(56)
        .set_label_area_size(LabelAreaPosition::Right, 96)
        .build_cartesian_2d(lin((0.0, 1.0)), yspec)
        .map_err(render_err)?;
    let tol = 1e-9 * (vmax - vmin).abs();
    let fmt = move |v: &f64| format_tick(*v, tol);
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&fmt)
        .y_labels(8)
        .axis_desc_style((FONT, DESC_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .draw()
        .map_err(render_err)?;
    let (t0, t1) = (cs.fwd(vmin), cs.fwd(vmax));
    let step = (t1 - t0) / COLOUR_STEPS as f64;
    chart
        .draw_series((0..COLOUR_STEPS).map(|k| {
            let a = cs.inv(t0 + step * k as f64);
            let b = if k + 1 == COLOUR_STEPS {
                vmax
            } else {
                cs.inv(t0 + step * (k + 1) as f64)
            };
            let t = (k as f64 + 0.5) / COLOUR_STEPS as f64;
            Rectangle::new([(0.0, a), (1.0, b)], viridis(t).filled())
        }))
        .map_err(render_err)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(0.0, vmin), (1.0, vmax)],
            BLACK.stroke_width(1),
        )))
        .map_err(render_err)?;
    Ok(())
}

// ---------------------------------------------------------------------------
// Files.

/// Writes an SVG string to `path`, creating missing parent folders; the
/// error names the file.
pub fn write_svg(path: impl AsRef<Path>, svg: &str) -> Result<(), FigureError> {
    let path = path.as_ref();
    let io = |source| FigureError::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    std::fs::write(path, svg).map_err(io)
}

/// Draws `fig` and writes it to `path`; returns the warnings.
pub fn save_xy_figure(fig: &XyFigure, path: impl AsRef<Path>) -> Result<Vec<String>, FigureError> {
    let r = xy_figure_with_warnings(fig)?;
    write_svg(path, &r.svg)?;
    Ok(r.warnings)
}

/// Draws `map` and writes it to `path`; returns the warnings.
pub fn save_rz_map(map: &RzMap, path: impl AsRef<Path>) -> Result<Vec<String>, FigureError> {
    let r = rz_map_with_warnings(map)?;
    write_svg(path, &r.svg)?;
    Ok(r.warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimal well-formedness check: every element opened is closed in
    /// order, comments are terminated, and there is one `<svg>` root.
    fn assert_xmlish(svg: &str) {
        assert!(svg.contains("<svg"), "no <svg");
        assert!(
            svg.trim_end().ends_with("</svg>"),
            "does not end with </svg>"
        );
        let mut stack: Vec<String> = Vec::new();
        let mut rest = svg;
        let mut roots = 0;
        while let Some(i) = rest.find('<') {
            rest = &rest[i..];
            if let Some(body) = rest.strip_prefix("<!--") {
                let end = body.find("-->").expect("unterminated comment");
                rest = &body[end + 3..];
                continue;
            }
            if rest.starts_with("<?") {
                let end = rest.find("?>").expect("unterminated declaration");
                rest = &rest[end + 2..];
                continue;
            }
            let end = rest.find('>').expect("unterminated tag");
            let tag = &rest[1..end];
            rest = &rest[end + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                let open = stack.pop().expect("close without open");
                assert_eq!(open, name.trim(), "mismatched close tag");
            } else {
                let name: String = tag
                    .chars()
                    .take_while(|c| !c.is_whitespace() && *c != '/')
                    .collect();
                assert!(!name.is_empty(), "empty tag name");
                if stack.is_empty() {
                    roots += 1;
                }
                if !tag.ends_with('/') {
                    stack.push(name);
                }
            }
        }
        assert!(stack.is_empty(), "unclosed elements: {stack:?}");
        assert_eq!(roots, 1, "expected exactly one root element");
    }

    const V_B_NL: [f64; 10] = [0.0, 1.0, 2.0, 4.2, 8.0, 14.0, 20.0, 75.0, 140.0, 200.0];

    fn cohesion_figure() -> XyFigure {
        let cbrt: Vec<f64> = V_B_NL.iter().map(|v| (v * 1e-12).cbrt()).collect();
        let fit = |x: f64| 1.045 + 1.179e4 * x;
        let xmax = cbrt.last().copied().unwrap_or(0.0);
        let line: Vec<(f64, f64)> = (0..=20)
            .map(|k| {
                let x = xmax * k as f64 / 20.0;
                (x, fit(x))
            })
            .collect();
        let code = |amp: f64, phase: f64| -> Vec<Point> {
            cbrt.iter()
                .enumerate()
                .map(|(i, &x)| {
                    let c = fit(x) * (1.0 + amp * (i as f64 + phase).sin());
                    (x, c, Some(0.15 + 0.04 * c))
                })
                .collect()
        };
        XyFigure {
            title: "Bulk cohesion against V_b^(1/3) (fig. 2a)".into(),
            x_label: "V_b^(1/3) (m)".into(),
            y_label: "c (Pa)".into(),
            series: vec![
                Series::dashed_line("paper, eq. 6", 0, &line),
                Series::points("code A", 1, code(0.04, 0.0)),
                Series::points("code B", 2, code(0.06, 1.3)),
            ],
            ..Default::default()
        }
    }

    fn force_figure() -> XyFigure {
        // Eq. 2 with r = 1.1 mm, gamma = 0.020 N/m, theta = 20 deg, V_b = 20 nl.
        let (r, gamma, theta, vb) = (1.1e-3, 0.020, 20f64.to_radians(), 20e-12_f64);
        let f0 = 2.0 * std::f64::consts::PI * gamma * r * theta.cos();
        let sc = (1.0 + theta / 2.0) * vb.cbrt();
        let force = |delta: f64| {
            if delta >= 0.0 {
                f0
            } else {
                let s = -delta * (r / vb).sqrt();
                f0 / (1.0 + 1.05 * s + 2.5 * s * s)
            }
        };
        let xs: Vec<f64> = (0..=60)
            .map(|k| -sc + (sc + 5e-5) * k as f64 / 60.0)
            .collect();
        let paper: Vec<(f64, f64)> = xs.iter().map(|&d| (d, force(d))).collect();
        let code_a: Vec<(f64, f64)> = xs.iter().map(|&d| (d, force(d) * 0.97)).collect();
        XyFigure {
            title: "Liquid bridge force (fig. 1)".into(),
            x_label: "overlap δ (m)".into(),
            y_label: "f_c (N)".into(),
            legend: LegendPosition::LowerRight,
            series: vec![
                Series::line("paper, eq. 2", 0, &paper),
                Series::dashed_line("code A", 1, &code_a),
            ],
            ..Default::default()
        }
    }

    fn trend_figure() -> XyFigure {
        let pts: Vec<Point> = (1..=12)
            .map(|n| {
                let v = 1.179e4 * (1.0 + 0.02 * (n as f64 * 0.9).sin());
                (n as f64, v, Some(120.0))
            })
            .collect();
        XyFigure {
            title: "Coefficient a over nights".into(),
            x_label: "night".into(),
            y_label: "a (Pa/m)".into(),
            legend: LegendPosition::UpperRight,
            series: vec![
                Series::band("tolerance ±5 %", 3, 1.179e4 * 0.95, 1.179e4 * 1.05, None),
                Series::dashed_line("paper", 0, &[(1.0, 1.179e4), (12.0, 1.179e4)]),
                Series::points("code A", 1, pts),
            ],
            ..Default::default()
        }
    }

    fn strain_map() -> RzMap {
        let (nr, nz) = (48, 20);
        let (ri, ro, h) = (0.0147, 0.110, 0.040);
        let r_edges: Vec<f64> = (0..=nr)
            .map(|i| ri + (ro - ri) * i as f64 / nr as f64)
            .collect();
        let z_edges: Vec<f64> = (0..=nz).map(|i| h * i as f64 / nz as f64).collect();
        let centre = |z: f64| 0.085 - 0.6 * z;
        let width = |z: f64| 0.004 + 0.25 * z;
        let values = (0..nz)
            .map(|iz| {
                let z = 0.5 * (z_edges[iz] + z_edges[iz + 1]);
                (0..nr)
                    .map(|ir| {
                        let r = 0.5 * (r_edges[ir] + r_edges[ir + 1]);
                        if z > 0.039 - 0.008 * (r - ri) / (ro - ri) {
                            f64::NAN // above the free surface
                        } else {
                            let u = (r - centre(z)) / width(z);
                            1e-4 + 0.08 * (-u * u).exp()
                        }
                    })
                    .collect()
            })
            .collect();
        let band: Vec<(f64, f64)> = (0..nz)
            .map(|iz| {
                let z = 0.5 * (z_edges[iz] + z_edges[iz + 1]);
                (centre(z), z)
            })
            .filter(|&(_, z)| z < 0.037)
            .collect();
        RzMap {
            title: "Strain rate, split-bottom cell".into(),
            r_edges,
            z_edges,
            values,
            colour_label: "strain rate".into(),
            colour_unit: "1/s".into(),
            log_colour: true,
            overlays: vec![Overlay {
                name: "shear band centre".into(),
                points: band,
            }],
            ..Default::default()
        }
    }

    #[test]
    fn xy_figure_has_structure_and_text() {
        let fig = cohesion_figure();
        let r = xy_figure_with_warnings(&fig).unwrap();
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        assert_xmlish(&r.svg);
        for t in [
            "Bulk cohesion against V_b^(1/3) (fig. 2a)",
            "V_b^(1/3) (m)",
            "c (Pa)",
            "paper, eq. 6",
            "code A",
            "code B",
        ] {
            assert!(r.svg.contains(t), "missing text {t:?}");
        }
        assert!(
            r.svg.contains("<text"),
            "text is emitted as <text> elements"
        );
        assert!(r.svg.contains("font-family=\"sans-serif\""));
    }

    #[test]
    fn all_kinds_and_log_axes_render() {
        for fig in [force_figure(), trend_figure()] {
            let svg = xy_figure(&fig).unwrap();
            assert_xmlish(&svg);
            assert!(svg.contains(&fig.title));
        }
        let mut fig = cohesion_figure();
        fig.x_log = true;
        fig.y_log = true;
        let r = xy_figure_with_warnings(&fig).unwrap();
        assert_xmlish(&r.svg);
        // V_b = 0 gives x = 0, which a log axis cannot show.
        assert!(
            r.warnings.iter().any(|w| w.contains("logarithmic")),
            "{:?}",
            r.warnings
        );
    }

    #[test]
    fn output_is_deterministic() {
        let a = xy_figure(&cohesion_figure()).unwrap();
        let b = xy_figure(&cohesion_figure()).unwrap();
        assert_eq!(a, b);
        let a = rz_map(&strain_map()).unwrap();
        let b = rz_map(&strain_map()).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn non_finite_values_are_skipped_and_reported() {
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        let fig = XyFigure {
            title: "nan test".into(),
            x_label: "x (m)".into(),
            y_label: "y (Pa)".into(),
            series: vec![
                Series::points(
                    "pts",
                    1,
                    vec![
                        (0.0, 1.0, Some(0.1)),
                        (nan, 2.0, None),
                        (1.0, inf, None),
                        (2.0, 3.0, Some(nan)),
                        (3.0, 2.5, Some(-1.0)),
                    ],
                ),
                Series::line("line", 2, &[(0.0, 0.0), (1.0, nan), (2.0, 1.0), (3.0, 2.0)]),
                Series::band("band", 3, nan, 1.0, None),
            ],
            ..Default::default()
        };
        let r = xy_figure_with_warnings(&fig).unwrap();
        assert_xmlish(&r.svg);
        assert_eq!(r.warnings.len(), 4, "{:?}", r.warnings);
        assert!(r.svg.contains("wetcell figure warnings"));
        let body = &r.svg[r.svg.find("-->").unwrap()..];
        assert!(
            !body.contains("NaN") && !body.contains("inf"),
            "non-finite leaked"
        );

        // Nothing finite at all: still a figure, with placeholder axes.
        let empty = XyFigure {
            title: "empty".into(),
            series: vec![Series::points("none", 1, vec![(nan, nan, None)])],
            ..Default::default()
        };
        let r = xy_figure_with_warnings(&empty).unwrap();
        assert_xmlish(&r.svg);
        assert!(r.warnings.iter().any(|w| w.contains("placeholder")));

        // A non-finite or inverted explicit range is an error, not a panic.
        let bad = XyFigure {
            x_range: Some((nan, 1.0)),
            ..cohesion_figure()
        };
        assert!(matches!(xy_figure(&bad), Err(FigureError::InvalidInput(_))));
        let bad = XyFigure {
            y_range: Some((-1.0, 10.0)),
            y_log: true,
            ..cohesion_figure()
        };
        assert!(matches!(xy_figure(&bad), Err(FigureError::InvalidInput(_))));
    }

    #[test]
    fn extreme_values_do_not_panic() {
        for pts in [
            vec![(-1e308, -1e308, Some(1e308)), (1e308, 1e308, None)],
            vec![(1.0, 1.0, None), (1.0 + 1e-15, 1.0 + 1e-15, None)],
            vec![(0.0, 0.0, None)],
            vec![(1e-300, 1e-300, None), (2e-300, 1e300, None)],
        ] {
            for (x_log, y_log) in [(false, false), (true, true)] {
                let fig = XyFigure {
                    title: "extreme".into(),
                    x_log,
                    y_log,
                    series: vec![
                        Series::points("p", 1, pts.clone()),
                        Series::line("l", 2, &pts.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>()),
                    ],
                    ..Default::default()
                };
                match xy_figure(&fig) {
                    Ok(svg) => assert_xmlish(&svg),
                    Err(FigureError::InvalidInput(m)) => assert!(m.contains("range"), "{m}"),
                    Err(e) => panic!("{e}"),
                }
            }
        }
        let map = RzMap {
            r_edges: vec![0.0, 1e-300, 1.0],
            z_edges: vec![-1e300, 1e300],
            values: vec![vec![1e308, -1e308]],
            ..Default::default()
        };
        assert!(matches!(rz_map(&map), Err(FigureError::InvalidInput(_))));
        let map = RzMap {
            values: vec![vec![1e300, -1e300]],
            ..map
        };
        assert_xmlish(&rz_map(&map).unwrap());
    }

    #[test]
    fn explicit_ranges_clip_lines_and_points() {
        let fig = XyFigure {
            title: "clip".into(),
            x_range: Some((0.0, 1.0)),
            y_range: Some((0.0, 1.0)),
            series: vec![
                Series::line("l", 1, &[(-1.0, 0.5), (2.0, 0.5)]),
                Series::points("p", 2, vec![(0.5, 0.5, Some(10.0)), (5.0, 5.0, None)]),
            ],
            ..Default::default()
        };
        let r = xy_figure_with_warnings(&fig).unwrap();
        assert_xmlish(&r.svg);
        assert!(
            r.warnings.iter().any(|w| w.contains("outside")),
            "{:?}",
            r.warnings
        );
        let b = Bounds {
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
        };
        let pieces = clip_polyline(&[(-1.0, 0.5), (0.5, 0.5), (0.7, 2.0), (0.9, 0.5)], &b);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0][0], (0.0, 0.5));
        assert_eq!(pieces[0][1], (0.5, 0.5));
        for p in pieces.iter().flatten() {
            assert!(b.contains(*p), "{p:?} outside");
        }
    }

    #[test]
    fn log_tick_choice() {
        let (b, _) = log_ticks(0.9, 9.0);
        assert_eq!(b, vec![1.0, 2.0, 5.0]);
        let (b, _) = log_ticks(1e-5, 7e-4);
        assert_eq!(b, vec![1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4]);
        let (b, _) = log_ticks(1e-6, 1e-1);
        assert_eq!(b, vec![1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1]);
        let (b, _) = log_ticks(1.5, 4.5);
        assert_eq!(b, vec![2.0, 3.0, 4.0]);
        let (b, _) = log_ticks(1e-20, 1e20);
        assert!(b.len() <= 10 && b.len() >= 5, "{b:?}");
        let (b, _) = log_ticks(2.1, 2.9);
        assert!(
            b.len() >= 2 && b.iter().all(|v| (2.1..=2.9).contains(v)),
            "{b:?}"
        );
    }

    #[test]
    fn tick_format() {
        assert_eq!(format_tick(0.30000000000000004, 0.0), "0.3");
        assert_eq!(format_tick(1.0000000000000002e-4, 0.0), "1e-4");
        assert_eq!(format_tick(2.5e-4, 0.0), "2.5e-4");
        assert_eq!(format_tick(11790.0, 0.0), "11790");
        assert_eq!(format_tick(1.2e6, 0.0), "1.2e6");
        assert_eq!(format_tick(-0.125, 0.0), "-0.125");
        assert_eq!(format_tick(5.5e-17, 1e-9), "0");
        assert_eq!(format_tick(3.0, 0.0), "3");
    }

    #[test]
    fn rz_map_has_structure_and_text() {
        let map = strain_map();
        let r = rz_map_with_warnings(&map).unwrap();
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        assert_xmlish(&r.svg);
        for t in [
            "Strain rate, split-bottom cell",
            "strain rate (1/s)",
            "r (m)",
            "z (m)",
            "shear band centre",
        ] {
            assert!(r.svg.contains(t), "missing text {t:?}");
        }
        // NaN cells are not drawn: fewer filled cells than grid cells.
        let cells = map
            .values
            .iter()
            .flatten()
            .filter(|v| v.is_finite())
            .count();
        assert!(cells < 48 * 20);

        let pressure = RzMap {
            title: "Pressure".into(),
            colour_label: "P".into(),
            colour_unit: "Pa".into(),
            log_colour: false,
            r_edges: vec![0.0, 1.0, 2.0],
            z_edges: vec![0.0, 0.5, 1.0],
            values: vec![vec![300.0, f64::NAN], vec![f64::INFINITY, 100.0]],
            overlays: vec![Overlay {
                name: String::new(),
                points: vec![(0.5, 0.5), (f64::NAN, 0.2), (9.0, 0.2)],
            }],
            ..Default::default()
        };
        let r = rz_map_with_warnings(&pressure).unwrap();
        assert_xmlish(&r.svg);
        assert!(r.svg.contains("P (Pa)"));
        assert_eq!(r.warnings.len(), 3, "{:?}", r.warnings);
    }

    #[test]
    fn rz_map_rejects_bad_grids() {
        let base = RzMap {
            r_edges: vec![0.0, 1.0, 2.0],
            z_edges: vec![0.0, 1.0],
            values: vec![vec![1.0, 2.0]],
            ..Default::default()
        };
        assert!(rz_map(&base).is_ok());
        let all_nan = RzMap {
            values: vec![vec![f64::NAN, f64::NAN]],
            ..base.clone()
        };
        let r = rz_map_with_warnings(&all_nan).unwrap();
        assert!(r.warnings.iter().any(|w| w.contains("placeholder")));
        for bad in [
            RzMap {
                r_edges: vec![0.0, 2.0, 1.0],
                ..base.clone()
            },
            RzMap {
                z_edges: vec![0.0, f64::NAN],
                ..base.clone()
            },
            RzMap {
                values: vec![vec![1.0]],
                ..base.clone()
            },
            RzMap {
                values: vec![],
                ..base.clone()
            },
            RzMap {
                value_range: Some((0.0, 1.0)),
                log_colour: true,
                ..base.clone()
            },
            RzMap {
                size: (10, 10),
                ..base.clone()
            },
        ] {
            assert!(
                matches!(rz_map(&bad), Err(FigureError::InvalidInput(_))),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn text_is_escaped() {
        let fig = XyFigure {
            title: "a < b & c".into(),
            series: vec![Series::points("x", 1, vec![(1.0, 1.0, None)])],
            ..Default::default()
        };
        let svg = xy_figure(&fig).unwrap();
        assert!(svg.contains("a &lt; b &amp; c"));
        assert_xmlish(&svg);
    }

    #[test]
    fn write_error_names_the_file() {
        let dir = std::env::temp_dir().join(format!("wetcell-fig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let blocker = dir.join("not-a-dir");
        std::fs::write(&blocker, "x").unwrap();
        let path = blocker.join("fig.svg");
        let err = write_svg(&path, "<svg></svg>").unwrap_err();
        assert!(err.to_string().contains("fig.svg"), "{err}");
        let ok = dir.join("sub").join("fig.svg");
        write_svg(&ok, "<svg></svg>").unwrap();
        assert_eq!(std::fs::read_to_string(&ok).unwrap(), "<svg></svg>");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Writes example figures for a person to look at into
    /// `<target>/figure-examples/`, and three of them into the folder named
    /// by `WETCELL_FIGURE_EXAMPLES_DIR` when that is set.
    #[test]
    fn write_examples() {
        let exe = std::env::current_exe().unwrap();
        // <target>/<profile>/deps/<test binary>
        let target = exe.ancestors().nth(3).unwrap().to_path_buf();
        let out = target.join("figure-examples");
        let mut log_fig = cohesion_figure();
        log_fig.title = "Bulk cohesion, log-log".into();
        log_fig.x_log = true;
        log_fig.y_log = true;
        let pressure = {
            let mut m = strain_map();
            m.title = "Pressure".into();
            m.colour_label = "P".into();
            m.colour_unit = "Pa".into();
            m.log_colour = false;
            for (iz, row) in m.values.iter_mut().enumerate() {
                for v in row.iter_mut().filter(|v| v.is_finite()) {
                    *v = 400.0 - 10.0 * iz as f64;
                }
            }
            m.overlays.clear();
            m
        };
        save_xy_figure(&cohesion_figure(), out.join("cohesion_fig2a.svg")).unwrap();
        save_xy_figure(&force_figure(), out.join("bridge_force_fig1.svg")).unwrap();
        save_xy_figure(&trend_figure(), out.join("trend_band.svg")).unwrap();
        save_xy_figure(&log_fig, out.join("cohesion_loglog.svg")).unwrap();
        save_rz_map(&strain_map(), out.join("strain_rate_map.svg")).unwrap();
        save_rz_map(&pressure, out.join("pressure_map.svg")).unwrap();
        // Each file is a whole SVG document with its figure's title and
        // its marks: lines for the x-y figures, a cell per grid node for
        // the maps.
        for (file, title, mark, at_least) in [
            (
                "cohesion_fig2a.svg",
                cohesion_figure().title,
                "<polyline",
                10,
            ),
            (
                "bridge_force_fig1.svg",
                force_figure().title,
                "<polyline",
                10,
            ),
            ("trend_band.svg", trend_figure().title, "<polygon", 1),
            (
                "cohesion_loglog.svg",
                log_fig.title.clone(),
                "<polyline",
                10,
            ),
            ("strain_rate_map.svg", strain_map().title, "<rect", 100),
            ("pressure_map.svg", pressure.title.clone(), "<rect", 100),
        ] {
            let text = std::fs::read_to_string(out.join(file)).unwrap();
            assert!(
                text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
                "{file}: not an SVG document"
            );
            let escaped = title
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;");
            assert!(text.contains(&escaped), "{file}: no title `{title}`");
            assert_xmlish(&text);
            let marks = text.matches(mark).count();
            assert!(
                marks >= at_least,
                "{file}: {marks} `{mark}`, expected at least {at_least}"
            );
        }
        if let Some(dir) = std::env::var_os("WETCELL_FIGURE_EXAMPLES_DIR") {
            let dir = PathBuf::from(dir);
            save_xy_figure(&cohesion_figure(), dir.join("cohesion_fig2a.svg")).unwrap();
            save_xy_figure(&trend_figure(), dir.join("trend_band.svg")).unwrap();
            save_rz_map(&strain_map(), dir.join("strain_rate_map.svg")).unwrap();
        }
    }
}

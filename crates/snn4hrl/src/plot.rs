//! Figures: the visitation plot of paper Figure 2/3 (CoM paths coloured by latent), learning
//! curves, and shares with their intervals (the span of skills).
//!
//! Drawn with `plotters` into `NAME.tmp.png` and renamed into place, so a figure appears whole.
//! Text uses DejaVu Sans, loaded at run time (Debian package `fonts-dejavu-core`, which
//! `scripts/setup.sh` installs).

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use snn4hrl_envs::Rect;

/// Tableau-10 colours: latent `z` is drawn in `PALETTE[z % 10]`.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
];

/// Registers DejaVu Sans as plotters' `sans-serif` (once per process).
pub(crate) fn ensure_font() -> Result<()> {
    static LOADED: OnceLock<Result<(), String>> = OnceLock::new();
    LOADED
        .get_or_init(|| {
            let path = FONT_PATHS.iter().find(|p| Path::new(p).exists()).ok_or_else(|| {
                format!("no DejaVuSans.ttf found (looked in {}); run scripts/setup.sh or `apt-get install fonts-dejavu-core`", FONT_PATHS.join(", "))
            })?;
            let bytes = std::fs::read(path).map_err(|e| format!("cannot read {path}: {e}"))?;
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            register_font("sans-serif", FontStyle::Normal, bytes).map_err(|_| format!("{path} is not a usable font"))
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// One CoM path and the latent (skill) that drove it.
pub struct ColouredPath {
    /// Latent index (colour).
    pub latent: usize,
    /// CoM (x, y) at every step.
    pub points: Vec<[f64; 2]>,
}

/// Square bounds that fit every point, wall and goal with a 5 % margin (at least ±1).
fn bounds(paths: &[ColouredPath], arena: &Arena) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let corners = arena.walls.iter().chain(arena.goal.iter()).flat_map(|w| [[w.x0, w.y0], [w.x1, w.y1]]);
    for q in paths.iter().flat_map(|p| p.points.iter().copied()).chain(corners) {
        {
            x0 = x0.min(q[0]);
            x1 = x1.max(q[0]);
            y0 = y0.min(q[1]);
            y1 = y1.max(q[1]);
        }
    }
    if !x0.is_finite() {
        return (-1.0, 1.0, -1.0, 1.0);
    }
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let half = ((x1 - x0).max(y1 - y0) / 2.0 * 1.05).max(1.0);
    (cx - half, cx + half, cy - half, cy + half)
}

/// What a visitation plot draws under the paths: a maze's walls and its goal cell.
#[derive(Debug, Default)]
pub struct Arena {
    /// Wall squares, drawn grey.
    pub walls: Vec<Rect>,
    /// The goal cell, drawn green.
    pub goal: Option<Rect>,
}

/// Draws the paths, coloured by latent, over the arena (walls grey, goal green), with equal axes,
/// into the PNG `out`; the legend names colour `z` "`legend` z" (latent, skill, policy).
pub fn visitation_png(
    out: &Path,
    title: &str,
    paths: &[ColouredPath],
    num_latents: usize,
    arena: &Arena,
    legend: &str,
) -> Result<()> {
    ensure_font()?;
    let tmp = out.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (900, 900)).into_drawing_area();
        root.fill(&WHITE)?;
        let (x0, x1, y0, y1) = bounds(paths, arena);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", if title.chars().count() > 60 { 19 } else { 26 }))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("CoM x")
            .y_desc("CoM y")
            .label_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        chart.draw_series(
            arena.walls.iter().map(|w| Rectangle::new([(w.x0, w.y0), (w.x1, w.y1)], RGBColor(170, 170, 175).filled())),
        )?;
        if let Some(g) = arena.goal {
            let green = RGBColor(150, 220, 150);
            chart
                .draw_series(std::iter::once(Rectangle::new([(g.x0, g.y0), (g.x1, g.y1)], green.filled())))?
                .label("goal")
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], green.filled()));
        }
        for z in 0..num_latents.max(1) {
            let colour = PALETTE[z % PALETTE.len()];
            let mut first = true;
            for p in paths.iter().filter(|p| p.latent == z) {
                let series = chart
                    .draw_series(LineSeries::new(p.points.iter().map(|q| (q[0], q[1])), colour.stroke_width(2)))?;
                if first && num_latents > 1 {
                    series
                        .label(format!("{legend} {z}"))
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3)));
                    first = false;
                }
            }
        }
        chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 4, BLACK.filled())))?;
        if num_latents > 1 || arena.goal.is_some() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 16))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        root.present().with_context(|| format!("cannot write {}", tmp.display()))?;
    }
    std::fs::rename(&tmp, out).with_context(|| format!("cannot move {} to {}", tmp.display(), out.display()))?;
    Ok(())
}

/// One learning curve: mean ± std over runs.
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// Mean over runs.
    pub mean: Vec<f64>,
    /// Standard deviation over runs.
    pub std: Vec<f64>,
}

/// A tick's label on an axis that spans `span`: rounded to a thousandth of the span's order of
/// magnitude, trailing zeros dropped ("-7.5", "200", "0.25"), so a label carries no digit the
/// axis cannot resolve.
fn tick_label(v: f64, span: f64) -> String {
    let decimals =
        if span.is_finite() && span > 0.0 { (3.0 - span.log10().floor()).clamp(0.0, 12.0) as usize } else { 3 };
    let text = format!("{:.decimals$}", if v.abs() < 1e-12 { 0.0 } else { v });
    let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.') } else { &text };
    if text == "-0" { "0".into() } else { text.into() }
}

/// A corner of the plotting area, for the legend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Corner {
    LowerRight,
    UpperRight,
    UpperLeft,
    LowerLeft,
}

impl Corner {
    fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

/// The corner where a legend of one line per curve hides the fewest of the curves' points (a
/// point is hidden when its mean ± std band meets the legend's box: 45 % of the width, and 24 px
/// a line of the 530 px plot's height); ties go to the lower right, then the upper right.
fn emptiest_corner(curves: &[Curve], (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Corner {
    let (width, height) = (0.45, ((curves.len() as f64 * 24.0 + 16.0) / 530.0).min(0.9));
    let hidden = |corner: Corner| {
        let left = matches!(corner, Corner::UpperLeft | Corner::LowerLeft);
        let lower = matches!(corner, Corner::LowerRight | Corner::LowerLeft);
        let xs = if left { (x0, x0 + width * (x1 - x0)) } else { (x1 - width * (x1 - x0), x1) };
        let ys = if lower { (y0, y0 + height * (y1 - y0)) } else { (y1 - height * (y1 - y0), y1) };
        let points = curves.iter().flat_map(|c| c.x.iter().zip(c.mean.iter().zip(&c.std)));
        points.filter(|(x, (m, s))| (xs.0..=xs.1).contains(*x) && *m - *s <= ys.1 && *m + *s >= ys.0).count()
    };
    [Corner::LowerRight, Corner::UpperRight, Corner::UpperLeft, Corner::LowerLeft]
        .into_iter()
        .min_by_key(|&corner| hidden(corner))
        .expect("four corners")
}

fn draw_curves<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    y_label: &str,
    x_label: &str,
    curves: &[Curve],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let xs = curves.iter().flat_map(|c| c.x.iter().copied());
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let ys = curves.iter().flat_map(|c| c.mean.iter().zip(&c.std).flat_map(|(m, s)| [m - s, m + s]));
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    // A flat curve (e.g. a success rate that stays 0) gets a unit-wide axis around its value.
    let pad = if y1 - y0 > 1e-9 { (y1 - y0) * 0.05 } else { 0.5 };
    let (x0, x1) = if x1 > x0 { (x0, x1) } else { (x0 - 0.5 * x0.abs().max(1.0), x1 + 0.5 * x1.abs().max(1.0)) };
    let (x0, x1) = (x0 - 0.02 * (x1 - x0), x1 + 0.02 * (x1 - x0));
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{y_label} (mean ± std over runs)"), ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
    let big = x1 >= 1e5;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|v| if big { format!("{:.1}M", v / 1e6) } else { format!("{v:.0}") })
        .y_label_formatter(&|v| tick_label(*v, y1 - y0 + 2.0 * pad))
        .label_style(("sans-serif", 15))
        .draw()?;
    for (i, c) in curves.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let band: Vec<(f64, f64)> =
            c.x.iter()
                .zip(c.mean.iter().zip(&c.std))
                .map(|(x, (m, s))| (*x, m + s))
                .chain(c.x.iter().zip(c.mean.iter().zip(&c.std)).rev().map(|(x, (m, s))| (*x, m - s)))
                .collect();
        chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.2).filled())))?;
        // Markers too, so that a curve of one point (a tiny --scale) is still visible.
        chart.draw_series(c.x.iter().zip(&c.mean).map(|(x, m)| Circle::new((*x, *m), 3, colour.filled())))?;
        chart
            .draw_series(LineSeries::new(c.x.iter().copied().zip(c.mean.iter().copied()), colour.stroke_width(2)))?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(emptiest_corner(curves, (x0, x1), (y0 - pad, y1 + pad)).position())
        .draw()?;
    root.present()?;
    Ok(())
}

/// Draws `curves` into `OUT.png` and `OUT.svg` (each written to a temporary name, then renamed).
pub fn learning_curves(
    out: &Path,
    y_label: &str,
    x_label: &str,
    curves: &[Curve],
) -> Result<(std::path::PathBuf, std::path::PathBuf)> {
    ensure_font()?;
    let (png, svg) = (out.with_extension("png"), out.with_extension("svg"));
    let (png_tmp, svg_tmp) = (out.with_extension("tmp.png"), out.with_extension("tmp.svg"));
    draw_curves(BitMapBackend::new(&png_tmp, (1000, 650)).into_drawing_area(), y_label, x_label, curves)?;
    draw_curves(SVGBackend::new(&svg_tmp, (1000, 650)).into_drawing_area(), y_label, x_label, curves)?;
    std::fs::rename(&png_tmp, &png).with_context(|| format!("cannot write {}", png.display()))?;
    std::fs::rename(&svg_tmp, &svg).with_context(|| format!("cannot write {}", svg.display()))?;
    Ok((png, svg))
}

/// One row of [`shares_png`]: a share of `n` with its interval.
pub struct Share {
    /// Row label.
    pub label: String,
    /// The share, in [0, 1].
    pub share: f64,
    /// Its interval's lower end.
    pub low: f64,
    /// Its interval's upper end.
    pub high: f64,
    /// How many it is a share of.
    pub n: usize,
}

/// Draws one row per share, a dot at the share and a bar over its interval, into `out` (a PNG
/// written to a temporary name, then renamed).
pub fn shares_png(out: &Path, title: &str, x_label: &str, rows: &[Share]) -> Result<()> {
    ensure_font()?;
    let tmp = out.with_extension("tmp.png");
    {
        let height = 140 + 55 * rows.len() as u32;
        let root = BitMapBackend::new(&tmp, (1100, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let n = rows.len() as i32;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(470)
            .build_cartesian_2d(0.0..1.0f64, (0..(n - 1).max(0)).into_segmented())?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .x_label_formatter(&|v| format!("{:.0} %", 100.0 * v))
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) if (0..n).contains(i) => {
                    let r = &rows[(n - 1 - i) as usize];
                    format!("{} (n = {})", r.label, r.n)
                }
                _ => String::new(),
            })
            .label_style(("sans-serif", 15))
            .disable_y_mesh()
            .draw()?;
        for (i, r) in rows.iter().enumerate() {
            let y = SegmentValue::CenterOf(n - 1 - i as i32);
            let colour = PALETTE[i % PALETTE.len()];
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(r.low, y.clone()), (r.high, y.clone())],
                colour.stroke_width(4),
            )))?;
            chart.draw_series(std::iter::once(Circle::new((r.share, y), 7, colour.filled())))?;
        }
        root.present()?;
    }
    std::fs::rename(&tmp, out).with_context(|| format!("cannot write {}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_carry_the_digits_their_axis_resolves() {
        assert_eq!(tick_label(-7.5, 2.8), "-7.5");
        assert_eq!(tick_label(-8.0, 2.8), "-8");
        assert_eq!(tick_label(200.0, 160.0), "200");
        assert_eq!(tick_label(0.25, 1.1), "0.25");
        assert_eq!(tick_label(1234567.0, 2e6), "1234567");
        assert_eq!(tick_label(0.00125, 0.004), "0.00125");
        assert_eq!(tick_label(-1e-13, 1.0), "0");
        assert_eq!(tick_label(-0.0001, 10.0), "0");
    }

    fn curve(points: &[(f64, f64)]) -> Curve {
        Curve {
            label: "c".into(),
            x: points.iter().map(|p| p.0).collect(),
            mean: points.iter().map(|p| p.1).collect(),
            std: vec![0.0; points.len()],
        }
    }

    #[test]
    fn the_legend_goes_where_the_curves_are_not() {
        let (xs, ys) = ((0.0, 10.0), (0.0, 10.0));
        // A curve that rises to the upper right leaves the lower right free.
        let rising = curve(&(0..=10).map(|i| (i as f64, i as f64)).collect::<Vec<_>>());
        assert_eq!(emptiest_corner(&[rising], xs, ys), Corner::LowerRight);
        // One that ends low on the right (the Ant's return curves at −10) leaves the upper right.
        let falling = curve(&(0..=10).map(|i| (i as f64, 10.0 - i as f64)).collect::<Vec<_>>());
        assert_eq!(emptiest_corner(&[falling], xs, ys), Corner::UpperRight);
        // Flat along the bottom and up the right side: the upper left is the only empty corner.
        let mut corner: Vec<(f64, f64)> = (0..=10).map(|i| (i as f64, 0.0)).collect();
        corner.extend((0..=10).map(|i| (10.0, i as f64)));
        assert_eq!(emptiest_corner(&[curve(&corner)], xs, ys), Corner::UpperLeft);
        // A band that covers the whole height hides a point in every corner of its column.
        let banded = Curve { std: vec![20.0; 11], ..curve(&(0..=10).map(|i| (i as f64, 5.0)).collect::<Vec<_>>()) };
        let everywhere = [banded];
        let hidden = emptiest_corner(&everywhere, xs, ys);
        assert_eq!(hidden, Corner::LowerRight, "ties go to the lower right");
    }
}

//! Rendering figures with plotters: to an SVG string (for inline HTML) or to a PNG file.
//!
//! Text is laid out with the built-in font of [`super::font`] (registered on first use), so
//! rendering needs no system fonts. Long series are thinned for drawing by min-max
//! decimation (each of at most [`MAX_POINTS`]/2 buckets keeps its lowest and highest point,
//! in time order), so peaks stay visible while an SVG of a 3-hour record stays small; a
//! spectrogram of more than [`MAX_CELLS`] per axis is block-averaged. The JSON dump keeps
//! the full data.

use std::path::Path;

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::figure::{Figure, Plot, Series};
use super::font::ensure_registered;
use super::ReportError;

/// Most points of one drawn series.
pub const MAX_POINTS: usize = 4000;
/// Most spectrogram cells along either axis.
pub const MAX_CELLS: usize = 200;

/// Image size in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlotSize {
    pub width: u32,
    pub height: u32,
}

impl Default for PlotSize {
    fn default() -> Self {
        PlotSize { width: 900, height: 480 }
    }
}

/// Ten distinguishable colours (the "tab10" palette).
const COLOURS: [RGBColor; 10] = [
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

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

/// Render to an SVG document (a string starting with `<svg`).
pub fn render_svg(fig: &Figure, size: PlotSize) -> Result<String, ReportError> {
    prepare(fig)?;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (size.width, size.height)).into_drawing_area();
        draw_figure(&root, fig).map_err(|reason| ReportError::Draw { figure: fig.id.clone(), reason })?;
        root.present().map_err(|e| ReportError::Draw { figure: fig.id.clone(), reason: e.to_string() })?;
    }
    Ok(buf)
}

/// Render to a PNG file at `path`.
pub fn render_png(fig: &Figure, path: &Path, size: PlotSize) -> Result<(), ReportError> {
    prepare(fig)?;
    let root = BitMapBackend::new(path, (size.width, size.height)).into_drawing_area();
    draw_figure(&root, fig).map_err(|reason| ReportError::Draw { figure: fig.id.clone(), reason })?;
    root.present().map_err(|e| ReportError::Draw { figure: fig.id.clone(), reason: format!("{}: {e}", path.display()) })
}

fn prepare(fig: &Figure) -> Result<(), ReportError> {
    ensure_registered().map_err(|reason| ReportError::Draw { figure: fig.id.clone(), reason })?;
    fig.validate()
}

type Res = Result<(), String>;

fn e<E: std::fmt::Display>(err: E) -> String {
    err.to_string()
}

fn draw_figure<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Res {
    root.fill(&WHITE).map_err(e)?;
    match &fig.plot {
        Plot::TimeTraces { x_label, y_label, series } => {
            lines(root, &fig.title, x_label, y_label, series, false, false, &[], &fig.id)
        }
        Plot::Spectrum { x_label, y_label, series, log_y } => {
            lines(root, &fig.title, x_label, y_label, series, false, *log_y, &[], &fig.id)
        }
        Plot::BinnedSpectrum { x_label, y_label, bars, overlay } => {
            let xs = bars.iter().flat_map(|b| [b.f_first, b.f_last]).chain(overlay.iter().flat_map(|s| s.x.iter().copied()));
            let ys = bars.iter().map(|b| b.density).chain(overlay.iter().flat_map(|s| s.y.iter().copied())).chain([0.0]);
            let xr = range(xs, false).ok_or("no finite frequencies")?;
            let yr = range(ys, false).ok_or("no finite densities")?;
            let mut chart = builder(root, &fig.title).build_cartesian_2d(xr.0..xr.1, yr.0.min(0.0)..yr.1).map_err(e)?;
            mesh(&mut chart, x_label, y_label)?;
            let fill = colour(0).mix(0.35);
            chart
                .draw_series(bars.iter().map(|b| Rectangle::new([(b.f_first, 0.0), (b.f_last, b.density)], fill.filled())))
                .map_err(e)?
                .label("binned")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], fill.filled()));
            chart
                .draw_series(bars.iter().map(|b| Rectangle::new([(b.f_first, 0.0), (b.f_last, b.density)], colour(0).stroke_width(1))))
                .map_err(e)?;
            if let Some(s) = overlay {
                let c = colour(1);
                chart
                    .draw_series(LineSeries::new(decimate(&s.x, &s.y), c.stroke_width(1)))
                    .map_err(e)?
                    .label(s.name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            }
            legend(&mut chart)
        }
        Plot::Spectrogram { x_label, y_label, colour_label, times, frequencies, power, log } => {
            spectrogram(root, &fig.title, x_label, y_label, colour_label, times, frequencies, power, *log)
        }
        Plot::ShadedTimeTraces { x_label, y_label, series, shaded, shaded_label, points } => {
            shaded_traces(root, &fig.title, x_label, y_label, series, shaded, shaded_label, points.as_ref(), &fig.id)
        }
        Plot::CrossCovariance { x_label, y_label, lag, values, best_lag } => {
            let markers: Vec<(f64, String)> = best_lag.iter().map(|l| (*l, format!("best lag {}", tick(l)))).collect();
            let s = [Series::new("cross-covariance", lag.clone(), values.clone())];
            lines(root, &fig.title, x_label, y_label, &s, false, false, &markers, &fig.id)
        }
        Plot::PeakScatter { x_label, y_label, x, y } => {
            let r = range(x.iter().chain(y.iter()).copied(), false).ok_or("no finite peaks")?;
            let mut chart = builder(root, &fig.title).build_cartesian_2d(r.0..r.1, r.0..r.1).map_err(e)?;
            mesh(&mut chart, x_label, y_label)?;
            let grey = RGBColor(120, 120, 120);
            chart
                .draw_series(LineSeries::new(vec![(r.0, r.0), (r.1, r.1)], grey.stroke_width(1)))
                .map_err(e)?
                .label("equal")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(1)));
            let c = colour(0);
            chart
                .draw_series(x.iter().zip(y).map(|(a, b)| Circle::new((*a, *b), 3, c.filled())))
                .map_err(e)?
                .label(format!("{} peak pairs", x.len()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
            legend(&mut chart)
        }
        Plot::MagnitudePhase { x_label, magnitude_label, series, markers, log_x, log_magnitude } => {
            let (top, bottom) = root.split_vertically((root.dim_in_pixel().1 as f64 * 0.55) as u32);
            let markers: Vec<(f64, String)> = markers.iter().map(|m| (m.x, m.label.clone())).collect();
            let mag: Vec<Series> = series.iter().map(|s| Series::new(&s.name, s.frequency.clone(), s.magnitude.clone())).collect();
            let phase: Vec<Series> = series.iter().map(|s| Series::new(&s.name, s.frequency.clone(), s.phase_deg.clone())).collect();
            lines(&top, &fig.title, "", magnitude_label, &mag, *log_x, *log_magnitude, &markers, &fig.id)?;
            let no_labels: Vec<(f64, String)> = markers.iter().map(|(x, _)| (*x, String::new())).collect();
            lines(&bottom, "", x_label, "phase [deg]", &phase, *log_x, false, &no_labels, &fig.id)
        }
    }
}

fn builder<'a, 'b, DB: DrawingBackend>(area: &'a DrawingArea<DB, Shift>, title: &str) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    if !title.is_empty() {
        b.caption(title, ("sans-serif", 18));
    }
    b.margin(12).x_label_area_size(42).y_label_area_size(78);
    b
}

fn mesh<'a, DB, X, Y>(chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>, x_label: &str, y_label: &str) -> Res
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let fmt = |v: &f64| tick(v);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .x_labels(8)
        .y_labels(7)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)
}

fn legend<'a, DB, X, Y>(chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>) -> Res
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(e)
}

/// Line chart of several series, optional log axes (non-positive values dropped there) and
/// vertical markers with labels.
#[allow(clippy::too_many_arguments)]
fn lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
    markers: &[(f64, String)],
    id: &str,
) -> Res {
    let kept: Vec<(String, Vec<(f64, f64)>)> = series
        .iter()
        .map(|s| {
            let (x, y): (Vec<f64>, Vec<f64>) =
                s.x.iter().zip(&s.y).filter(|(x, y)| (!log_x || **x > 0.0) && (!log_y || **y > 0.0)).map(|(x, y)| (*x, *y)).unzip();
            (s.name.clone(), decimate(&x, &y))
        })
        .collect();
    let xr = range(kept.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).chain(markers.iter().map(|m| m.0)), log_x)
        .ok_or_else(|| format!("{id}: no point to plot{}", if log_x || log_y { " (none positive on the log axis)" } else { "" }))?;
    let yr = range(kept.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)), log_y)
        .ok_or_else(|| format!("{id}: no point to plot{}", if log_y { " (none positive on the log axis)" } else { "" }))?;
    let b = || builder(area, title);
    match (log_x, log_y) {
        (false, false) => draw_lines(b().build_cartesian_2d(xr.0..xr.1, yr.0..yr.1).map_err(e)?, x_label, y_label, &kept, markers, yr),
        (true, false) => draw_lines(b().build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1).map_err(e)?, x_label, y_label, &kept, markers, yr),
        (false, true) => draw_lines(b().build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale()).map_err(e)?, x_label, y_label, &kept, markers, yr),
        (true, true) => {
            draw_lines(b().build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale()).map_err(e)?, x_label, y_label, &kept, markers, yr)
        }
    }
}

fn draw_lines<'a, DB, X, Y>(
    mut chart: ChartContext<'a, DB, Cartesian2d<X, Y>>,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
    markers: &[(f64, String)],
    yr: (f64, f64),
) -> Res
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    mesh(&mut chart, x_label, y_label)?;
    let grey = RGBColor(110, 110, 110);
    for (x, label) in markers {
        chart.draw_series(LineSeries::new(vec![(*x, yr.0), (*x, yr.1)], grey.stroke_width(1))).map_err(e)?;
        if !label.is_empty() {
            chart
                .draw_series(std::iter::once(Text::new(label.clone(), (*x, yr.1), ("sans-serif", 11).into_font().color(&grey))))
                .map_err(e)?;
        }
    }
    for (i, (name, points)) in series.iter().enumerate() {
        let c = colour(i);
        let drawn = chart.draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(if series.len() > 1 { 1 } else { 2 }))).map_err(e)?;
        if !name.is_empty() {
            drawn.label(name.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
    }
    if series.iter().any(|(n, _)| !n.is_empty()) {
        legend(&mut chart)?;
    }
    Ok(())
}

/// Lines over shaded x intervals (each at least a pixel wide: outlined too), with points.
#[allow(clippy::too_many_arguments)]
fn shaded_traces<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    shaded: &[super::figure::Span],
    shaded_label: &str,
    points: Option<&Series>,
    id: &str,
) -> Res {
    let kept: Vec<(String, Vec<(f64, f64)>)> = series.iter().map(|s| (s.name.clone(), decimate(&s.x, &s.y))).collect();
    let xr = range(kept.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)), false).ok_or_else(|| format!("{id}: no point to plot"))?;
    let yr = range(kept.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)).chain(points.iter().flat_map(|s| s.y.iter().copied())), false)
        .ok_or_else(|| format!("{id}: no point to plot"))?;
    let mut chart = builder(area, title).build_cartesian_2d(xr.0..xr.1, yr.0..yr.1).map_err(e)?;
    mesh(&mut chart, x_label, y_label)?;
    let shade = RGBColor(255, 160, 60);
    let visible: Vec<(f64, f64)> = shaded.iter().map(|s| (s.from.max(xr.0), s.to.min(xr.1))).filter(|(a, b)| b >= a).collect();
    if !visible.is_empty() {
        chart
            .draw_series(visible.iter().map(|&(a, b)| Rectangle::new([(a, yr.0), (b, yr.1)], shade.mix(0.3).filled())))
            .map_err(e)?
            .label(shaded_label.to_string())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.mix(0.3).filled()));
        chart.draw_series(visible.iter().map(|&(a, b)| Rectangle::new([(a, yr.0), (b, yr.1)], shade.mix(0.5).stroke_width(1)))).map_err(e)?;
    }
    for (i, (name, pts)) in kept.iter().enumerate() {
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))
            .map_err(e)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    if let Some(p) = points {
        let c = RGBColor(200, 0, 0);
        chart
            .draw_series(p.x.iter().zip(&p.y).map(|(a, b)| Cross::new((*a, *b), 4, c.stroke_width(2))))
            .map_err(e)?
            .label(p.name.clone())
            .legend(move |(x, y)| Cross::new((x + 10, y), 4, c.stroke_width(2)));
    }
    legend(&mut chart)
}

#[allow(clippy::too_many_arguments)]
fn spectrogram<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    colour_label: &str,
    times: &[f64],
    frequencies: &[f64],
    power: &[Vec<f64>],
    log: bool,
) -> Res {
    // Cell edges halfway between centres.
    let edges = |c: &[f64]| -> Vec<f64> {
        if c.len() == 1 {
            return vec![c[0] - 0.5, c[0] + 0.5];
        }
        let mut v = Vec::with_capacity(c.len() + 1);
        v.push(c[0] - (c[1] - c[0]) / 2.0);
        for w in c.windows(2) {
            v.push((w[0] + w[1]) / 2.0);
        }
        v.push(c[c.len() - 1] + (c[c.len() - 1] - c[c.len() - 2]) / 2.0);
        v
    };
    let (te, fe) = (edges(times), edges(frequencies));
    let (ti, fi) = (blocks(times.len()), blocks(frequencies.len()));
    let value = |p: f64| if log { if p > 0.0 { Some(p.log10()) } else { None } } else { Some(p) };
    let mut cells = Vec::with_capacity(ti.len() * fi.len());
    for &(t0, t1) in &ti {
        for &(f0, f1) in &fi {
            let mut sum = 0.0;
            let mut n = 0;
            for row in &power[t0..t1] {
                for &p in &row[f0..f1] {
                    sum += p;
                    n += 1;
                }
            }
            cells.push(((te[t0], fe[f0]), (te[t1], fe[f1]), value(sum / n as f64)));
        }
    }
    let (vmin, vmax) = range(cells.iter().filter_map(|c| c.2), false).ok_or("no positive power to colour on a log scale")?;
    let width = root.dim_in_pixel().0;
    let (main, bar) = root.split_horizontally(width.saturating_sub(110));
    let mut chart = builder(&main, title).build_cartesian_2d(te[0]..te[te.len() - 1], fe[0]..fe[fe.len() - 1]).map_err(e)?;
    chart
        .draw_series(cells.iter().map(|(a, b, v)| {
            let c = match v {
                Some(v) => colour_map((v - vmin) / (vmax - vmin)),
                None => RGBColor(255, 255, 255),
            };
            Rectangle::new([*a, *b], c.filled())
        }))
        .map_err(e)?;
    let fmt = |v: &f64| tick(v);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    // Colour bar.
    let bar_label = if log { format!("log10 {colour_label}") } else { colour_label.to_string() };
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(8)
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(e)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|k| {
        let a = vmin + (vmax - vmin) * k as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour_map((k as f64 + 0.5) / steps as f64).filled())
    }))
    .map_err(e)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(bar_label)
        .y_label_formatter(&fmt)
        .y_labels(6)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 12))
        .draw()
        .map_err(e)
}

/// Index blocks [i0, i1) covering 0..n in at most MAX_CELLS blocks.
fn blocks(n: usize) -> Vec<(usize, usize)> {
    let k = n.div_ceil(MAX_CELLS).max(1);
    (0..n.div_ceil(k)).map(|b| (b * k, ((b + 1) * k).min(n))).collect()
}

/// A perceptually ordered colour map (viridis anchors, linear between them) for t in [0, 1].
pub fn colour_map(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] = [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let w = x - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * w).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Min-max decimation to at most [`MAX_POINTS`] points.
fn decimate(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= MAX_POINTS {
        return (0..n).map(|i| (x[i], y[i])).collect();
    }
    let buckets = MAX_POINTS / 2;
    let mut out = Vec::with_capacity(MAX_POINTS);
    for b in 0..buckets {
        let (i0, i1) = (b * n / buckets, ((b + 1) * n / buckets).max(b * n / buckets + 1));
        let (mut lo, mut hi) = (i0, i0);
        for i in i0..i1 {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, c) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    out
}

/// Axis range of the finite values (positive only for a log axis), padded by 5 % (or a
/// twentieth of the decades); a single value gets a unit-wide (or factor-2) range.
fn range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let pad = if b > a { 0.05 * (b - a) } else { 0.3 };
        Some((10f64.powf(a - pad), 10f64.powf(b + pad)))
    } else if hi > lo {
        let pad = 0.05 * (hi - lo);
        Some((lo - pad, hi + pad))
    } else {
        let half = (lo.abs() * 0.1).max(0.5);
        Some((lo - half, hi + half))
    }
}

/// Tick label: plain up to 4 decimals, scientific for very large or small magnitudes.
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" { "0".into() } else { s.to_string() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_extremes_of_every_bucket() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 0.01).sin()).collect();
        y[54_321] = 50.0;
        let d = decimate(&x, &y);
        assert!(d.len() <= MAX_POINTS);
        assert!(d.contains(&(54_321.0, 50.0)));
        assert!(d.windows(2).all(|w| w[1].0 > w[0].0));
    }

    #[test]
    fn ranges_and_ticks() {
        assert_eq!(range([1.0, 3.0].into_iter(), false), Some((0.9, 3.1)));
        assert_eq!(range([2.0].into_iter(), false), Some((1.5, 2.5)));
        assert_eq!(range([-1.0, 0.0].into_iter(), true), None);
        let (a, b) = range([1.0, 100.0, -5.0].into_iter(), true).unwrap();
        assert!((a - 10f64.powf(-0.1)).abs() < 1e-12 && (b - 10f64.powf(2.1)).abs() < 1e-9);
        assert_eq!(tick(&0.25), "0.25");
        assert_eq!(tick(&18_924_000.0), "1.9e7");
        assert_eq!(tick(&-0.0), "0");
        assert_eq!(blocks(450), (0..150).map(|b| (3 * b, 3 * b + 3)).collect::<Vec<_>>());
    }
}

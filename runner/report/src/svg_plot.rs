//! A small, dependency-free SVG line-plot writer for the reports: axes with "nice" ticks
//! (1, 2, 5 × 10^k), tick labels, axis labels with units, a title and a legend. Output is a
//! standalone SVG document with inline styles only (no fonts, scripts or links to fetch), and
//! the same input always gives the same bytes.

use std::fmt::Write as _;

/// Largest number of points kept per series (see [`decimate_min_max`]).
pub const MAX_POINTS_PER_SERIES: usize = 2000;

/// Stroke colours, chosen to stay distinguishable (Okabe–Ito palette plus black).
const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

const WIDTH: f64 = 760.0;
const HEIGHT: f64 = 320.0;
const LEFT: f64 = 78.0;
const TOP: f64 = 34.0;
const BOTTOM: f64 = 270.0;
/// Approximate advance of one legend character at font size 12, px.
const CHAR_WIDTH: f64 = 7.2;

/// How a series is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineStyle {
    Solid,
    Dashed,
    /// Dash pattern n of [`DASH_PATTERNS`] (n = 0 is solid): lines that overlap exactly, such
    /// as six equal leg lengths, still show every colour through the gaps.
    Pattern(usize),
}

/// `stroke-dasharray` values of [`LineStyle::Pattern`], each with gaps where the ones before
/// show through.
const DASH_PATTERNS: [&str; 6] = ["", "10 4", "3 5", "12 3 3 3", "6 8", "2 10"];

/// A signal whose span is below this fraction of its magnitude is drawn flat: its axis spans
/// at least this fraction (e.g. 25 µm around z = 0.25 m), and the plot says so.
const FLAT_FRACTION: f64 = 1e-4;

/// One named line of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    /// `(x, y)` in plot units, in x order.
    pub points: Vec<(f64, f64)>,
    pub style: LineStyle,
    /// Index into the palette; series with the same index share a colour.
    pub colour: usize,
}

/// A line plot: title, axis labels (with units) and series.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Keeps at most [`MAX_POINTS_PER_SERIES`] points: the samples are split into equal buckets and
/// each bucket keeps its minimum and its maximum (in time order), so peaks survive.
pub fn decimate_min_max(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= MAX_POINTS_PER_SERIES {
        return points.to_vec();
    }
    let bucket = points.len().div_ceil(MAX_POINTS_PER_SERIES / 2);
    let mut out = Vec::with_capacity(MAX_POINTS_PER_SERIES);
    for chunk in points.chunks(bucket) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out
}

/// Ticks covering `[min, max]`: a step of 1, 2 or 5 × 10^k giving about `target` intervals.
pub fn nice_ticks(min: f64, max: f64, target: usize) -> (Vec<f64>, f64) {
    let span = (max - min).abs().max(f64::MIN_POSITIVE);
    let raw = span / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * magnitude);
    let first = (min / step).ceil();
    let last = (max / step).floor();
    let ticks = (first as i64..=last as i64)
        .map(|i| {
            let v = i as f64 * step;
            // Snap values that are zero up to rounding.
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    (ticks, step)
}

/// A tick label with as many decimals as the step needs; scientific for very small or large
/// steps (an axis whose ticks that would not tell apart is an [`OffsetAxis`]).
pub fn tick_label(value: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    if !(1e-4..1e6).contains(&step) {
        let text = format!("{value:.1e}");
        if value == 0.0 {
            "0".to_string()
        } else {
            text
        }
    } else {
        format!("{value:.decimals$}")
    }
}

/// Ticks labelled as offsets from a round base value, "0.25 m +" over "−1 µm", "+2 µm", …:
/// used when the step is below 1e-4 and the values are 10 steps or more from zero, where
/// [`tick_label`]'s two significant digits would give every tick the same label.
#[derive(Debug, Clone, PartialEq)]
struct OffsetAxis {
    base: f64,
    /// The base as written, with its unit.
    base_text: String,
    /// Offsets are written in units of 10^exponent (a multiple of 3, ≤ 0).
    exponent: i32,
    /// The unit with its SI prefix ("µm"), or "×1e-6" without a unit.
    unit_text: String,
    decimals: usize,
}

impl OffsetAxis {
    /// The offset axis for `ticks` of `step` on an axis labelled `axis_label` ("name [unit]"),
    /// or `None` when plain labels tell the ticks apart.
    fn of(ticks: &[f64], step: f64, axis_label: &str) -> Option<OffsetAxis> {
        let largest = ticks.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        if step >= 1e-4 || largest < 10.0 * step || ticks.len() < 2 {
            return None;
        }
        let (lo, hi) = (ticks[0], ticks[ticks.len() - 1]);
        // A base rounded to ten times the ticks' range: offsets stay within a few ranges.
        let round_to = 10f64.powf(((hi - lo).max(step) * 10.0).log10().ceil());
        let base = ((lo + hi) / 2.0 / round_to).round() * round_to;
        let base_decimals = (-round_to.log10().round()).max(0.0) as usize;
        let mut base_text = format!("{base:.base_decimals$}");
        if base_text.contains('.') {
            base_text = base_text
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string();
        }
        let offsets_largest = ticks.iter().fold(0.0f64, |m, t| m.max((t - base).abs()));
        let exponent = ((offsets_largest.max(step).log10() / 3.0).floor() as i32 * 3).clamp(-15, 0);
        let scaled_step = step / 10f64.powi(exponent);
        let decimals = (-scaled_step.log10().floor()).max(0.0) as usize;
        let unit = axis_label
            .rsplit_once('[')
            .and_then(|(_, rest)| rest.strip_suffix(']'))
            .filter(|u| !u.is_empty());
        let prefix = match exponent {
            0 => "",
            -3 => "m",
            -6 => "µ",
            -9 => "n",
            -12 => "p",
            _ => "f",
        };
        let (base_text, unit_text) = match unit {
            Some(unit) => (format!("{base_text} {unit} +"), format!("{prefix}{unit}")),
            None => (format!("{base_text} +"), format!("×1e{exponent}")),
        };
        Some(OffsetAxis {
            base,
            base_text,
            exponent,
            unit_text,
            decimals,
        })
    }

    fn label(&self, value: f64) -> String {
        let scaled = (value - self.base) / 10f64.powi(self.exponent);
        let decimals = self.decimals;
        let text = format!("{scaled:+.decimals$}");
        // "+0", "-0.0" and the like read as 0.
        if text[1..].chars().all(|c| c == '0' || c == '.') {
            format!("0 {}", self.unit_text)
        } else {
            format!("{} {}", text.replacen('-', "−", 1), self.unit_text)
        }
    }
}

/// Writes `value` with an SI prefix and 2 significant digits ("4.0 µm"), for the flat note.
fn with_prefix(value: f64, unit: &str) -> String {
    let exponent = if value > 0.0 {
        ((value.log10() / 3.0).floor() as i32 * 3).clamp(-15, 0)
    } else {
        0
    };
    let prefix = match exponent {
        0 => "",
        -3 => "m",
        -6 => "µ",
        -9 => "n",
        -12 => "p",
        _ => "f",
    };
    let scaled = value / 10f64.powi(exponent);
    let decimals = if scaled >= 10.0 { 0 } else { 1 };
    format!("{scaled:.decimals$} {prefix}{unit}")
}

/// Escapes text for XML content and attribute values.
pub fn xml_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => {}
            c => out.push(c),
        }
    }
    out
}

/// A drawn plot's `<svg>` element, waiting for its clip path's id: the only part that differs
/// between the standalone file and the element report.html inlines.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnSvg {
    /// The element's text, cut where the clip id goes (twice, or never for a plot of no data).
    pieces: Vec<String>,
}

impl DrawnSvg {
    /// The `<svg>` element with its clip path named `clip_id` (unique in the document).
    pub fn element(&self, clip_id: &str) -> String {
        self.pieces.join(clip_id)
    }

    /// The standalone SVG document.
    pub fn document(&self) -> String {
        let mut svg = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        svg.push_str(&self.element("plot-area"));
        svg
    }
}

/// From this magnitude of 10 · value on, [`Tenths::of`] leaves the rounding to `format!`
/// (2^52: the fraction of a product is exact below it).
const FAST_TENTHS_LIMIT: f64 = 4_503_599_627_370_496.0;

/// A value rounded to tenths as `format!("{:.1}")` rounds it: its sign and the count of
/// tenths of its magnitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Tenths {
    negative: bool,
    count: u64,
}

impl Tenths {
    /// `value` in tenths, or `None` when only `format!` can round it. Rust rounds the exact
    /// binary value to tenths, ties to even. The product `10 · |value|` is the double nearest
    /// the exact one, and rounding is monotonic while every `k + 0.5` below 2^52 is a double:
    /// so the product lies on the same side of each tie as the exact value, or exactly on it.
    /// Only those (exact ties such as 0.25, and decimal near-ties such as 0.05 whose product
    /// rounds onto the tie) are left to `format!`, with the non-finite and huge values.
    fn of(value: f64) -> Option<Tenths> {
        let tenths = value.abs() * 10.0;
        let whole = tenths.floor();
        let fraction = tenths - whole; // exact below 2^52
        if !tenths.is_finite() || tenths >= FAST_TENTHS_LIMIT || fraction == 0.5 {
            return None;
        }
        Some(Tenths {
            negative: value.is_sign_negative(),
            count: whole as u64 + u64::from(fraction > 0.5),
        })
    }

    /// Appends the text `format!("{:.1}")` gives (`-0.0` for a negative value that rounds to
    /// zero, as Rust writes it).
    fn write(self, out: &mut Vec<u8>) {
        let mut digits = [0u8; 20];
        let mut at = digits.len();
        let mut units = self.count / 10;
        loop {
            at -= 1;
            digits[at] = b'0' + (units % 10) as u8;
            units /= 10;
            if units == 0 {
                break;
            }
        }
        out.reserve(digits.len() + 3);
        if self.negative {
            out.push(b'-');
        }
        // Byte by byte: a call to memcpy costs more than these few digits.
        for &digit in &digits[at..] {
            out.push(digit);
        }
        out.push(b'.');
        out.push(b'0' + (self.count % 10) as u8);
    }
}

/// Appends `value` as `format!("{value:.1}")` does, byte for byte: through [`Tenths`] where
/// it can, through `format!` where only it can tell.
fn push_tenths(out: &mut Vec<u8>, value: f64) {
    match Tenths::of(value) {
        Some(tenths) => tenths.write(out),
        None => out.extend_from_slice(format!("{value:.1}").as_bytes()),
    }
}

/// The `points` attribute of a polyline, `x,y` in pixels to a tenth, separated by spaces, as
/// `format!("{:.1},{:.1}")` writes them; a point on the same tenth of a pixel as the one before
/// adds nothing and is dropped.
#[derive(Debug, Default)]
struct PolylinePoints {
    text: Vec<u8>,
    /// The last point kept, when written through [`Tenths`] (its text follows from them).
    previous_tenths: Option<(Tenths, Tenths)>,
    /// Where the last point kept is in `text`.
    previous_text: std::ops::Range<usize>,
}

impl PolylinePoints {
    /// Empties it for the next polyline, keeping its buffer.
    fn clear(&mut self) {
        self.text.clear();
        self.previous_tenths = None;
        self.previous_text = 0..0;
    }

    fn push(&mut self, x_px: f64, y_px: f64) {
        let tenths = Tenths::of(x_px).zip(Tenths::of(y_px));
        // Two points written through `Tenths` compare by them, any other pair by its text.
        let both_tenths = tenths.is_some() && self.previous_tenths.is_some();
        if both_tenths && tenths == self.previous_tenths {
            return;
        }
        let start = self.text.len();
        if start > 0 {
            self.text.push(b' ');
        }
        let text_start = self.text.len();
        if let Some((x, y)) = tenths {
            x.write(&mut self.text);
            self.text.push(b',');
            y.write(&mut self.text);
        } else {
            push_tenths(&mut self.text, x_px);
            self.text.push(b',');
            push_tenths(&mut self.text, y_px);
        }
        if !both_tenths && self.text[self.previous_text.clone()] == self.text[text_start..] {
            self.text.truncate(start);
        } else {
            self.previous_text = text_start..self.text.len();
            self.previous_tenths = tenths;
        }
    }

    fn as_str(&self) -> &str {
        std::str::from_utf8(&self.text).expect("coordinates are ASCII")
    }
}

/// The smallest and the largest finite value, if there is one.
fn finite_bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    (lo <= hi).then_some((lo, hi))
}

/// The axis range of data in `[lo, hi]`: padded by 4 %, or widened when flat so that the
/// axis has a span.
fn padded_range((lo, hi): (f64, f64)) -> (f64, f64) {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-9 || span < 1e-15 {
        let pad = if scale > 0.0 { scale * 0.01 } else { 1.0 };
        (lo - pad, hi + pad)
    } else if span < scale * FLAT_FRACTION {
        // Barely moving: a minimum span, so that microns on 0.25 m do not fill the plot.
        let half = scale * FLAT_FRACTION / 2.0;
        let middle = (lo + hi) / 2.0;
        (middle - half, middle + half)
    } else {
        (lo - span * 0.04, hi + span * 0.04)
    }
}

/// "flat: varies by 4.0 µm" for data that moves, but by less than [`FLAT_FRACTION`] of its
/// magnitude; `None` otherwise (exact constants read as flat lines on their own).
fn flat_note((lo, hi): (f64, f64), axis_label: &str) -> Option<String> {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-9 || span < 1e-15 || span >= scale * FLAT_FRACTION {
        return None;
    }
    let unit = axis_label
        .rsplit_once('[')
        .and_then(|(_, rest)| rest.strip_suffix(']'))
        .unwrap_or("");
    Some(format!(
        "flat: varies by {} (under {} % of its magnitude)",
        with_prefix(span, unit),
        FLAT_FRACTION * 100.0
    ))
}

impl LinePlot {
    /// The `<svg>` element alone, for inlining into HTML; `clip_id` must be unique in the
    /// document.
    pub fn to_svg_element(&self, clip_id: &str) -> String {
        self.draw().element(clip_id)
    }

    /// Draws the plot once, for as many documents as need it ([`DrawnSvg`]).
    pub fn draw(&self) -> DrawnSvg {
        // The legend sits right of the plot area and is as wide as its longest label.
        let longest = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(0) as f64;
        let legend_x = (WIDTH - 44.0 - longest * CHAR_WIDTH).clamp(480.0, 640.0);
        let right = legend_x - 14.0;
        let mut svg = String::new();
        let _ = writeln!(
            svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {HEIGHT}" width="{WIDTH}" height="{HEIGHT}" font-family="DejaVu Sans, Arial, Helvetica, sans-serif" font-size="12" role="img" aria-label="{}">"#,
            xml_escape(&self.title)
        );
        let _ = writeln!(
            svg,
            r##"<rect x="0" y="0" width="{WIDTH}" height="{HEIGHT}" fill="#ffffff"/>"##
        );
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="20" text-anchor="middle" font-size="14" font-weight="bold">{}</text>"#,
            WIDTH / 2.0,
            xml_escape(&self.title)
        );
        let x_bounds = finite_bounds(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let y_bounds = finite_bounds(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        );
        let (Some(x_bounds), Some(y_bounds)) = (x_bounds, y_bounds) else {
            let _ = writeln!(
                svg,
                r#"<text x="{}" y="{}" text-anchor="middle">no data</text>"#,
                (LEFT + right) / 2.0,
                (TOP + BOTTOM) / 2.0
            );
            svg.push_str("</svg>\n");
            return DrawnSvg { pieces: vec![svg] };
        };
        // Time axes start where the data starts (no padding on the left/right).
        let (x_min, x_max) = if x_bounds.1 > x_bounds.0 {
            x_bounds
        } else {
            padded_range(x_bounds)
        };
        let (y_min, y_max) = padded_range(y_bounds);
        let px = |x: f64| LEFT + (x - x_min) / (x_max - x_min) * (right - LEFT);
        let py = |y: f64| BOTTOM - (y - y_min) / (y_max - y_min) * (BOTTOM - TOP);

        // Grid, ticks and tick labels.
        let (x_ticks, x_step) = nice_ticks(x_min, x_max, 8);
        let (y_ticks, y_step) = nice_ticks(y_min, y_max, 6);
        svg.push_str(r##"<g stroke="#dddddd" stroke-width="1">"##);
        svg.push('\n');
        for &x in &x_ticks {
            let _ = writeln!(
                svg,
                r#"<line x1="{0:.1}" y1="{TOP}" x2="{0:.1}" y2="{BOTTOM}"/>"#,
                px(x)
            );
        }
        for &y in &y_ticks {
            let _ = writeln!(
                svg,
                r#"<line x1="{LEFT}" y1="{0:.1}" x2="{right}" y2="{0:.1}"/>"#,
                py(y)
            );
        }
        svg.push_str("</g>\n");
        let _ = writeln!(
            svg,
            r##"<rect x="{LEFT}" y="{TOP}" width="{}" height="{}" fill="none" stroke="#333333"/>"##,
            right - LEFT,
            BOTTOM - TOP
        );
        svg.push_str(r##"<g fill="#222222">"##);
        svg.push('\n');
        for &x in &x_ticks {
            let _ = writeln!(
                svg,
                r##"<line x1="{0:.1}" y1="{BOTTOM}" x2="{0:.1}" y2="{1}" stroke="#333333"/><text x="{0:.1}" y="{2}" text-anchor="middle">{3}</text>"##,
                px(x),
                BOTTOM + 5.0,
                BOTTOM + 18.0,
                xml_escape(&tick_label(x, x_step))
            );
        }
        let offset_axis = OffsetAxis::of(&y_ticks, y_step, &self.y_label);
        for &y in &y_ticks {
            let label = match &offset_axis {
                Some(axis) => axis.label(y),
                None => tick_label(y, y_step),
            };
            let _ = writeln!(
                svg,
                r##"<line x1="{0}" y1="{1:.1}" x2="{LEFT}" y2="{1:.1}" stroke="#333333"/><text x="{2}" y="{3:.1}" text-anchor="end">{4}</text>"##,
                LEFT - 5.0,
                py(y),
                LEFT - 8.0,
                py(y) + 4.0,
                xml_escape(&label)
            );
        }
        if let Some(axis) = &offset_axis {
            let _ = writeln!(
                svg,
                r#"<text x="{}" y="{}" text-anchor="start">{}</text>"#,
                LEFT - 70.0,
                TOP - 6.0,
                xml_escape(&axis.base_text)
            );
        }
        if let Some(note) = flat_note(y_bounds, &self.y_label) {
            let _ = writeln!(
                svg,
                r#"<text x="{}" y="{}" font-style="italic">{}</text>"#,
                LEFT + 8.0,
                TOP + 16.0,
                xml_escape(&note)
            );
        }
        svg.push_str("</g>\n");
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (LEFT + right) / 2.0,
            BOTTOM + 38.0,
            xml_escape(&self.x_label)
        );
        let _ = writeln!(
            svg,
            r#"<text x="16" y="{0}" text-anchor="middle" transform="rotate(-90 16 {0})">{1}</text>"#,
            (TOP + BOTTOM) / 2.0,
            xml_escape(&self.y_label)
        );

        // Series, clipped to the plot area; the clip id goes between the pieces.
        let _ = write!(svg, r#"<clipPath id=""#);
        let mut pieces = vec![std::mem::take(&mut svg)];
        let _ = write!(
            svg,
            r#""><rect x="{LEFT}" y="{TOP}" width="{}" height="{}"/></clipPath>
<g clip-path="url(#"#,
            right - LEFT,
            BOTTOM - TOP
        );
        pieces.push(std::mem::take(&mut svg));
        svg.push_str(")\" fill=\"none\" stroke-width=\"1.6\">\n");
        // One buffer for every series' points, reused.
        let mut points = PolylinePoints::default();
        for series in &self.series {
            points.clear();
            for &(x, y) in series
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
            {
                points.push(px(x), py(y));
            }
            let _ = write!(
                svg,
                r#"<polyline stroke="{}"{} points=""#,
                PALETTE[series.colour % PALETTE.len()],
                dash(series.style),
            );
            svg.push_str(points.as_str());
            svg.push_str("\"/>\n");
        }
        svg.push_str("</g>\n");

        // Legend.
        for (i, series) in self.series.iter().enumerate() {
            let y = TOP + 8.0 + i as f64 * 18.0;
            let _ = writeln!(
                svg,
                r#"<line x1="{legend_x}" y1="{y}" x2="{}" y2="{y}" stroke="{}" stroke-width="2"{}/><text x="{}" y="{}">{}</text>"#,
                legend_x + 24.0,
                PALETTE[series.colour % PALETTE.len()],
                dash(series.style),
                legend_x + 30.0,
                y + 4.0,
                xml_escape(&series.label)
            );
        }
        svg.push_str("</svg>\n");
        pieces.push(svg);
        DrawnSvg { pieces }
    }
}

fn dash(style: LineStyle) -> String {
    match style {
        LineStyle::Solid => String::new(),
        LineStyle::Dashed => r#" stroke-dasharray="6 4""#.to_string(),
        LineStyle::Pattern(n) => match DASH_PATTERNS[n % DASH_PATTERNS.len()] {
            "" => String::new(),
            pattern => format!(r#" stroke-dasharray="{pattern}""#),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64: a seeded sequence of 64-bit values, the same on every run.
    fn splitmix(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn assert_tenths_like_format(value: f64) {
        let mut fast = Vec::new();
        push_tenths(&mut fast, value);
        let expected = format!("{value:.1}");
        assert_eq!(
            std::str::from_utf8(&fast).unwrap(),
            expected,
            "{value:e} (bits {:#x})",
            value.to_bits()
        );
    }

    #[test]
    fn tenths_are_written_exactly_as_format_writes_them() {
        let mut special = vec![
            0.0,
            -0.0,
            0.25,
            0.35,
            2.45,
            0.05,
            0.15,
            0.75,
            1.25,
            -0.25,
            -0.04,
            -0.05,
            -0.06,
            9.95,
            99.95,
            999.95,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            f64::MIN,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            FAST_TENTHS_LIMIT / 10.0,
            1e15,
            1e16,
            1e300,
        ];
        // Every tie and near-tie of tenths over and beyond the plot (-200 … 1000 px): the
        // exact binary ties (k/4 with odd k: 0.25, 0.75, …), the decimal ones that are not
        // exact in binary (0.35, 2.45, …) and their neighbouring doubles.
        for k in -4_000..=20_000 {
            for tie in [k as f64 / 20.0, k as f64 / 4.0, k as f64 * 0.05] {
                let mut v = tie;
                for _ in 0..3 {
                    v = v.next_down();
                }
                for _ in 0..7 {
                    special.push(v);
                    v = v.next_up();
                }
            }
        }
        special.iter().copied().for_each(assert_tenths_like_format);
        // Seeded sweep: uniform over the plot's pixel range and beyond, and log-uniform
        // magnitudes of both signs from 1e-12 to 1e18 (past the fast path's limit).
        let mut state = 0x005E_ED0F_7E47;
        for _ in 0..100_000 {
            let unit = (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
            assert_tenths_like_format(-300.0 + 1400.0 * unit);
            let exponent = -12.0 + 30.0 * unit;
            let sign = if splitmix(&mut state) & 1 == 0 {
                1.0
            } else {
                -1.0
            };
            assert_tenths_like_format(sign * 10f64.powf(exponent));
            assert_tenths_like_format(f64::from_bits(splitmix(&mut state)));
        }
    }

    #[test]
    fn polyline_points_are_the_formatted_points_without_repeats() {
        // Pixel values that format alike through both paths: 100.05 goes to `format!` (its
        // product rounds onto the tie 1000.5) and writes "100.0", like 100.0 and 99.96 do.
        let values = [
            100.0,
            100.05,
            99.96,
            100.04,
            100.25,
            100.2,
            100.15,
            0.05,
            0.0,
            -0.0,
            -0.04,
            0.25,
            0.2,
            1e17,
            1e17 + 16.0,
            2.45,
            2.5,
        ];
        let mut state = 7;
        for _ in 0..2000 {
            let count = (splitmix(&mut state) % 12) as usize;
            let pairs: Vec<(f64, f64)> = (0..count)
                .map(|_| {
                    let mut pick = || values[(splitmix(&mut state) % values.len() as u64) as usize];
                    (pick(), pick())
                })
                .collect();
            // What the plot wrote before: `format!` per point, a repeat of the last one dropped.
            let mut expected = String::new();
            let mut previous = String::new();
            for (x, y) in &pairs {
                let point = format!("{x:.1},{y:.1}");
                if point != previous {
                    expected.push_str(&point);
                    expected.push(' ');
                    previous = point;
                }
            }
            let mut points = PolylinePoints::default();
            points.push(1.0, 1.0);
            points.clear();
            for &(x, y) in &pairs {
                points.push(x, y);
            }
            assert_eq!(points.as_str(), expected.trim_end(), "{pairs:?}");
        }
    }

    #[test]
    fn the_file_and_the_inlined_element_differ_only_in_the_clip_id() {
        let plot = LinePlot {
            title: "t".into(),
            x_label: "t [s]".into(),
            y_label: "z [m]".into(),
            series: vec![Series {
                label: "z".into(),
                // The second point lands on the first one's tenth of a pixel: dropped.
                points: vec![
                    (0.0, 0.0),
                    (1e-6, 0.0),
                    (1.0, 1.0),
                    (2.0, f64::NAN),
                    (3.0, 0.5),
                ],
                style: LineStyle::Solid,
                colour: 0,
            }],
        };
        let drawn = plot.draw();
        let element = drawn.element("clip-z");
        assert_eq!(element.matches("clip-z").count(), 2, "{element}");
        assert!(element.contains(r#"<clipPath id="clip-z">"#));
        assert!(element.contains(r#"<g clip-path="url(#clip-z)" fill="none""#));
        assert_eq!(
            drawn.document(),
            format!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{}",
                element.replace("clip-z", "plot-area")
            )
        );
        let points = element
            .split(r#"points=""#)
            .nth(1)
            .and_then(|rest| rest.split('"').next())
            .unwrap();
        assert_eq!(points.split(' ').count(), 3, "{points}");
        let empty = LinePlot {
            series: vec![],
            ..plot
        };
        let drawn = empty.draw();
        assert!(drawn.element("unused").contains(">no data</text>"));
        assert!(!drawn.element("unused").contains("unused"));
    }

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let (ticks, step) = nice_ticks(0.2487, 0.2499, 6);
        assert!((step - 0.0002).abs() < 1e-15, "{step}");
        assert!(ticks.first().unwrap() >= &0.2487 && ticks.last().unwrap() <= &0.2499);
        assert_eq!(tick_label(ticks[0], step), "0.2488");
        let (ticks, step) = nice_ticks(0.0, 2.0, 8);
        assert_eq!(step, 0.5);
        assert_eq!(ticks, vec![0.0, 0.5, 1.0, 1.5, 2.0]);
        assert_eq!(tick_label(1.0, step), "1.0");
    }

    /// Microns around 0.25 m: the plain labels would all read 2.5e-1; the offset axis writes
    /// "0.25 m +" once and each tick in µm.
    #[test]
    fn ticks_far_from_zero_are_labelled_as_offsets() {
        let (ticks, step) = nice_ticks(0.249_99, 0.250_015, 6);
        let plain: Vec<String> = ticks.iter().map(|&t| tick_label(t, step)).collect();
        assert!(plain.iter().all(|l| l == "2.5e-1"), "{plain:?}");
        let axis = OffsetAxis::of(&ticks, step, "pose.z [m]").expect("an offset axis");
        assert_eq!(axis.base_text, "0.25 m +");
        let labels: Vec<String> = ticks.iter().map(|&t| axis.label(t)).collect();
        assert_eq!(
            labels,
            ["−10 µm", "−5 µm", "0 µm", "+5 µm", "+10 µm", "+15 µm"]
        );
        // Without a unit, a power of ten.
        let axis = OffsetAxis::of(&ticks, step, "pose.z").unwrap();
        assert_eq!(axis.label(ticks[3]), "+5 ×1e-6");
        // Near zero, or with a coarse step, plain labels do.
        assert!(OffsetAxis::of(&[0.0, 5e-6, 1e-5], 5e-6, "e [m]").is_none());
        assert!(OffsetAxis::of(&[0.24, 0.25, 0.26], 0.01, "z [m]").is_none());
    }

    #[test]
    fn a_barely_moving_signal_gets_the_minimum_span_and_a_flat_note() {
        let (lo, hi) = padded_range((0.25, 0.250_004));
        assert!(
            ((hi - lo) - 0.250_004 * FLAT_FRACTION).abs() < 1e-15,
            "{lo} {hi}"
        );
        assert!(lo < 0.25 && hi > 0.250_004);
        assert_eq!(
            flat_note((0.25, 0.250_004), "pose.z [m]").as_deref(),
            Some("flat: varies by 4.0 µm (under 0.01 % of its magnitude)")
        );
        // Moving signals and exact constants get no note; a step keeps its 4 % padding.
        assert_eq!(flat_note((0.25, 0.26), "pose.z [m]"), None);
        assert_eq!(flat_note((1.0, 1.0), "v [V]"), None);
        let (lo, hi) = padded_range((0.25, 0.26));
        assert!((lo - 0.2496).abs() < 1e-12 && (hi - 0.2604).abs() < 1e-12);
    }

    #[test]
    fn leg_patterns_differ_and_start_solid() {
        assert_eq!(dash(LineStyle::Pattern(0)), "");
        let patterns: std::collections::BTreeSet<String> =
            (0..6).map(|n| dash(LineStyle::Pattern(n))).collect();
        assert_eq!(patterns.len(), 6);
        assert_eq!(dash(LineStyle::Dashed), r#" stroke-dasharray="6 4""#);
    }

    #[test]
    fn decimation_bounds_points_and_keeps_extremes() {
        let points: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64, if i == 54_321 { 70.0 } else { (i % 10) as f64 }))
            .collect();
        let kept = decimate_min_max(&points);
        assert!(kept.len() <= MAX_POINTS_PER_SERIES);
        assert!(kept.contains(&(54_321.0, 70.0)));
        assert!(kept.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn svg_has_axes_labels_legend_and_escapes_text() {
        let plot = LinePlot {
            title: "z <rise> & fall".into(),
            x_label: "t [s]".into(),
            y_label: "z [m]".into(),
            series: vec![Series {
                label: "pose.z".into(),
                points: vec![(0.0, 0.25), (1.0, 0.26)],
                style: LineStyle::Solid,
                colour: 0,
            }],
        };
        let svg = plot.draw().document();
        assert!(svg.contains("z &lt;rise&gt; &amp; fall"));
        assert!(svg.contains(">t [s]</text>") && svg.contains(">z [m]</text>"));
        assert!(svg.contains(">pose.z</text>"));
        assert!(svg.contains("<polyline"));
    }
}

//! Metrics, time series and the run summary written to `summary.json`; the convergence report of
//! `cargo xtask converge`.

use serde::Serialize;

/// One reported quantity, optionally checked against a reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metric {
    /// Name, e.g. `e(beta=0.3)`.
    pub name: String,
    /// Unit (`-` for dimensionless).
    pub unit: String,
    /// Measured value.
    pub value: f64,
    /// Reference value (null when there is none).
    pub reference: Option<f64>,
    /// `|value - reference| / |reference|`; for a zero reference, `|value|` (the metric is then
    /// itself a dimensionless error).
    pub rel_error: Option<f64>,
    /// The largest `rel_error` that passes.
    pub tolerance: Option<f64>,
    /// `rel_error <= tolerance`.
    pub pass: Option<bool>,
}

impl Metric {
    /// A metric without a reference.
    pub fn info(name: impl Into<String>, unit: impl Into<String>, value: f64) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            value,
            reference: None,
            rel_error: None,
            tolerance: None,
            pass: None,
        }
    }

    /// A metric checked against `reference` with relative `tolerance`.
    pub fn checked(
        name: impl Into<String>,
        unit: impl Into<String>,
        value: f64,
        reference: f64,
        tolerance: f64,
    ) -> Self {
        let rel = if reference == 0.0 {
            value.abs()
        } else {
            (value - reference).abs() / reference.abs()
        };
        let rel = if value.is_finite() {
            rel
        } else {
            f64::INFINITY
        };
        Self {
            name: name.into(),
            unit: unit.into(),
            value,
            reference: Some(reference),
            rel_error: Some(rel),
            tolerance: Some(tolerance),
            pass: Some(rel <= tolerance),
        }
    }

    /// A metric shown next to a reference but not judged (no tolerance).
    pub fn compared(
        name: impl Into<String>,
        unit: impl Into<String>,
        value: f64,
        reference: f64,
    ) -> Self {
        let mut m = Self::checked(name, unit, value, reference, f64::INFINITY);
        m.tolerance = None;
        m.pass = None;
        m
    }

    /// A metric checked against a literature range `(low, high)`: the reference is the midpoint
    /// and the tolerance the half-width relative to it, so `pass` means inside the range.
    pub fn in_range(
        name: impl Into<String>,
        unit: impl Into<String>,
        value: f64,
        range: (f64, f64),
    ) -> Self {
        let mid = 0.5 * (range.0 + range.1);
        let half = 0.5 * (range.1 - range.0);
        let mut m = Self::checked(name, unit, value, mid, half / mid.abs());
        m.pass = Some(value >= range.0 && value <= range.1);
        m
    }
}

/// What a case reports after its run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CaseOutcome {
    /// Steps taken (summed over sub-runs).
    pub steps: u64,
    /// Simulated time in s (summed over sub-runs).
    pub sim_time_s: f64,
    /// Particles (largest sub-run).
    pub particles: usize,
    /// Last time step in s.
    pub dt_s: f64,
    /// What set the last time step.
    pub dt_bound: String,
    /// Hash of the final particle state bits (all sub-runs).
    pub fingerprint: String,
    /// Metrics.
    pub metrics: Vec<Metric>,
    /// Time series the case declares (`cargo xtask run` writes each as CSV and PNG).
    pub series: Vec<Series>,
    /// Plots of several curves the case declares (`cargo xtask run` writes each as CSV and PNG).
    pub figures: Vec<Figure>,
    /// Other files for the run directory (e.g. `cracks.csv`).
    pub files: Vec<OutputFile>,
    /// Specimen maps (`cargo xtask run` draws each as `<name>.png`).
    pub maps: Vec<MapFigure>,
}

/// A colour, `[r, g, b]`.
pub type Colour = [u8; 3];

/// A picture of the specimen a case declares: disks, filled polygons and coloured segments at
/// equal scale (drawn in that order), with a legend.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MapFigure {
    /// File stem of its PNG.
    pub name: String,
    /// Title.
    pub title: String,
    /// Disks `(x, y, r)` in m and their fill.
    pub disks: Vec<((f64, f64, f64), Colour)>,
    /// Filled polygons (vertices in m).
    pub polygons: Vec<(Vec<(f64, f64)>, Colour)>,
    /// Straight lines (crack traces, stress ticks).
    pub segments: Vec<MapSegment>,
    /// Legend entries.
    pub legend: Vec<(String, Colour)>,
}

/// A straight line of a [`MapFigure`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSegment {
    /// One end, m.
    pub a: (f64, f64),
    /// The other end, m.
    pub b: (f64, f64),
    /// Its colour.
    pub colour: Colour,
    /// Its width, pixels.
    pub width_px: u32,
}

/// A file a case hands to the runner for the run directory.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OutputFile {
    /// File name (no directory), e.g. `cracks.csv`.
    pub name: String,
    /// Its content.
    pub text: String,
}

/// The largest number of points a case keeps in one series ([`subsample`]).
pub const MAX_SERIES_POINTS: usize = 2000;

/// A named quantity with its unit (`-` for dimensionless).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantity {
    /// What it is, e.g. `time`.
    pub name: String,
    /// Unit, e.g. `s`.
    pub unit: String,
}

impl Quantity {
    /// `name [unit]`, or the name alone when dimensionless.
    pub fn label(&self) -> String {
        if self.unit.is_empty() || self.unit == "-" {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }
}

/// A time series (or any y-against-x curve) a case reports besides its metrics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// File stem of its CSV and PNG, e.g. `kinetic-energy` (letters, digits, `-`, `_`, `.`).
    pub name: String,
    /// Title of the plot.
    pub title: String,
    /// Horizontal quantity.
    pub x: Quantity,
    /// Vertical quantity.
    pub y: Quantity,
    /// Plot y on a logarithmic axis (points with y <= 0 are then left out of the plot, not the CSV).
    pub log_y: bool,
    /// The points `(x, y)`, in order.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series on linear axes; `x` and `y` are `(name, unit)`.
    pub fn new(
        name: impl Into<String>,
        title: impl Into<String>,
        x: (&str, &str),
        y: (&str, &str),
        points: Vec<(f64, f64)>,
    ) -> Self {
        let q = |(n, u): (&str, &str)| Quantity {
            name: n.into(),
            unit: u.into(),
        };
        Self {
            name: name.into(),
            title: title.into(),
            x: q(x),
            y: q(y),
            log_y: false,
            points,
        }
    }

    /// The same series with a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// The same series with at most `max` points ([`subsample`]).
    pub fn subsampled(mut self, max: usize) -> Self {
        self.points = subsample(&self.points, max);
        self
    }

    /// The series as CSV: a header `x name [unit],y name [unit]`, then one row per point with
    /// the shortest exponent form that reads back to the same number.
    pub fn to_csv(&self) -> String {
        let mut s = format!(
            "{},{}\n",
            csv_field(&self.x.label()),
            csv_field(&self.y.label())
        );
        for &(x, y) in &self.points {
            s += &format!("{x:e},{y:e}\n");
        }
        s
    }
}

/// How a curve of a [`Figure`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum CurveStyle {
    /// A solid line in the curve's own colour (a reference or a model curve).
    Line,
    /// A marker at each point, no line (measured values).
    Points,
    /// A thin dashed grey line (a secondary reference).
    Dashed,
}

/// One named curve of a [`Figure`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureCurve {
    /// Legend entry, and the `curve` column of the CSV.
    pub label: String,
    /// How it is drawn.
    pub style: CurveStyle,
    /// The points `(x, y)`, in order.
    pub points: Vec<(f64, f64)>,
}

/// A plot of several curves against one x (measured points and references together), which a
/// case reports besides its metrics and single [`Series`]. `cargo xtask run` writes it as
/// `<name>.csv` (one row per point: `curve,x,y`) and `<name>.png`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// File stem of its CSV and PNG (letters, digits, `-`, `_`, `.`).
    pub name: String,
    /// Title of the plot.
    pub title: String,
    /// Horizontal quantity.
    pub x: Quantity,
    /// Vertical quantity.
    pub y: Quantity,
    /// Plot x on a logarithmic axis (points with x <= 0 are then left out of the plot, not the
    /// CSV).
    pub log_x: bool,
    /// Plot y on a logarithmic axis (likewise).
    pub log_y: bool,
    /// The curves, drawn in order.
    pub curves: Vec<FigureCurve>,
}

impl Figure {
    /// A figure on linear axes without curves; `x` and `y` are `(name, unit)`.
    pub fn new(
        name: impl Into<String>,
        title: impl Into<String>,
        x: (&str, &str),
        y: (&str, &str),
    ) -> Self {
        let q = |(n, u): (&str, &str)| Quantity {
            name: n.into(),
            unit: u.into(),
        };
        Self {
            name: name.into(),
            title: title.into(),
            x: q(x),
            y: q(y),
            log_x: false,
            log_y: false,
            curves: vec![],
        }
    }

    /// The same figure with a logarithmic x axis.
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }

    /// The same figure with a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// The same figure with one more curve.
    pub fn curve(
        mut self,
        label: impl Into<String>,
        style: CurveStyle,
        points: Vec<(f64, f64)>,
    ) -> Self {
        self.curves.push(FigureCurve {
            label: label.into(),
            style,
            points,
        });
        self
    }

    /// The figure as CSV in long form: a header `curve,x name [unit],y name [unit]`, then one row
    /// per point, curve after curve, with the curve's label and the shortest exponent form of
    /// each number that reads back to the same value.
    pub fn to_csv(&self) -> String {
        let mut s = format!(
            "curve,{},{}\n",
            csv_field(&self.x.label()),
            csv_field(&self.y.label())
        );
        for c in &self.curves {
            let label = csv_field(&c.label);
            for &(x, y) in &c.points {
                s += &format!("{label},{x:e},{y:e}\n");
            }
        }
        s
    }
}

/// `n` (>= 2) points log-spaced from `lo` to `hi` (both > 0), ends included exactly.
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    let (a, b) = (lo.ln(), hi.ln());
    (0..n)
        .map(|k| match k {
            0 => lo,
            k if k == n - 1 => hi,
            k => (a + (b - a) * k as f64 / (n - 1) as f64).exp(),
        })
        .collect()
}

/// At most `max` (>= 2) of `points`, evenly spaced by index, always keeping the first and last.
pub fn subsample<T: Copy>(points: &[T], max: usize) -> Vec<T> {
    let n = points.len();
    let max = max.max(2);
    if n <= max {
        return points.to_vec();
    }
    (0..max)
        .map(|k| points[((k as f64) * (n - 1) as f64 / (max - 1) as f64).round() as usize])
        .collect()
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// What a run's judged metrics say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// At least one metric was judged and every judged metric passed.
    Pass,
    /// A judged metric failed.
    Fail,
    /// No metric was judged (every metric is shown only): the run says nothing about passing.
    NotJudged,
}

impl Verdict {
    /// The verdict of `metrics`: `Fail` if any judged metric failed, `NotJudged` if none was
    /// judged, else `Pass`.
    pub fn of(metrics: &[Metric]) -> Self {
        if metrics.iter().any(|m| m.pass == Some(false)) {
            Verdict::Fail
        } else if metrics.iter().any(|m| m.pass.is_some()) {
            Verdict::Pass
        } else {
            Verdict::NotJudged
        }
    }

    /// `PASS`, `FAIL` or `NOT JUDGED`, as the command line prints it.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Pass => "PASS",
            Verdict::Fail => "FAIL",
            Verdict::NotJudged => "NOT JUDGED",
        }
    }
}

/// The `summary.json` of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Case name.
    pub case: String,
    /// Wall-clock time of the run in s.
    pub wall_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time in s.
    pub sim_time_s: f64,
    /// Particle count.
    pub particles: usize,
    /// Worker threads.
    pub threads: usize,
    /// Time step in s.
    pub dt_s: f64,
    /// Which stage or limit set the step.
    pub dt_bound: String,
    /// Hash of the final state bits.
    pub fingerprint: String,
    /// Metrics.
    pub metrics: Vec<Metric>,
    /// [`Verdict::of`] the metrics when the run ended.
    pub verdict: Verdict,
    /// The case's time series (not in `summary.json`: each goes to its own CSV file).
    #[serde(skip)]
    pub series: Vec<Series>,
    /// The case's figures of several curves (not in `summary.json`: each goes to its own CSV
    /// file).
    #[serde(skip)]
    pub figures: Vec<Figure>,
    /// The case's other files for the run directory (not in `summary.json`).
    #[serde(skip)]
    pub files: Vec<OutputFile>,
    /// The case's specimen maps (not in `summary.json`: each is drawn as a PNG).
    #[serde(skip)]
    pub maps: Vec<MapFigure>,
}

impl RunSummary {
    /// The verdict of the metrics.
    pub fn verdict(&self) -> Verdict {
        Verdict::of(&self.metrics)
    }

    /// True when at least one metric was judged and every judged metric passed (a run that
    /// judges nothing has not passed: [`Verdict::NotJudged`]).
    pub fn passed(&self) -> bool {
        self.verdict() == Verdict::Pass
    }

    /// The metrics as an aligned text table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<40} {:>14} {:>6} {:>14} {:>10} {:>10} {:>5}\n",
            "metric", "value", "unit", "reference", "rel_error", "tolerance", "pass"
        );
        let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.6e}"));
        for m in &self.metrics {
            s += &format!(
                "{:<40} {:>14.6e} {:>6} {:>14} {:>10} {:>10} {:>5}\n",
                m.name,
                m.value,
                m.unit,
                f(m.reference),
                m.rel_error.map_or("-".into(), |v| format!("{v:.2e}")),
                m.tolerance.map_or("-".into(), |v| format!("{v:.2e}")),
                match m.pass {
                    Some(true) => "ok",
                    Some(false) => "FAIL",
                    None => "-",
                }
            );
        }
        s
    }
}

/// Errors below this are at round-off: no order of convergence is read from them.
pub const ROUND_OFF: f64 = 1e-13;

/// Round-off accumulated per step, relative (about 4.5 machine epsilons): a run of N steps is at
/// round-off below `N * ROUND_OFF_PER_STEP` when that exceeds [`ROUND_OFF`] (see [`round_off`]).
pub const ROUND_OFF_PER_STEP: f64 = 1e-15;

/// The round-off floor of a relative error after `steps` steps:
/// `max(ROUND_OFF, steps * ROUND_OFF_PER_STEP)`. A quantity that the scheme conserves or
/// integrates exactly (momentum, a constant acceleration) accumulates rounding errors in
/// proportion to the step count, so its error grows as the step shrinks; below this floor no order
/// is read.
pub fn round_off(steps: u64) -> f64 {
    ROUND_OFF.max(steps as f64 * ROUND_OFF_PER_STEP)
}

/// The observed order of convergence between two levels of a ladder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Order {
    /// `ln(e_k / e_(k+1)) / ln(h_k / h_(k+1))`.
    Value(f64),
    /// An error below [`ROUND_OFF`]: the metric is exact to round-off at that level.
    RoundOff,
    /// No order: a missing or non-finite error, or equal resolutions.
    Undefined,
}

impl std::fmt::Display for Order {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Order::Value(p) => write!(f, "{p:.2}"),
            Order::RoundOff => write!(f, "n/a (at round-off)"),
            Order::Undefined => write!(f, "n/a"),
        }
    }
}

/// The observed order from errors `e = (e_k, e_(k+1))` at resolutions `h = (h_k, h_(k+1))`:
/// `ln(e_k / e_(k+1)) / ln(h_k / h_(k+1))` (positive when the error falls as h shrinks);
/// [`Order::RoundOff`] when either error is below its level's round-off `floor`.
pub fn observed_order(e: (Option<f64>, Option<f64>), h: (f64, f64), floor: (f64, f64)) -> Order {
    let (Some(a), Some(b)) = e else {
        return Order::Undefined;
    };
    if !(a.is_finite() && b.is_finite()) {
        return Order::Undefined;
    }
    if a.abs() < floor.0 || b.abs() < floor.1 {
        return Order::RoundOff;
    }
    let dh = (h.0 / h.1).ln();
    if !dh.is_finite() || dh == 0.0 {
        return Order::Undefined;
    }
    Order::Value((a.abs() / b.abs()).ln() / dh)
}

/// One level of a convergence ladder and its run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelRun {
    /// The level's `--set` assignments.
    pub assignments: Vec<String>,
    /// The value of the resolution parameter in the level's resolved scenario.
    pub h: f64,
    /// The run.
    pub summary: RunSummary,
}

/// The result of `cargo xtask converge`: a case run on each level of its ladder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergenceReport {
    /// Case name.
    pub case: String,
    /// Dotted path of the resolution parameter h.
    pub parameter: String,
    /// The levels, coarse to fine, as declared.
    pub levels: Vec<LevelRun>,
}

impl ConvergenceReport {
    /// Every metric name, in order of first appearance over the levels.
    pub fn metric_names(&self) -> Vec<String> {
        let mut out: Vec<String> = vec![];
        for l in &self.levels {
            for m in &l.summary.metrics {
                if !out.contains(&m.name) {
                    out.push(m.name.clone());
                }
            }
        }
        out
    }

    /// The metrics with a reference (a relative error) at some level.
    pub fn checked_metrics(&self) -> Vec<String> {
        self.metric_names()
            .into_iter()
            .filter(|n| self.errors(n).iter().any(|e| e.is_some()))
            .collect()
    }

    fn metric(&self, level: usize, name: &str) -> Option<&Metric> {
        self.levels[level]
            .summary
            .metrics
            .iter()
            .find(|m| m.name == name)
    }

    /// The relative error of metric `name` at each level.
    pub fn errors(&self, name: &str) -> Vec<Option<f64>> {
        (0..self.levels.len())
            .map(|k| self.metric(k, name).and_then(|m| m.rel_error))
            .collect()
    }

    /// The round-off floor of level `k` ([`round_off`] of its step count).
    pub fn round_off(&self, k: usize) -> f64 {
        round_off(self.levels[k].summary.steps)
    }

    /// True when the error of metric `name` at level `k` is below the level's round-off floor.
    pub fn at_round_off(&self, k: usize, name: &str) -> bool {
        self.errors(name)[k].is_some_and(|e| e.abs() < self.round_off(k))
    }

    fn order_between(&self, name: &str, i: usize, j: usize) -> Order {
        let e = self.errors(name);
        observed_order(
            (e[i], e[j]),
            (self.levels[i].h, self.levels[j].h),
            (self.round_off(i), self.round_off(j)),
        )
    }

    /// The observed order of metric `name` between each pair of consecutive levels.
    pub fn orders(&self, name: &str) -> Vec<Order> {
        (1..self.levels.len())
            .map(|k| self.order_between(name, k - 1, k))
            .collect()
    }

    /// The observed order of metric `name` between the coarsest and the finest level (less
    /// sensitive than consecutive levels to an error that scatters about its trend).
    pub fn overall_order(&self, name: &str) -> Order {
        let n = self.levels.len();
        if n < 2 {
            return Order::Undefined;
        }
        self.order_between(name, 0, n - 1)
    }

    /// The keys the levels assign, in order of first appearance.
    fn keys(&self) -> Vec<String> {
        let mut out: Vec<String> = vec![];
        for l in &self.levels {
            for a in &l.assignments {
                let k = a.split('=').next().unwrap_or("").trim().to_string();
                if !out.contains(&k) {
                    out.push(k);
                }
            }
        }
        out
    }

    /// `convergence.csv`: one row per level with the level index, each assigned value, the
    /// resolution parameter (when no level assigns it), dt_s, wall_s, steps, then the value and
    /// relative error of every metric (empty where there is none).
    pub fn to_csv(&self) -> String {
        let keys = self.keys();
        let mut head = vec!["level".to_string()];
        head.extend(keys.iter().cloned());
        if !keys.contains(&self.parameter) {
            head.push(self.parameter.clone());
        }
        head.extend(["dt_s", "wall_s", "steps"].map(String::from));
        let names = self.metric_names();
        for n in &names {
            head.push(format!("{n} value"));
            head.push(format!("{n} rel_error"));
        }
        let mut s = head
            .iter()
            .map(|h| csv_field(h))
            .collect::<Vec<_>>()
            .join(",")
            + "\n";
        let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
        for (k, l) in self.levels.iter().enumerate() {
            let mut row = vec![k.to_string()];
            for key in &keys {
                let v = l
                    .assignments
                    .iter()
                    .rev()
                    .find(|a| a.split('=').next().unwrap_or("").trim() == key)
                    .and_then(|a| a.split_once('=').map(|x| x.1.trim().to_string()))
                    .unwrap_or_default();
                row.push(csv_field(&v));
            }
            if !keys.contains(&self.parameter) {
                row.push(format!("{:e}", l.h));
            }
            row.push(format!("{:e}", l.summary.dt_s));
            row.push(format!("{:e}", l.summary.wall_s));
            row.push(l.summary.steps.to_string());
            for n in &names {
                let m = self.metric(k, n);
                row.push(num(m.map(|m| m.value)));
                row.push(num(m.and_then(|m| m.rel_error)));
            }
            s += &(row.join(",") + "\n");
        }
        s
    }

    /// The report as text: the levels (h, dt, steps, wall time), then for each metric with a
    /// reference its relative error at every level, its value at every level with the relative
    /// difference from the finest level, and the observed order between levels.
    pub fn table(&self) -> String {
        let mut s = format!(
            "convergence of {} in {} ({} levels)\n{:>5} {:>14} {:>12} {:>10} {:>10}\n",
            self.case,
            self.parameter,
            self.levels.len(),
            "level",
            "h",
            "dt_s",
            "steps",
            "wall_s"
        );
        for (k, l) in self.levels.iter().enumerate() {
            s += &format!(
                "{k:>5} {:>14.4e} {:>12.4e} {:>10} {:>10.3}\n",
                l.h, l.summary.dt_s, l.summary.steps, l.summary.wall_s
            );
        }
        let n = self.levels.len();
        s += &format!("\n{:<40} relative error at levels 0..{}\n", "metric", n - 1);
        for name in self.checked_metrics() {
            let e = self.errors(&name);
            let cells: Vec<String> = e
                .iter()
                .map(|e| e.map_or("-".to_string(), |v| format!("{v:.3e}")))
                .collect();
            s += &format!("{name:<40} {}\n", cells.join(" "));
        }
        // the ladder's own answer: each metric's value, and its change against the finest level
        // (the converged value a ladder of a physical parameter such as a loading rate is read
        // against, whatever the reference says)
        s += &format!(
            "\n{:<40} value at levels 0..{} / relative difference from level {}\n",
            "metric",
            n - 1,
            n - 1
        );
        for name in self.checked_metrics() {
            let values: Vec<Option<f64>> = (0..n)
                .map(|k| self.metric(k, &name).map(|m| m.value))
                .collect();
            let last = values[n - 1];
            let cells: Vec<String> = values
                .iter()
                .map(|v| match (v, last) {
                    (Some(v), Some(l)) if l != 0.0 && l.is_finite() && v.is_finite() => {
                        format!("{v:.4e} ({:+.2e})", v / l - 1.0)
                    }
                    (Some(v), _) => format!("{v:.4e} (-)"),
                    (None, _) => "-".to_string(),
                })
                .collect();
            s += &format!("{name:<40} {}\n", cells.join(" "));
        }
        s += &format!(
            "\n{:<40} observed order ln(e_k/e_k+1)/ln(h_k/h_k+1) between levels k, k+1\n{:<40} (n/a at round-off: error < max(1e-13, steps x 1e-15))\n",
            "metric", ""
        );
        for name in self.checked_metrics() {
            let cells: Vec<String> = self
                .orders(&name)
                .iter()
                .enumerate()
                .map(|(k, o)| format!("{k}-{}: {o}", k + 1))
                .collect();
            s += &format!(
                "{name:<40} {}  (overall 0-{}: {})\n",
                cells.join("  "),
                n - 1,
                self.overall_order(&name)
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checked_is_relative_and_absolute_for_a_zero_reference() {
        let m = Metric::checked("x", "-", 1.05, 1.0, 0.1);
        assert!((m.rel_error.unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(m.pass, Some(true));
        let m = Metric::checked("x", "-", -1.2, -1.0, 0.1);
        assert!((m.rel_error.unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(m.pass, Some(false));
        // a zero reference: the value itself is the error
        let m = Metric::checked("drift", "-", -3e-13, 0.0, 1e-12);
        assert_eq!(m.rel_error, Some(3e-13));
        assert_eq!(m.pass, Some(true));
        let m = Metric::checked("drift", "-", 2e-12, 0.0, 1e-12);
        assert_eq!(m.pass, Some(false));
        // the tolerance is inclusive
        assert_eq!(Metric::checked("x", "-", 1.5, 1.0, 0.5).pass, Some(true));
    }

    #[test]
    fn a_non_finite_value_or_tolerance_fails() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let m = Metric::checked("x", "-", v, 1.0, 1e9);
            assert_eq!(m.pass, Some(false), "{v}");
            assert_eq!(m.rel_error, Some(f64::INFINITY));
            let m = Metric::checked("x", "-", v, 0.0, 1e9);
            assert_eq!(m.pass, Some(false), "{v} against 0");
        }
        // a missing tolerance given as NaN judges nothing as passed
        assert_eq!(
            Metric::checked("x", "-", 1.0, 1.0, f64::NAN).pass,
            Some(false)
        );
    }

    #[test]
    fn compared_and_info_are_not_judged() {
        let m = Metric::compared("x", "-", 5.0, 1.0);
        assert_eq!((m.tolerance, m.pass), (None, None));
        assert_eq!(m.rel_error, Some(4.0));
        let m = Metric::info("x", "-", f64::NAN);
        assert_eq!((m.reference, m.rel_error, m.pass), (None, None, None));
    }

    #[test]
    fn in_range_passes_inside_and_on_the_bounds_only() {
        let r = (4.0, 8.0);
        for (v, pass) in [
            (4.0, true),
            (6.0, true),
            (8.0, true),
            (3.99, false),
            (8.01, false),
        ] {
            assert_eq!(Metric::in_range("x", "-", v, r).pass, Some(pass), "{v}");
        }
        assert_eq!(Metric::in_range("x", "-", f64::NAN, r).pass, Some(false));
        let m = Metric::in_range("x", "-", 6.0, r);
        assert_eq!((m.reference, m.tolerance), (Some(6.0), Some(2.0 / 6.0)));
    }

    fn summary(metrics: Vec<Metric>) -> RunSummary {
        RunSummary {
            case: "t".into(),
            wall_s: 0.0,
            steps: 0,
            sim_time_s: 0.0,
            particles: 0,
            threads: 1,
            dt_s: 0.0,
            dt_bound: String::new(),
            fingerprint: String::new(),
            verdict: Verdict::of(&metrics),
            metrics,
            series: vec![],
            figures: vec![],
            files: vec![],
            maps: vec![],
        }
    }

    #[test]
    fn a_run_passes_only_when_something_was_judged_and_nothing_failed() {
        let ok = Metric::checked("a", "-", 1.0, 1.0, 0.1);
        let bad = Metric::checked("b", "-", 2.0, 1.0, 0.1);
        let shown = Metric::compared("c", "-", 2.0, 1.0);
        let info = Metric::info("d", "-", 2.0);
        assert_eq!(summary(vec![]).verdict(), Verdict::NotJudged);
        assert_eq!(
            summary(vec![shown.clone(), info.clone()]).verdict(),
            Verdict::NotJudged
        );
        assert!(!summary(vec![shown.clone(), info.clone()]).passed());
        assert_eq!(
            summary(vec![ok.clone(), shown.clone()]).verdict(),
            Verdict::Pass
        );
        assert!(summary(vec![ok.clone(), info]).passed());
        assert_eq!(
            summary(vec![ok, bad.clone(), shown]).verdict(),
            Verdict::Fail
        );
        assert_eq!(summary(vec![bad]).verdict(), Verdict::Fail);
        assert_eq!(Verdict::NotJudged.label(), "NOT JUDGED");
        assert_eq!(
            serde_json::to_value(Verdict::NotJudged).unwrap(),
            serde_json::json!("not_judged")
        );
    }

    #[test]
    fn subsample_keeps_the_ends() {
        let v: Vec<usize> = (0..10_001).collect();
        let s = subsample(&v, 2000);
        assert_eq!(s.len(), 2000);
        assert_eq!((s[0], *s.last().unwrap()), (0, 10_000));
        assert!(s.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(subsample(&v[..5], 2000), v[..5].to_vec());
    }

    #[test]
    fn series_csv_has_units_and_round_trips() {
        let s = Series::new(
            "ke",
            "KE",
            ("time", "s"),
            ("kinetic energy, total", "J"),
            vec![(0.1, 1.0 / 3.0), (0.2, 1e-300)],
        );
        let csv = s.to_csv();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("time [s],\"kinetic energy, total [J]\""));
        let row: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(row, vec![0.1, 1.0 / 3.0]);
        assert_eq!(csv.lines().count(), 3);
    }

    #[test]
    fn figure_csv_is_long_form_with_labels() {
        let f = Figure::new("e-st", "e(St)", ("St", "-"), ("e/e_dry", "-"))
            .log_x()
            .curve(
                "mu = 0.001 Pa s",
                CurveStyle::Points,
                vec![(10.0, 0.0), (100.0, 0.9)],
            )
            .curve("fit, St_c = 10", CurveStyle::Line, vec![(1e3, 0.99)]);
        let csv = f.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines,
            vec![
                "curve,St,e/e_dry",
                "mu = 0.001 Pa s,1e1,0e0",
                "mu = 0.001 Pa s,1e2,9e-1",
                "\"fit, St_c = 10\",1e3,9.9e-1",
            ]
        );
        assert!(f.log_x && !f.log_y);
    }

    #[test]
    fn log_grid_spans_its_ends() {
        let g = log_grid(1.0, 2000.0, 241);
        assert_eq!(g.len(), 241);
        assert_eq!((g[0], g[240]), (1.0, 2000.0));
        assert!(g.windows(2).all(|w| w[1] > w[0]));
        let r = g[1] / g[0];
        assert!(g.windows(2).all(|w| (w[1] / w[0] / r - 1.0).abs() < 1e-12));
    }

    #[test]
    fn observed_orders() {
        let floor = (ROUND_OFF, ROUND_OFF);
        let o = observed_order((Some(4e-3), Some(1e-3)), (0.2, 0.1), floor);
        assert!(
            matches!(o, Order::Value(p) if (p - 2.0).abs() < 1e-12),
            "{o:?}"
        );
        assert_eq!(
            observed_order((Some(1e-15), Some(2e-16)), (0.2, 0.1), floor),
            Order::RoundOff
        );
        assert_eq!(
            observed_order(
                (Some(1e-11), Some(2e-11)),
                (0.2, 0.1),
                (round_off(10_000), round_off(20_000))
            ),
            Order::RoundOff
        );
        assert_eq!(
            observed_order((None, Some(1e-3)), (0.2, 0.1), floor),
            Order::Undefined
        );
        assert_eq!(Order::RoundOff.to_string(), "n/a (at round-off)");
    }
}

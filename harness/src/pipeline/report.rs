//! The report of a run or a review: the figures engineers look at (time traces of predicted
//! against measured force, spectra, spectrograms, cross-covariance against lag, peak pairs)
//! and a table of every reviewing figure, as one self-contained HTML page plus JSON and CSV.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde_json::json;

use super::run::RunResult;
use crate::master::TimeTable;
use crate::models::switching::SwitchingRun;
use crate::report::{Figure, Plot, Report, Series, Span, Table, WriteOptions};
use crate::review::{cross_covariance, find_peaks, pair_peaks, ReviewOptions, ReviewReport};
use crate::signal::spectrogram::{spectrogram, SpectrogramOptions};
use crate::signal::spectrum::{energy_spectrum, SpectrumOptions};
use crate::signal::Trace;

const KN: f64 = 1e-3;

fn kn(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x * KN).collect()
}

fn fmt<T>(f: &crate::review::Figure<T>, show: impl Fn(&T) -> String) -> String {
    match f {
        crate::review::Figure::Value(v) => show(v),
        crate::review::Figure::NotComputed { reason } => format!("not computed: {reason}"),
    }
}

/// The seven reviewing methods of thesis 6.2.1 as table rows, for each named review.
pub fn figure_rows(reviews: &[(&str, &ReviewReport)]) -> Vec<Vec<String>> {
    let mut rows = vec![{
        let mut h = vec!["reviewing method".to_string()];
        h.extend(reviews.iter().map(|(n, _)| n.to_string()));
        h
    }];
    let mut row = |name: &str, f: &dyn Fn(&ReviewReport) -> String| {
        let mut r = vec![name.to_string()];
        r.extend(reviews.iter().map(|(_, rep)| f(rep)));
        rows.push(r);
    };
    row("mean predicted / measured [kN]", &|r| format!("{:.1} / {:.1}", r.predicted.mean * KN, r.measured.mean * KN));
    row("maximum predicted / measured [kN]", &|r| format!("{:.1} / {:.1}", r.predicted.max * KN, r.measured.max * KN));
    row("minimum predicted / measured [kN]", &|r| format!("{:.1} / {:.1}", r.predicted.min * KN, r.measured.min * KN));
    row("1. normalised cross-covariance (lag [s], value)", &|r| {
        fmt(&r.cross_covariance, |c| format!("({:.1}, {:.3})", c.best_lag_s, c.best_value))
    });
    row("2. standard deviation predicted / measured [kN]", &|r| {
        fmt(&r.standard_deviation, |s| format!("{:.1} / {:.1}", s.predicted * KN, s.measured * KN))
    });
    row("peaks predicted / measured / paired", &|r| format!("{} / {} / {}", r.peaks.predicted, r.peaks.measured, r.peaks.paired));
    row("3. peak amplitude correlation", &|r| fmt(&r.peak_amplitude_correlation, |v| format!("{v:.3}")));
    row("4. mean peak amplitude difference [kN]", &|r| fmt(&r.mean_peak_amplitude_difference, |v| format!("{:.2}", v * KN)));
    row("5. mean peak time difference [s]", &|r| fmt(&r.mean_peak_time_difference, |v| format!("{v:.2}")));
    row("6. minimum distance, time & amplitude", &|r| fmt(&r.minimum_distance, |v| format!("{v:.1}")));
    row("7a. spectrum peak frequency predicted / measured [Hz]", &|r| {
        fmt(&r.spectrum, |s| format!("{:.4} / {:.4}", s.predicted.peak_frequency_hz, s.measured.peak_frequency_hz))
    });
    let correlation = |c: Option<f64>| c.map_or("-".to_string(), |v| format!("{v:.3}"));
    row("7b. spectrogram correlation: power maps / in-band energy per segment", &|r| {
        fmt(&r.spectrogram, |s| format!("{} / {}", correlation(s.map_correlation), correlation(s.band_energy_correlation)))
    });
    row("7b. mean dominant frequency predicted / measured [Hz]", &|r| {
        fmt(&r.spectrogram, |s| format!("{:.4} / {:.4}", s.predicted_mean_dominant_frequency_hz, s.measured_mean_dominant_frequency_hz))
    });
    rows
}

/// The standard figures comparing predictions with a measured trace.
pub fn comparison_figures(measured: &Trace, predictions: &[(&str, &Trace)], options: &ReviewOptions) -> Vec<Figure> {
    let mut figures = Vec::new();
    let mut series = vec![Series::uniform("measured", measured.t0, measured.dt, kn(&measured.values))];
    series.extend(predictions.iter().map(|(n, t)| Series::uniform(*n, t.t0, t.dt, kn(&t.values))));
    figures.push(
        Figure::new(
            "time-traces",
            "Total hang-off force: predicted against measured",
            Plot::TimeTraces { x_label: "time [s]".into(), y_label: "force [kN]".into(), series: series.clone() },
        )
        .with_caption("The whole record; the FL prediction starts at static equilibrium."),
    );
    // A ten-minute window, where individual waves can be seen.
    let window = (600.0 / measured.dt) as usize;
    if measured.len() > window {
        let cut: Vec<Series> = series.iter().map(|s| Series::new(s.name.clone(), s.x[..window].to_vec(), s.y[..window].to_vec())).collect();
        figures.push(Figure::new(
            "time-traces-zoom",
            "The first ten minutes",
            Plot::TimeTraces { x_label: "time [s]".into(), y_label: "force [kN]".into(), series: cut },
        ));
    }
    let spectra: Vec<Series> = std::iter::once(("measured", measured))
        .chain(predictions.iter().copied())
        .filter_map(|(n, t)| {
            let kn_trace = Trace::new(t.t0, t.dt, kn(&t.values));
            energy_spectrum(&kn_trace, &SpectrumOptions::default()).ok().map(|s| {
                let keep: Vec<usize> = (0..s.frequencies.len()).filter(|&i| s.frequencies[i] <= 0.5).collect();
                Series::new(n, keep.iter().map(|&i| s.frequencies[i]).collect(), keep.iter().map(|&i| s.density[i]).collect())
            })
        })
        .collect();
    if !spectra.is_empty() {
        figures.push(Figure::new(
            "spectra",
            "Energy density spectra (6 segments averaged, thesis eq. 5.2-5.3)",
            Plot::Spectrum { x_label: "frequency [Hz]".into(), y_label: "energy density [kN^2/Hz]".into(), series: spectra, log_y: true },
        ));
    }
    for (name, t) in std::iter::once(("measured", measured)).chain(predictions.iter().copied()) {
        let kn_trace = Trace::new(t.t0, t.dt, kn(&t.values));
        if let Ok(s) = spectrogram(&kn_trace, &SpectrogramOptions::default()) {
            figures.push(Figure::new(
                format!("spectrogram-{}", name.replace(' ', "-")),
                format!("Spectrogram, {name} (Hamming window, 50 % overlap)"),
                Plot::Spectrogram {
                    x_label: "time [s]".into(),
                    y_label: "frequency [Hz]".into(),
                    colour_label: "kN^2/Hz".into(),
                    times: s.times.clone(),
                    frequencies: s.frequencies.clone(),
                    power: s.power.clone(),
                    log: true,
                },
            ));
        }
    }
    for (name, t) in predictions {
        if let Ok(c) = cross_covariance(t, measured, options.max_lag_s.map(|s| (s / measured.dt) as usize).or(Some((120.0 / measured.dt) as usize))) {
            let lag: Vec<f64> = (0..c.values.len()).map(|i| c.lag(i) as f64 * c.dt).collect();
            let best = c.values.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| lag[i]);
            figures.push(Figure::new(
                format!("cross-covariance-{}", name.replace(' ', "-")),
                format!("Normalised cross-covariance, {name} against measured (negative lag: the prediction leads)"),
                Plot::CrossCovariance { x_label: "lag [s]".into(), y_label: "normalised covariance".into(), lag, values: c.values.clone(), best_lag: best },
            ));
        }
        let pairing = pair_peaks(
            &find_peaks(t, options.peak_threshold_above_mean),
            &find_peaks(measured, options.peak_threshold_above_mean),
            options.pairing_window_s,
        );
        if !pairing.pairs.is_empty() {
            figures.push(Figure::new(
                format!("peak-pairs-{}", name.replace(' ', "-")),
                format!("Paired peaks, {name}: predicted against measured amplitude"),
                Plot::PeakScatter {
                    x_label: "measured peak [kN]".into(),
                    y_label: "predicted peak [kN]".into(),
                    x: pairing.pairs.iter().map(|p| p.measured.value * KN).collect(),
                    y: pairing.pairs.iter().map(|p| p.predicted.value * KN).collect(),
                },
            ));
        }
    }
    figures
}

/// Most slack events listed in the page (all of them are in `slack_events.csv`).
pub const MAX_TABLE_ROWS: usize = 500;

/// The switching model's part of a report (`--slack`, `--friction`): a note with the
/// counts, the slack-event table (when slack is on) and the tensions with the slack events
/// shaded. `t0`, `dt`: the grid of the recorded outputs.
pub fn add_switching_section(report: &mut Report, sw: &SwitchingRun, t0: f64, dt: f64) {
    let s = sw.summary();
    let (stick, slip) = (s.stick_switches, s.slip_switches);
    let span = sw.t_end - sw.t_start;
    if sw.options.friction {
        report.note(format!(
            "Bearing friction on (--friction; thesis eq. 7.51-7.53, with the reeving's friction coefficient {} and bore diameter {} m){}: {stick} stick and {slip} slip switches of the sheave bearings over the record.",
            sw.friction_coefficient,
            sw.bore_diameter_m,
            if sw.options.friction_chord {
                ", in the chord mode (--friction-chord: a rope slipping all over that turns goes linearly in psi to slipping all over the other way, exact at both ends and approximate in between; docs/hybrid.md)"
            } else {
                ", every stick and slip located exactly"
            }
        ));
    }
    if !sw.options.slack {
        report.note("Slack ropes off: the ropes cannot go slack in this run (give --slack for the slack events).");
        return;
    }
    let min_tension = sw.output("min_tension").map_or(f64::NAN, |v| v.iter().copied().fold(f64::INFINITY, f64::min));
    if sw.slack_events.is_empty() {
        report.note(format!(
            "Slack ropes on (--slack): no rope segment went slack during the record (smallest segment tension {:.1} kN at the recorded samples), so there are no slack events and no snap loads.",
            min_tension * KN
        ));
    } else {
        let largest = sw.largest_snap();
        report.note(format!(
            "Slack ropes on (--slack): {} slack events (some segment slack), {:.3} s slack in all ({:.2} % of the record); {} with every segment slack at once (the stinger unsupported, falling freely until the ropes take load again){}. Largest snap-load peak: {}.",
            s.slack_events,
            s.total_slack_time_s,
            100.0 * s.total_slack_time_s / span.max(f64::MIN_POSITIVE),
            s.free_fall_events,
            if s.slack_at_end { "; the record ends with a segment slack" } else { "" },
            largest.map_or("none (no event ended)".to_string(), |e| format!(
                "{:.1} kN in {} at {:.6} s, after the event starting at {:.6} s",
                e.snap_peak_n.unwrap_or(f64::NAN) * KN,
                e.snap_peak_segment.as_deref().unwrap_or("?"),
                e.snap_peak_time_s.unwrap_or(f64::NAN),
                e.start_s
            ))
        ));
    }
    let opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("-".to_string(), f);
    let rows: Vec<Vec<String>> = sw
        .slack_events
        .iter()
        .take(MAX_TABLE_ROWS)
        .enumerate()
        .map(|(i, e)| {
            vec![
                (i + 1).to_string(),
                format!("{:.6}", e.start_s),
                opt(e.end_s, &|x| format!("{x:.6}")),
                format!("{:.6}", e.duration_s),
                e.segments.join(", "),
                if e.load_cells.is_empty() { "-".into() } else { e.load_cells.join(", ") },
                e.max_slack.to_string(),
                if e.all_slack { "yes".into() } else { "no".into() },
                opt(e.snap_peak_n, &|x| format!("{:.1}", x * KN)),
                e.snap_peak_segment.clone().unwrap_or_else(|| "-".into()),
                opt(e.snap_peak_time_s, &|x| format!("{x:.6}")),
                opt(e.window_end_s, &|x| format!("{x:.6}")),
            ]
        })
        .collect();
    let caption = if sw.slack_events.is_empty() {
        "None: no rope segment went slack during the record.".to_string()
    } else {
        format!(
            "One row per slack event: a maximal interval with at least one rope segment slack; times are record times, located to {} s. \
             Free fall: every segment slack at once. Snap peak: the largest segment tension {} (one period of the first mode: {:.3} s), {}{}. All rows: slack_events.csv.",
            sw.options.event_tolerance,
            crate::models::switching::SNAP_WINDOW,
            sw.snap_window_s,
            // Quasi-static sheaves take the largest tension between switches exactly (it is
            // affine in psi); only the full model's peak search has a tolerance.
            if sw.options.sheave_inertia { format!("found to {} N", sw.options.peak_tolerance) } else { "exact (quasi-static sheaves)".to_string() },
            if sw.slack_events.len() > MAX_TABLE_ROWS { format!("; the first {MAX_TABLE_ROWS} of {} are shown", sw.slack_events.len()) } else { String::new() }
        )
    };
    report.table(Table {
        id: "slack-events".into(),
        title: "Slack events".into(),
        columns: [
            "#", "start [s]", "end [s]", "duration [s]", "slack segments", "load cells", "most slack at once", "free fall", "snap peak [kN]", "peak in", "peak at [s]", "window end [s]",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        caption,
    });
    let mut series: Vec<Series> = sw
        .outputs
        .iter()
        .filter(|o| o.name.starts_with("load_cell_"))
        .map(|o| Series::uniform(o.name.clone(), t0, dt, kn(&o.values)))
        .collect();
    if let Some(p) = sw.output("peak_tension") {
        series.push(Series::uniform("largest segment tension since the previous sample", t0, dt, kn(p)));
    }
    let snaps: Vec<(f64, f64)> = sw.slack_events.iter().filter_map(|e| Some((e.snap_peak_time_s?, e.snap_peak_n? * KN))).collect();
    report.figure(
        Figure::new(
            "slack-events",
            "Rope tensions with the slack events shaded",
            Plot::ShadedTimeTraces {
                x_label: "time [s]".into(),
                y_label: "tension [kN]".into(),
                series,
                shaded: sw.slack_events.iter().map(|e| Span { from: e.start_s, to: e.end_s.unwrap_or(sw.t_end) }).collect(),
                shaded_label: "slack event".into(),
                points: (!snaps.is_empty()).then(|| Series::new("snap peak", snaps.iter().map(|p| p.0).collect(), snaps.iter().map(|p| p.1).collect())),
            },
        )
        .with_caption(format!(
            "The load cells and the largest segment tension at the recorded samples (every {dt} s); shaded: the slack events; crosses: each event's snap-load peak, where and when it was reached (at its own time, often between the recorded samples, where it stands above the traces)."
        )),
    );
}

/// Write the report of `hangoff run` into `dir` (atomically) and return its index.html.
pub fn write_run_report(result: &RunResult, dir: &Path) -> Result<PathBuf> {
    let rec = &result.record;
    let trace = |v: &[f64]| Trace::new(rec.t0, rec.dt, v.to_vec());
    let fl_total = trace(result.fl("total_force").context("no FL total_force")?);
    let rl_total = trace(&result.rl_total);
    let mut report = Report::new(format!("hang-off forces: {}", crate::analyses::set_label(&result.reeving, result.set.as_deref())));
    let fl_what = match &result.switching {
        None => "flexible-links model through its FMU and the harness (exact for piecewise-linear inputs, started at static equilibrium)".to_string(),
        Some(sw) => format!(
            "flexible-links model with {} (the switching model, docs/hybrid.md: exact between switches for piecewise-linear inputs, started at static equilibrium)",
            match (sw.options.slack, sw.options.friction) {
                (true, true) => "slack ropes and bearing friction",
                (true, false) => "slack ropes",
                _ => "bearing friction",
            }
        ),
    };
    report.note(format!("Input: {}. FL prediction: {}.", result.input, result.fl_model));
    report.note(format!(
        "{} samples at {} s ({:.2} h). FL: {fl_what}. RL: rigid-links moment balance (docs/rigid-links.md).",
        rec.len(),
        rec.dt,
        rec.len() as f64 * rec.dt / 3600.0
    ));
    for n in &result.notes {
        report.note(n.clone());
    }
    let options = &result.review_options;
    match (&result.measured_total, &result.review_fl, &result.review_rl) {
        (Some(m), Ok(fl), Ok(rl)) => {
            add_table(&mut report, figure_rows(&[("FL model", fl), ("RL model", rl)]));
            for f in comparison_figures(&trace(m), &[("FL model", &fl_total), ("RL model", &rl_total)], options) {
                report.figure(f);
            }
        }
        (_, fl, rl) => {
            for (name, r) in [("FL", fl), ("RL", rl)] {
                if let Err(why) = r {
                    report.missing(format!("review-{name}"), format!("review of the {name} model"), why.clone());
                }
            }
            report.figure(Figure::new(
                "time-traces",
                "Predicted total hang-off force",
                Plot::TimeTraces {
                    x_label: "time [s]".into(),
                    y_label: "force [kN]".into(),
                    series: vec![
                        Series::uniform("FL model", rec.t0, rec.dt, kn(&fl_total.values)),
                        Series::uniform("RL model", rec.t0, rec.dt, kn(&rl_total.values)),
                    ],
                },
            ));
        }
    }
    if let Some(min) = result.fl("min_tension") {
        let lowest = min.iter().copied().fold(f64::INFINITY, f64::min);
        report.note(format!("Smallest rope tension over the record (FL): {:.1} kN.", lowest * KN));
    }
    if let Some(sw) = &result.switching {
        add_switching_section(&mut report, sw, rec.t0, rec.dt);
    }
    // Machine-readable companions.
    let mut cols: Vec<(String, Vec<f64>)> = Vec::new();
    if let Some(m) = &result.measured_total {
        cols.push(("measured_total_force".into(), m.clone()));
    }
    for s in &result.fl {
        cols.push((format!("fl_{}", s.name), s.values.clone()));
    }
    cols.push(("rl_total_force".into(), result.rl_total.clone()));
    let table = TimeTable::from_columns(rec.times(), cols)?;
    let mut summary = json!({
        "reeving": result.reeving,
        "set": result.set,
        "input": result.input,
        "fl_model": result.fl_model,
        "samples": rec.len(),
        "dt_s": rec.dt,
        "notes": result.notes,
        "review_fl": result.review_fl.as_ref().map_err(|e| json!({"not_computed": e})).map(|r| json!(r)).unwrap_or_else(|e| e),
        "review_rl": result.review_rl.as_ref().map_err(|e| json!({"not_computed": e})).map(|r| json!(r)).unwrap_or_else(|e| e),
    });
    if let Some(sw) = &result.switching {
        summary["switching"] = json!(sw.summary());
    }
    if let Some(b) = &result.buoyancy {
        summary["buoyancy"] = json!(b);
    }
    write_with(&report, dir, |tmp| {
        table.write_csv(&tmp.join("predictions.csv"))?;
        std::fs::write(tmp.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
        if let Some(sw) = &result.switching {
            std::fs::write(tmp.join("slack_events.csv"), sw.slack_events_csv())?;
        }
        Ok(())
    })
}

/// The reviewing figures as the report's key-value table (first row: the column heads).
fn add_table(report: &mut Report, rows: Vec<Vec<String>>) {
    for row in rows {
        let (key, values) = row.split_first().expect("rows have a label");
        report.meta(key.clone(), values.join(" | "));
    }
}

/// Write `report` into `dir` replacing an earlier report there (never other files: see
/// [`crate::report`]), with companion files made by `extra` in a scratch folder first:
/// they become the report's attachments, so the page and they are written and moved into
/// place together, and a failure leaves nothing incomplete looking complete.
fn write_with(report: &Report, dir: &Path, extra: impl FnOnce(&Path) -> Result<()>) -> Result<PathBuf> {
    let scratch = crate::interrupt::TempDir::from(tempfile::Builder::new().prefix(".hangoff-extra-").tempdir()?);
    extra(scratch.path())?;
    let mut report = report.clone();
    let mut files: Vec<_> = std::fs::read_dir(scratch.path())?.collect::<std::io::Result<_>>()?;
    files.sort_by_key(|e| e.file_name());
    for entry in files {
        let text = std::fs::read_to_string(entry.path()).with_context(|| format!("reading the report's {}", entry.file_name().to_string_lossy()))?;
        report.attach(entry.file_name().to_string_lossy(), text);
    }
    let options = WriteOptions { overwrite: true, ..WriteOptions::default() };
    Ok(report.write(dir, &options)?.html)
}

/// Write the report of `hangoff review` into `dir` and return its index.html.
pub fn write_review_report(figures: &ReviewReport, predicted: &Trace, measured: &Trace, column: &str, dir: &Path) -> Result<PathBuf> {
    let mut report = Report::new(format!("review of {column}"));
    add_table(&mut report, figure_rows(&[("prediction", figures)]));
    for f in comparison_figures(measured, &[("prediction", predicted)], &figures.options) {
        report.figure(f);
    }
    let summary = serde_json::to_string_pretty(figures)?;
    write_with(&report, dir, |tmp| Ok(std::fs::write(tmp.join("summary.json"), &summary)?))
}

//! The five research questions answered on one record (module documentation of
//! [`super`]). Forces are in N in the numbers and in kN in the text and figures.

use anyhow::Context;
use hangoff_generator::DampingKind;
use hangoff_linear::{Integrator, MotionChannel};

use super::{AccuracyAnswer, FrequencyAnswer, ModelScore, MotionAnswer, StudyInputs};
use crate::analyses::frf::{amplification, compute_frf, quasi_static_transfer_at, transfer_at, Frf, FrfGrid};
use crate::analyses::sensitivity::{sensitivity, Excitation, SensitivityResult, Varied};
use crate::analyses::timedomain::{simulate_with, InputHold, MotionRecord, Start};
use crate::analyses::uncertainty::{uncertainty, MeasurementErrors, UncertaintyResult};
use crate::analyses::{load_cell_sheave, ModelSetup, OutputSel};
use crate::master::InputTable;
use crate::pipeline::report::comparison_figures;
use crate::pipeline::run::automatic_upsampling;
use crate::pipeline::RunResult;
use crate::report::{BodeSeries, Figure, Marker, Plot, Report, Series};
use crate::review::{review, standard_deviation};
use crate::signal::filter::Band;
use crate::signal::spectrum::{energy_spectrum, EnergySpectrum};
use crate::signal::Trace;

/// The answers' numbers.
pub struct Answers {
    pub q1: AccuracyAnswer,
    pub q2: FrequencyAnswer,
    pub q3: UncertaintyResult,
    pub q4: SensitivityResult,
    pub q5: MotionAnswer,
}

fn kn(x: f64) -> f64 {
    x / 1e3
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Population standard deviation [unit].
fn pstd(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// The setup of the modal-integrator prediction and its label: `modal_set`, else
/// `<set>_modal` when the file has it, else the set's values with modal damping.
pub fn modal_variant(setup: &ModelSetup, modal_set: Option<&str>) -> anyhow::Result<(ModelSetup, String)> {
    let guess = setup.set.as_ref().map(|s| format!("{s}_modal")).filter(|g| setup.reeving.model.set(g).is_some());
    match modal_set.map(str::to_string).or(guess) {
        Some(name) => Ok((ModelSetup::from_reeving(setup.reeving.clone(), Some(&name)).context("--modal-set")?, format!("set {name}"))),
        None => {
            if setup.reeving.model.damping.modal.is_none() {
                anyhow::bail!(
                    "{}: the study's FL modal prediction needs modal damping, and the file has no modal damping ranges \
                     ([damping] modal) and no set {}_modal; add them, or name a set with modal damping with --modal-set",
                    setup.reeving.model.file.display(),
                    setup.set.as_deref().unwrap_or("<set>")
                );
            }
            let mut s = setup.clone();
            s.damping = DampingKind::Modal;
            Ok((s, format!("{} with modal damping", setup.set.as_deref().map_or("the file's values".to_string(), |n| format!("set {n}")))))
        }
    }
}

/// Answer the questions on `run`'s record, adding notes and figures to `report`.
pub fn answer(setup: &ModelSetup, inputs: &StudyInputs, run: &RunResult, report: &mut Report) -> anyhow::Result<Answers> {
    let model = setup.model();
    let (t0, dt) = (run.record.t0, run.record.dt);
    let rec = MotionRecord::from_pipeline(&run.record, "the study's record");
    let Some(skip) = crate::analyses::skipped_samples(inputs.skip_s, dt, rec.len(), 64) else {
        anyhow::bail!("the record has {} samples; at least 64 are needed after the {} s left out (--skip)", rec.len(), hangoff_linear::Shown(inputs.skip_s));
    };
    let cut = |v: &[f64]| Trace::new(t0 + skip as f64 * dt, dt, v[skip..].to_vec());
    let rows = OutputSel::parse(&model, "total_force")?.rows(&model);
    let hold = InputHold::BandLimited;
    // The FL predictions of question 1 run on the inputs the FMU ran on (upsampled like
    // them), and are compared on the record's grid.
    let fine = MotionRecord::from_pipeline(&run.fl_record, "the study's record, upsampled");
    let on_record = |v: Vec<f64>| -> anyhow::Result<Vec<f64>> {
        let v: Vec<f64> = v.into_iter().step_by(run.upsample.max(1)).collect();
        anyhow::ensure!(v.len() == rec.len(), "the upsampled record gives {} samples on the record's grid of {}", v.len(), rec.len());
        Ok(v)
    };
    let fl_direct = on_record(simulate_with(&model, &fine, &rows, &Start::QuasiStatic, hold, Integrator::Direct).context("FL prediction with the direct integrator")?.remove(0))?;
    let (modal_setup, modal_label) = modal_variant(setup, inputs.modal_set.as_deref())?;
    let fl_modal = on_record(
        simulate_with(&modal_setup.model(), &fine, &rows, &Start::QuasiStatic, hold, Integrator::Modal)
            .with_context(|| format!("FL prediction with the modal integrator ({modal_label})"))?
            .remove(0),
    )?;
    let fl_fmu = run.fl("total_force").context("the FMU has no total_force output")?.to_vec();
    // With --slack/--friction the pipeline's FL prediction is the switching model's.
    let fl_name = if run.switching.is_some() { "FL (switching)" } else { "FL (FMU)" };
    let predictions: [(&str, &[f64]); 4] = [(fl_name, &fl_fmu), ("FL direct", &fl_direct), ("FL modal", &fl_modal), ("RL", &run.rl_total)];
    // --- Question 1.
    let ro = &inputs.run.review;
    // A record too short for a review (after the skip) ranks nothing, as `run` reviews
    // nothing on it.
    let long_enough = crate::review::check_long_enough(rec.len() - skip, dt, &ro.band).is_ok();
    let measured = run.measured_total.as_deref().filter(|_| long_enough);
    let mut models = Vec::new();
    for (name, p) in predictions {
        models.push(match measured {
            Some(m) => {
                let r = review(&cut(p), &cut(m), ro).with_context(|| format!("reviewing the {name} prediction"))?;
                let s = r.standard_deviation.value();
                let c = r.cross_covariance.value();
                ModelScore {
                    name: name.into(),
                    mean: r.predicted.mean,
                    std: s.map_or(f64::NAN, |s| s.predicted),
                    std_relative_difference: s.and_then(|s| s.relative_difference),
                    cross_covariance: c.map(|c| c.best_value),
                    lag_s: c.map(|c| c.best_lag_s),
                }
            }
            None => ModelScore { name: name.into(), mean: mean(&p[skip..]), std: standard_deviation(&p[skip..])?, std_relative_difference: None, cross_covariance: None, lag_s: None },
        });
    }
    let best = models.iter().filter(|m| m.std_relative_difference.is_some()).min_by(|a, b| {
        let k = |m: &ModelScore| m.std_relative_difference.map_or(f64::INFINITY, f64::abs);
        k(a).total_cmp(&k(b))
    });
    let q1 = AccuracyAnswer {
        measured_mean: measured.map(|m| mean(&m[skip..])),
        measured_std: measured.map(|m| standard_deviation(&m[skip..])).transpose()?,
        best: best.map(|b| b.name.clone()),
        models: models.clone(),
        modal_set: modal_label.clone(),
    };
    let scores: Vec<String> = models
        .iter()
        .map(|m| {
            let rel = m.std_relative_difference.map_or(String::new(), |r| format!(" ({:+.1} %)", 100.0 * r));
            let cc = m.cross_covariance.map_or(String::new(), |c| format!(", cross-covariance {c:.3} at lag {:.1} s", m.lag_s.unwrap_or(f64::NAN)));
            format!("{}: mean {:.1} kN, std {:.1} kN{rel}{cc}", m.name, kn(m.mean), kn(m.std))
        })
        .collect();
    match (measured, &q1.best) {
        (Some(m), Some(b)) => {
            report.note(format!(
                "Question 1 (most accurate model): against the measured total force (mean {:.1} kN, std {:.1} kN): {}. By the standard deviation the most accurate is {b}. (FL modal: {modal_label}.)",
                kn(q1.measured_mean.unwrap_or(f64::NAN)),
                kn(q1.measured_std.unwrap_or(f64::NAN)),
                scores.join("; ")
            ));
            let named: Vec<(&str, Trace)> = predictions.iter().map(|(n, p)| (*n, cut(p))).collect();
            let refs: Vec<(&str, &Trace)> = named.iter().map(|(n, t)| (*n, t)).collect();
            for mut f in comparison_figures(&cut(m), &refs, &ro) {
                if f.id == "time-traces-zoom" || f.id == "spectra" || f.id.starts_with("cross-covariance-") {
                    f.id = format!("rq1-{}", f.id.replace(['(', ')'], ""));
                    report.figure(f);
                }
            }
        }
        _ => {
            report.note(format!("Question 1 (most accurate model): not answered, the record has no measured total force ({}). Predictions: {}.", run.review_fl.as_ref().err().map_or("-", |s| s.as_str()), scores.join("; ")));
            report.missing("rq1-review", "Predictions against the measured force", "the record has no measured total force or load cells");
        }
    }

    // --- Question 2.
    let grid = FrfGrid { f_min_hz: 0.01, f_max_hz: 3.0, points: 400, log: true };
    let frf = compute_frf(&model, &grid)?;
    let amp = amplification(&model, &frf)?;
    let daf = amp.iter().find(|a| a.output == "total_force" && a.channel == "heave").context("no total_force/heave amplification")?;
    let band = inputs.run.preprocess.band;
    let spectrum = |v: &[f64]| energy_spectrum(&cut(v), &ro.spectrum);
    let motion: Vec<Vec<f64>> = (0..3).map(|c| rec.inputs.iter().map(|u| u[c]).collect()).collect();
    // Where the energy lies: above the band's lower edge (a mean or drift below it is no
    // excitation) but not only inside the band, since a motion record is used as written
    // and may carry its energy above it (a peak clipped to the band put a 0.5 Hz pitch at
    // the band's 0.2 Hz edge). A channel that does not move has no peak (it put an
    // all-zero surge at the band's first line).
    let from_low = Band { low_hz: band.low_hz, high_hz: f64::MAX };
    let peak_of = |s: &EnergySpectrum, v: &[f64]| {
        let moves = v.iter().any(|x| *x != v[0]);
        if moves { s.peak_in(Some(&from_low)).map_or(f64::NAN, |p| p.0) } else { f64::NAN }
    };
    let mut motion_peak_hz = [f64::NAN; 3];
    let mut spectra = Vec::new();
    for (c, ch) in MotionChannel::ALL.iter().enumerate() {
        let s = spectrum(&motion[c])?;
        motion_peak_hz[c] = peak_of(&s, &motion[c]);
        spectra.push((ch.name().to_string(), s));
    }
    let force = measured.unwrap_or(&fl_direct);
    let fs = spectrum(force)?;
    let force_peak_hz = peak_of(&fs, force);
    spectra.push((if measured.is_some() { "measured force" } else { "FL force" }.to_string(), fs));
    let t_row = match OutputSel::parse(&model, "total_force")? {
        OutputSel::Row(i) => i,
        _ => unreachable!("total_force is an output row"),
    };
    let damping = model.damping_matrix()?;
    let mut daf_at_motion_peak = [f64::NAN; 3];
    for c in 0..3 {
        let w = 2.0 * std::f64::consts::PI * motion_peak_hz[c];
        if w > 0.0 {
            daf_at_motion_peak[c] = transfer_at(&model, &damping, w)?[t_row][c].norm() / quasi_static_transfer_at(&model, w)?[t_row][c].norm();
        }
    }
    let m1 = &frf.modes[0];
    // The run's own note (pipeline::run::coarse_samples_note) names the interpolation error.
    if automatic_upsampling(run.fl_record.dt, m1.frequency_hz) > 1 {
        report.note(format!("FL direct and FL modal are free of the {fl_name} prediction's interpolation error: they use the band-limited hold of docs/analyses.md."));
    }
    let q2 = FrequencyAnswer {
        first_mode_hz: m1.frequency_hz,
        first_mode_dof: m1.dominant_dof.clone(),
        first_mode_damping_ratio: m1.damping_ratio,
        motion_peak_hz,
        force_peak_hz,
        daf_at_motion_peak,
        wave_band_daf: daf.wave_band_daf,
        wave_band_daf_hz: daf.wave_band_daf_hz,
        peak_daf: daf.peak_daf,
        peak_daf_hz: daf.peak_daf_hz,
    };
    let max_daf = daf_at_motion_peak.iter().copied().filter(|d| d.is_finite()).fold(0.0, f64::max);
    let at = |f: f64| {
        if !f.is_finite() {
            "- (no motion)".to_string()
        } else if f > band.high_hz {
            format!("{f:.3} Hz (above the {}-{} Hz band)", band.low_hz, band.high_hz)
        } else {
            format!("{f:.3} Hz")
        }
    };
    let daf_text = |d: f64| if d.is_finite() { format!("{d:.4}") } else { "-".to_string() };
    report.note(format!(
        "Question 2 (which excitation frequency amplifies most): the first mode ({}, {:.4} Hz, damping ratio {:.3}); the total force's dynamic amplification (its ratio to the quasi-static response) peaks at {:.2} near {:.3} Hz. This record's motions carry their energy at surge {}, heave {}, pitch {} and its force at {}, where the amplification is surge {}, heave {}, pitch {}: {}.",
        m1.dominant_dof,
        m1.frequency_hz,
        m1.damping_ratio,
        daf.peak_daf,
        daf.peak_daf_hz,
        at(motion_peak_hz[0]),
        at(motion_peak_hz[1]),
        at(motion_peak_hz[2]),
        at(force_peak_hz),
        daf_text(daf_at_motion_peak[0]),
        daf_text(daf_at_motion_peak[1]),
        daf_text(daf_at_motion_peak[2]),
        if max_daf >= 1.1 {
            "the record's excitation is amplified"
        } else if motion_peak_hz.iter().filter(|f| f.is_finite()).all(|&f| f < 0.5 * m1.frequency_hz) {
            "the record's excitation lies far below the first mode and the response is quasi-static"
        } else {
            "the record's excitation is not amplified"
        }
    ));
    report.figure(frf_figure(&frf, t_row, &motion_peak_hz, &grid));
    report.figure(
        Figure::new(
            "rq2-record-spectra",
            "Energy spectra of this record's motions and force, each divided by its variance",
            Plot::Spectrum {
                x_label: "frequency [Hz]".into(),
                y_label: "energy density / variance [1/Hz]".into(),
                series: spectra
                    .iter()
                    .map(|(n, s)| {
                        let m0 = s.m0();
                        let keep: Vec<usize> = (1..s.frequencies.len()).filter(|&k| s.density[k] > 1e-6 * m0).collect();
                        Series::new(n.clone(), keep.iter().map(|&k| s.frequencies[k]).collect(), keep.iter().map(|&k| s.density[k] / m0).collect())
                    })
                    .collect(),
                log_y: true,
            },
        )
        .with_caption(format!(
            "Six segments averaged (thesis eq. 5.2-5.3), up to the record's Nyquist frequency {:.2} Hz; the first mode is at {:.3} Hz.",
            0.5 / dt,
            m1.frequency_hz
        )),
    );

    // --- Question 3.
    let mut cols = vec![("surge", motion[0].clone()), ("heave", motion[1].clone()), ("pitch", motion[2].clone())];
    if let Some(m) = measured {
        cols.push(("measured_total_force", m.to_vec()));
    }
    let table = InputTable::from_columns(run.record.times(), cols)?;
    let errors = MeasurementErrors::default();
    let q3 = uncertainty(setup, &table, "total_force", measured.map(|_| "measured_total_force"), &errors, band, inputs.skip_s, hold)?;
    report.note(format!(
        "Question 3 (influence of noise in the measurement system): the errors of thesis table 5.1 applied to every sample change the predicted standard deviation by {:+.2} % (all magnitudes enlarged) and {:+.2} % (reduced), {:.2} kN on the {} standard deviation; with the load cells' {:.1} % the accuracy band is {:.2} kN{}.",
        100.0 * q3.predicted[0].std_change,
        100.0 * q3.predicted[1].std_change,
        kn(q3.input_band),
        if measured.is_some() { "measured" } else { "predicted" },
        100.0 * errors.load_cell_error(),
        kn(q3.total_band),
        q3.measured_band.map_or(String::new(), |b| format!(" (of which the measured force {:.2} kN)", kn(b)))
    ));
    let window = ((600.0 / dt) as usize).min(q3.series[2].len());
    let t_cut = t0 + skip as f64 * dt;
    let diff = |k: usize| q3.series[k][..window].iter().zip(&q3.series[2]).map(|(a, b)| kn(a - b)).collect::<Vec<f64>>();
    let mut series = vec![Series::uniform("maximum motion errors - base", t_cut, dt, diff(0)), Series::uniform("minimum motion errors - base", t_cut, dt, diff(1))];
    if let Some(m) = measured {
        let mm = mean(&m[skip..]);
        let e = errors.load_cell_error();
        series.push(Series::uniform(format!("load-cell error {:.1} % of the measured fluctuation", 100.0 * e), t_cut, dt, m[skip..skip + window].iter().map(|v| kn(e * (v - mm))).collect()));
    }
    report.figure(
        Figure::new("rq3-errors", "Change of the force by the measurement errors", Plot::TimeTraces { x_label: "time [s]".into(), y_label: "force change [kN]".into(), series })
            .with_caption("FL prediction with the motion errors of thesis table 5.1 minus the prediction without them (first ten minutes), against the load-cell error's share of the measured force's fluctuation."),
    );

    // --- Question 4.
    let sheave = load_cell_sheave(&setup.reeving).context("the model has no load-cell sheave for the sensitivity")?;
    let q4 = sensitivity(setup, "total_force", sheave, inputs.fraction, &Excitation::Record { motions: &rec, skip_s: inputs.skip_s, hold })?;
    let params: Vec<String> = q4.ranking.iter().filter(|e| e.varied == Varied::Parameter).take(5).map(|e| format!("{} {:+.3} %", e.name, 100.0 * e.output_change)).collect();
    report.note(format!(
        "Question 4 (which parameter has the most influence): reducing each named parameter by {} % changes the total force's standard deviation by (largest first) {}; {} is the most influential.",
        100.0 * inputs.fraction,
        params.join(", "),
        q4.ranking.iter().find(|e| e.varied == Varied::Parameter).map_or("none", |e| e.name.as_str())
    ));
    let top: Vec<Series> = q4
        .ranking
        .iter()
        .take(10)
        .enumerate()
        .map(|(i, e)| Series::new(format!("{} {}", i + 1, e.name), vec![(i + 1) as f64; 2], vec![0.0, 100.0 * e.output_change]))
        .collect();
    report.figure(
        Figure::new("rq4-sensitivity", "Sensitivity of the force's standard deviation", Plot::TimeTraces { x_label: "rank".into(), y_label: "change of the force std [%]".into(), series: top })
            .with_caption(format!("Relative change of the FL total force's standard deviation on this record when one parameter or motion is reduced by {} % (ten largest, ranked by size).", 100.0 * inputs.fraction)),
    );

    // --- Question 5.
    let mut alone = Vec::new();
    for c in 0..3 {
        let mut f = [0.0; 3];
        f[c] = 1.0;
        alone.push(on_record(simulate_with(&model, &fine.scaled(f), &rows, &Start::QuasiStatic, hold, Integrator::Direct)?.remove(0))?);
    }
    let std_alone: [f64; 3] = std::array::from_fn(|c| pstd(&alone[c][skip..]));
    let motion_change = |c: usize| q4.ranking.iter().find(|e| e.varied == Varied::Motion && e.name == MotionChannel::ALL[c].name()).map_or(f64::NAN, |e| e.output_change);
    let sens: [f64; 3] = std::array::from_fn(motion_change);
    let g = (0..3).max_by(|&a, &b| std_alone[a].total_cmp(&std_alone[b])).expect("three motions");
    let q5 = MotionAnswer { std_alone, sensitivity: sens, governing: MotionChannel::ALL[g].name().into() };
    report.note(format!(
        "Question 5 (which ship motion governs): {}. Alone, each motion gives a total-force standard deviation of surge {:.1} kN, heave {:.1} kN, pitch {:.1} kN (all together {:.1} kN); reducing a motion by {} % changes it by surge {:+.3} %, heave {:+.3} %, pitch {:+.3} %.",
        q5.governing,
        kn(std_alone[0]),
        kn(std_alone[1]),
        kn(std_alone[2]),
        kn(pstd(&fl_direct[skip..])),
        100.0 * inputs.fraction,
        100.0 * sens[0],
        100.0 * sens[1],
        100.0 * sens[2]
    ));
    let mut series: Vec<Series> = (0..3)
        .map(|c| {
            let v = &alone[c][skip..skip + window];
            let m = mean(&alone[c][skip..]);
            Series::uniform(format!("{} alone", MotionChannel::ALL[c].name()), t_cut, dt, v.iter().map(|x| kn(x - m)).collect())
        })
        .collect();
    let m_all = mean(&fl_direct[skip..]);
    series.push(Series::uniform("all motions", t_cut, dt, fl_direct[skip..skip + window].iter().map(|x| kn(x - m_all)).collect()));
    report.figure(
        Figure::new("rq5-motions", "Force fluctuation from each motion alone", Plot::TimeTraces { x_label: "time [s]".into(), y_label: "total force - mean [kN]".into(), series })
            .with_caption("FL model (direct integrator, on the inputs the FMU ran on) driven by one of the record's motions at a time, first ten minutes."),
    );
    cite_figures(report);
    Ok(Answers { q1, q2, q3, q4, q5 })
}

/// Title each figure `rq<k>-...` "Question k: ..." and end the note of question k with
/// the numbers of its figures.
fn cite_figures(report: &mut Report) {
    for k in 1..=5 {
        let prefix = format!("rq{k}-");
        let numbers: Vec<String> = report.figures.iter().enumerate().filter(|(_, f)| f.id.starts_with(&prefix)).map(|(i, _)| (i + 1).to_string()).collect();
        for f in report.figures.iter_mut().filter(|f| f.id.starts_with(&prefix)) {
            f.title = format!("Question {k}: {}", f.title);
        }
        let head = format!("Question {k} (");
        if let (Some(note), false) = (report.notes.iter_mut().find(|n| n.starts_with(&head)), numbers.is_empty()) {
            note.push_str(&format!(" {} {}.", if numbers.len() == 1 { "Figure" } else { "Figures" }, numbers.join(", ")));
        }
    }
}

/// Magnitude and phase of the total force per motion, natural frequencies and the
/// record's motion peaks marked.
fn frf_figure(frf: &Frf, t_index: usize, peaks: &[f64; 3], grid: &FrfGrid) -> Figure {
    let series = MotionChannel::ALL
        .iter()
        .enumerate()
        .map(|(c, ch)| BodeSeries {
            name: format!("{} [{}]", ch.name(), if *ch == MotionChannel::Pitch { "kN/rad" } else { "kN/m" }),
            frequency: frf.frequencies_hz.clone(),
            magnitude: frf.values.iter().map(|v| kn(v[t_index][c].norm())).collect(),
            phase_deg: frf.values.iter().map(|v| v[t_index][c].arg().to_degrees()).collect(),
        })
        .collect();
    let mut markers: Vec<Marker> = frf.modes.iter().filter(|m| m.frequency_hz <= grid.f_max_hz).take(6).map(|m| Marker { x: m.frequency_hz, label: format!("mode {}", m.mode) }).collect();
    for (c, ch) in MotionChannel::ALL.iter().enumerate() {
        if peaks[c].is_finite() && peaks[c] >= grid.f_min_hz {
            markers.push(Marker { x: peaks[c], label: format!("{} peak", ch.name()) });
        }
    }
    Figure::new(
        "rq2-frf",
        "Frequency response of the total hang-off force",
        Plot::MagnitudePhase { x_label: "frequency [Hz]".into(), magnitude_label: "|H| [kN/m, kN/rad]".into(), series, markers, log_x: true, log_magnitude: true },
    )
    .with_caption("Complex transfer from surge, heave and pitch at the ship's CoG (velocities and accelerations tied) to the total force; dashed: natural frequencies and the record's motion peaks.")
}

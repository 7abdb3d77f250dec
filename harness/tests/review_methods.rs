//! The reviewing methods of thesis 6.2.1 on hand-computed examples, and the ReviewReport.

use std::f64::consts::PI;

use hangoff::review::{
    cross_covariance, find_peaks, mean_peak_amplitude_difference, mean_peak_time_difference, minimum_distance, pair_peaks,
    peak_amplitude_correlation, review, standard_deviation, Peak, ReviewError, ReviewOptions,
};
use hangoff::signal::Trace;

const KN: f64 = 1000.0;

fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b}");
}

#[test]
fn cross_covariance_by_hand() {
    // x (predicted) = [1, 2, 3, 0], y (measured) = [0, 1, 2, 3]: y is x delayed by one sample,
    // so the prediction leads. Means 1.5 and 1.5:
    //   x~ = [-0.5, 0.5, 1.5, -1.5], y~ = [-1.5, -0.5, 0.5, 1.5], c_xx(0) = c_yy(0) = 5.
    //   c(0)  = 0.75 - 0.25 + 0.75 - 2.25       = -1.0  -> -0.2
    //   c(1)  = x~1 y~0 + x~2 y~1 + x~3 y~2     = -2.25 -> -0.45
    //   c(-1) = y~1 x~0 + y~2 x~1 + y~3 x~2     =  2.75 ->  0.55
    //   c(2)  = x~2 y~0 + x~3 y~1               = -1.5  -> -0.3
    //   c(-2) = y~2 x~0 + y~3 x~1               =  0.5  ->  0.1
    //   c(3)  = x~3 y~0 = 2.25 -> 0.45,  c(-3) = y~3 x~0 = -0.75 -> -0.15
    // Best lag -1 sample (-2 s at dt = 2 s): negative, the prediction leads.
    let x = Trace::new(0.0, 2.0, vec![1.0, 2.0, 3.0, 0.0]);
    let y = Trace::new(0.0, 2.0, vec![0.0, 1.0, 2.0, 3.0]);
    let c = cross_covariance(&x, &y, None).unwrap();
    assert_eq!(c.max_lag, 3);
    let expected = [-0.15, 0.1, 0.55, -0.2, -0.45, -0.3, 0.45];
    for (i, e) in expected.iter().enumerate() {
        close(c.values[i], *e, 1e-12);
    }
    assert_eq!(c.at_lag(-1), Some(c.values[2]));
    let (lag, value) = c.best();
    assert_eq!(lag, -2.0);
    close(value, 0.55, 1e-12);
    // Limiting the lags.
    let c1 = cross_covariance(&x, &y, Some(1)).unwrap();
    assert_eq!(c1.values.len(), 3);
    close(c1.values[0], 0.55, 1e-12);
}

#[test]
fn cross_covariance_lag_of_a_shifted_copy() {
    let s = |t: f64| (2.0 * PI * 0.083 * t).sin() + 0.6 * (2.0 * PI * 0.127 * t + 1.0).sin() + 0.3 * (2.0 * PI * 0.051 * t).cos();
    let meas = Trace::new(0.0, 1.0, (0..600).map(|i| s(i as f64)).collect());
    // Prediction 3 s early: pred(t) = meas(t + 3).
    let early = Trace::new(0.0, 1.0, (0..600).map(|i| s(i as f64 + 3.0)).collect());
    let (lag, value) = cross_covariance(&early, &meas, None).unwrap().best();
    assert_eq!(lag, -3.0);
    assert!(value > 0.98, "{value}");
    // Prediction 2 s late: positive lag.
    let late = Trace::new(0.0, 1.0, (0..600).map(|i| s(i as f64 - 2.0)).collect());
    assert_eq!(cross_covariance(&late, &meas, None).unwrap().best().0, 2.0);
    // Anti-phase: the value at zero lag is about -1.
    let anti = Trace::new(0.0, 1.0, meas.values.iter().map(|v| -v).collect());
    close(cross_covariance(&anti, &meas, None).unwrap().at_lag(0).unwrap(), -1.0, 1e-12);

    let flat = Trace::new(0.0, 1.0, vec![2.0; 600]);
    let e = cross_covariance(&flat, &meas, None).unwrap_err();
    assert_eq!(e.to_string(), "the predicted trace is constant, so its covariance cannot be normalised");
}

/// The hand example, in kN (converted to N below), dt = 1 s, 20 samples, zero elsewhere:
///
/// measured:  m[3] = 400, m[9] = 300, m[15] = 500, m[18] = 300 -> mean 75, peak level 265
/// predicted: p[2] = 350, p[6] = 280, p[10] = 330, p[14] = 420 -> mean 69, peak level 259
///
/// All eight are peaks (above mean + 190 kN). Candidate pairs within 4 s, by |Δt|:
/// (m3,p2) 1, (m9,p10) 1, (m15,p14) 1, (m3,p6) 3, (m9,p6) 3, (m18,p14) 4. The first three are
/// taken; the rest reuse a paired peak, so m18 and p6 stay unpaired. Pairs (pred - meas):
///
/// | pair      | ΔA [kN] | Δt [s] | √(Δt² + ΔA²) |
/// |-----------|---------|--------|--------------|
/// | m3, p2    |   -50   |   -1   | 50.009999    |
/// | m9, p10   |   +30   |   +1   | 30.016662    |
/// | m15, p14  |   -80   |   -1   | 80.006250    |
///
/// ΔA_mean = -100/3 kN, Δt_mean = -1/3 s, Corr_t&A = 160.032911/3 = 53.344304.
/// Peak correlation: A = [350, 330, 420] (μ 366.67), B = [400, 300, 500] (μ 400);
/// ΣdA·dB = 9000, ΣdA² = 40200/9, ΣdB² = 20000, ρ = 27000/√(804·10⁶) = 0.952217.
/// Standard deviations (eq. 6.6, N-1): measured √((590000 - 20·75²)/19) = 158.529426 kN,
/// predicted √((486200 - 20·69²)/19) = 143.449973 kN.
fn hand_example() -> (Trace, Trace) {
    let mut m = vec![0.0; 20];
    let mut p = vec![0.0; 20];
    for (i, v) in [(3, 400.0), (9, 300.0), (15, 500.0), (18, 300.0)] {
        m[i] = v * KN;
    }
    for (i, v) in [(2, 350.0), (6, 280.0), (10, 330.0), (14, 420.0)] {
        p[i] = v * KN;
    }
    (Trace::new(0.0, 1.0, p), Trace::new(0.0, 1.0, m))
}

#[test]
fn peak_figures_by_hand() {
    let (pred, meas) = hand_example();
    let mp = find_peaks(&meas, 190.0 * KN);
    let pp = find_peaks(&pred, 190.0 * KN);
    assert_eq!(mp.iter().map(|p| p.index).collect::<Vec<_>>(), [3, 9, 15, 18]);
    assert_eq!(pp.iter().map(|p| p.index).collect::<Vec<_>>(), [2, 6, 10, 14]);
    let pairing = pair_peaks(&pp, &mp, 4.0);
    let idx: Vec<(usize, usize)> = pairing.pairs.iter().map(|q| (q.measured.index, q.predicted.index)).collect();
    assert_eq!(idx, [(3, 2), (9, 10), (15, 14)]);
    assert_eq!((pairing.unpaired_measured, pairing.unpaired_predicted), (1, 1));
    let pairs = &pairing.pairs;
    close(mean_peak_amplitude_difference(pairs).unwrap(), -100.0 / 3.0 * KN, 1e-9);
    close(mean_peak_time_difference(pairs).unwrap(), -1.0 / 3.0, 1e-12);
    close(minimum_distance(pairs, 1.0, KN).unwrap(), 53.344_303_598_561_886, 1e-9);
    close(peak_amplitude_correlation(pairs).unwrap(), 0.952_216_581_409_107_7, 1e-12);
    close(standard_deviation(&meas.values).unwrap(), 158.529_426_124_516_14 * KN, 1e-6);
    close(standard_deviation(&pred.values).unwrap(), 143.449_972_941_238_66 * KN, 1e-6);

    // A higher threshold (300 kN above the mean: level 375 and 369) leaves m3, m15 and p14:
    // one pair (m15, p14), too few for a correlation.
    let mp = find_peaks(&meas, 300.0 * KN);
    let pp = find_peaks(&pred, 300.0 * KN);
    let pairs = pair_peaks(&pp, &mp, 4.0).pairs;
    assert_eq!(pairs.len(), 1);
    assert_eq!(peak_amplitude_correlation(&pairs).unwrap_err().to_string(), "the peak amplitude correlation needs at least 2 peak pairs, found 1");
    close(mean_peak_time_difference(&pairs).unwrap(), -1.0, 1e-12);
}

#[test]
fn peak_detection_details() {
    // Flat tops count once, at their first sample; end samples are never peaks; a plateau
    // that runs into the end is not a peak either.
    let t = Trace::new(10.0, 0.5, vec![5.0, 0.0, 3.0, 3.0, 1.0, 4.0, 4.0]);
    let p = find_peaks(&t, 0.0); // mean 20/7 ≈ 2.86
    assert_eq!(p, vec![Peak { index: 2, time: 11.0, value: 3.0 }]);
    // Pairing window is inclusive and one-to-one.
    let a = [Peak { index: 0, time: 0.0, value: 1.0 }];
    let b = [Peak { index: 4, time: 4.0, value: 1.0 }, Peak { index: 5, time: 4.5, value: 1.0 }];
    assert_eq!(pair_peaks(&b, &a, 4.0).pairs.len(), 1);
    assert_eq!(pair_peaks(&b, &a, 3.9).pairs.len(), 0);
    assert_eq!(pair_peaks(&a, &b, 4.0).unpaired_measured, 1);
}

#[test]
fn review_report_collects_every_figure() {
    let (pred, meas) = hand_example();
    let r = review(&pred, &meas, &ReviewOptions::default()).unwrap();
    assert_eq!((r.samples, r.dt_s), (20, 1.0));
    // Tables 6.1/6.2's properties: (400 + 300 + 500 + 300) / 20 = 75 and the extremes.
    close(r.measured.mean, 75.0 * KN, 1e-9);
    close(r.predicted.mean, (350.0 + 280.0 + 330.0 + 420.0) / 20.0 * KN, 1e-9);
    assert_eq!((r.measured.max, r.measured.min), (500.0 * KN, 0.0));
    assert_eq!((r.predicted.max, r.predicted.min), (420.0 * KN, 0.0));
    let sd = r.standard_deviation.value().unwrap();
    close(sd.relative_difference.unwrap(), 143.449_972_941_238_66 / 158.529_426_124_516_14 - 1.0, 1e-12);
    assert!(r.cross_covariance.value().is_some());
    assert_eq!((r.peaks.measured, r.peaks.predicted, r.peaks.paired), (4, 4, 3));
    close(*r.peak_amplitude_correlation.value().unwrap(), 0.952_216_581_409_107_7, 1e-12);
    close(*r.mean_peak_amplitude_difference.value().unwrap(), -100.0 / 3.0 * KN, 1e-9);
    close(*r.mean_peak_time_difference.value().unwrap(), -1.0 / 3.0, 1e-12);
    close(*r.minimum_distance.value().unwrap(), 53.344_303_598_561_886, 1e-9);
    // 20 samples in 6 segments (df = 1/3 Hz) or 4-sample spectrogram segments (df = 0.25 Hz)
    // hold no line in 0.04-0.2 Hz: recorded, not fatal.
    assert!(r.spectrum.reason().unwrap().contains("holds no line"), "{:?}", r.spectrum);
    assert!(r.spectrogram.reason().unwrap().contains("holds no line"), "{:?}", r.spectrogram);

    // A threshold that leaves no peaks: the peak figures say why.
    let opts = ReviewOptions { peak_threshold_above_mean: 1000.0 * KN, ..ReviewOptions::default() };
    let r = review(&pred, &meas, &opts).unwrap();
    let reason = r.mean_peak_time_difference.reason().unwrap();
    assert!(reason.starts_with("the mean peak time difference needs at least 1 peak pair, found 0 (0 measured and 0 predicted peaks"), "{reason}");
    assert!(r.standard_deviation.value().is_some());

    let json = serde_json::to_value(&r).unwrap();
    assert!(json["minimum_distance"]["not_computed"]["reason"].is_string(), "{json}");
    assert!(json["standard_deviation"]["value"]["measured"].is_number());
    assert_eq!(json["options"]["pairing_window_s"], 4.0);
}

#[test]
fn review_of_a_scaled_shifted_prediction() {
    // Measured: two tones on bins of the 600-sample segments (6 segments of 600 in 3600 s);
    // predicted: 0.8 times the measured trace, 2 s early, plus 1 % of a 0.3 Hz tone.
    let s = |t: f64| 300.0 * KN * (2.0 * PI * 0.08 * t).sin() + 150.0 * KN * (2.0 * PI * 0.115 * t + 0.5).sin();
    let meas = Trace::new(0.0, 1.0, (0..3600).map(|i| 19_000.0 * KN + s(i as f64)).collect());
    let pred = Trace::new(0.0, 1.0, (0..3600).map(|i| 18_900.0 * KN + 0.8 * s(i as f64 + 2.0) + 3.0 * KN * (2.0 * PI * 0.3 * i as f64).sin()).collect());
    let r = review(&pred, &meas, &ReviewOptions::default()).unwrap();
    let cc = r.cross_covariance.value().unwrap();
    assert_eq!(cc.best_lag_s, -2.0);
    assert!(cc.best_value > 0.99);
    close(r.mean_peak_time_difference.value().copied().unwrap(), -2.0, 0.05);
    assert!(r.mean_peak_amplitude_difference.value().unwrap() < &0.0, "the prediction underestimates");
    close(r.standard_deviation.value().unwrap().relative_difference.unwrap(), -0.2, 1e-3);

    let sp = r.spectrum.value().unwrap();
    close(sp.measured.peak_frequency_hz, 0.08, 1e-12);
    close(sp.peak_frequency_difference_hz, 0.0, 1e-12);
    close(sp.std_dev_ratio.unwrap(), (0.64 * 0.5 * (300f64.powi(2) + 150f64.powi(2)) + 0.5 * 9.0).sqrt() / (0.5 * (300f64.powi(2) + 150f64.powi(2))).sqrt(), 1e-9);
    // Bands 0.07-0.1 (0.08 Hz tone) and 0.1-0.13 (0.115 Hz tone): 0.8² of the energy.
    close(sp.band_energy_ratios[1].unwrap(), 0.64, 1e-9);
    close(sp.band_energy_ratios[2].unwrap(), 0.64, 1e-9);
    assert_eq!(sp.band_energy_ratios[0], None, "no measured energy in 0.04-0.07 Hz");
    close(sp.measured.band_energies[1].fraction, 0.8, 1e-9);

    let sg = r.spectrogram.value().unwrap();
    assert_eq!(sg.segments, 8);
    assert!(sg.map_correlation.unwrap() > 0.99);
    close(sg.dominant_frequency_mean_abs_difference_hz, 0.0, 1e-12);
}

#[test]
fn review_input_errors() {
    let a = Trace::new(0.0, 1.0, vec![1.0, 2.0, 3.0]);
    let short = Trace::new(0.0, 1.0, vec![1.0, 2.0]);
    let other_dt = Trace::new(0.0, 0.5, vec![1.0, 2.0, 3.0]);
    let other_t0 = Trace::new(1.0, 1.0, vec![1.0, 2.0, 3.0]);
    let o = ReviewOptions::default();
    assert_eq!(review(&a, &short, &o).unwrap_err().to_string(), "the traces are not on the same time base: 3 predicted samples but 2 measured");
    assert_eq!(review(&a, &other_dt, &o).unwrap_err().to_string(), "the traces are not on the same time base: sample intervals 1 s (predicted) and 0.5 s (measured) differ");
    assert_eq!(review(&a, &other_t0, &o).unwrap_err().to_string(), "the traces are not on the same time base: start times 0 s (predicted) and 1 s (measured) differ");
    let nan = Trace::new(0.0, 1.0, vec![1.0, f64::NAN, 3.0]);
    let e = review(&a, &nan, &o).unwrap_err();
    assert!(matches!(e, ReviewError::InvalidTrace { which: "measured", .. }));
    assert_eq!(e.to_string(), "measured trace: sample 1 of the trace is not finite (NaN); resample or clean the trace first");
    let bad = ReviewOptions { pairing_window_s: -1.0, ..ReviewOptions::default() };
    assert_eq!(review(&a, &a, &bad).unwrap_err().to_string(), "invalid review option: pairing window must be finite and not negative, got -1");
    assert_eq!(standard_deviation(&[1.0]).unwrap_err().to_string(), "the standard deviation needs at least 2 samples, got 1");
    assert!(minimum_distance(&[], 0.0, 1.0).unwrap_err().to_string().contains("time scale 0 must be positive"));
}

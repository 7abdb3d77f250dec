//! Energy density spectra (thesis eq. 5.2-5.4), equal-energy binning (5.3.3) and
//! spectrograms (appendix G) against signals of known variance and frequency content.

use std::f64::consts::PI;

use hangoff::signal::filter::Band;
use hangoff::signal::spectrogram::{spectrogram, SpectrogramOptions};
use hangoff::signal::spectrum::{energy_spectrum, population_std_dev, SpectrumOptions};
use hangoff::signal::window::Window;
use hangoff::signal::Trace;

/// 6000 samples at dt = 0.5 s, cut into 6 segments of 1000 samples (500 s, df = 0.002 Hz).
/// The components make whole numbers of cycles per segment (0.08 Hz: 40, 0.12 Hz: 60,
/// 0.3 Hz: 150), so each segment's spectrum is exact and the variance is Σ A²/2 =
/// (4 + 1 + 0.25)/2 = 2.625.
fn three_tones() -> Trace {
    let comps = [(0.08, 2.0, 0.4), (0.12, 1.0, -1.0), (0.3, 0.5, 2.0)];
    let values = (0..6000)
        .map(|i| {
            let t = 0.5 * i as f64;
            10.0 + comps.iter().map(|&(f, a, p): &(f64, f64, f64)| a * (2.0 * PI * f * t + p).cos()).sum::<f64>()
        })
        .collect();
    Trace::new(0.0, 0.5, values)
}

/// A deterministic pseudo-random trace (a linear congruential generator), for Parseval.
fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

#[test]
fn peak_frequency_density_and_m0() {
    let s = energy_spectrum(&three_tones(), &SpectrumOptions::default()).unwrap();
    assert_eq!((s.segments, s.segment_len), (6, 1000));
    assert!((s.df - 0.002).abs() < 1e-15);
    assert_eq!(s.frequencies.len(), 501);
    assert_eq!(*s.frequencies.last().unwrap(), 1.0, "the last line is the Nyquist frequency");
    let (f, e) = s.peak();
    assert!((f - 0.08).abs() < 1e-12, "peak at {f}");
    // E = (A²/2)/df = 2/0.002 = 1000 (m²/Hz for a trace in m).
    assert!((e - 1000.0).abs() < 1e-9, "{e}");
    assert!((s.m0() - 2.625).abs() < 1e-9, "m0 {}", s.m0());
    assert!((s.std_dev() - 2.625_f64.sqrt()).abs() < 1e-9);
    // Energy in bands: 0.04-0.2 Hz holds the first two tones.
    assert!((s.band_energy(&Band::default()) - 2.5).abs() < 1e-9);
    assert!((s.band_energy(&Band::new(0.2, 0.4)) - 0.125).abs() < 1e-9);
    // Bands that share an edge on a line (0.12 Hz, the second tone's): each alone holds it in
    // full, 2.5 and 0.5; as a set they share it, so that they add up to their union's 2.5.
    let (lower, upper) = (Band::new(0.04, 0.12), Band::new(0.12, 0.2));
    assert!((s.band_energy(&lower) - 2.5).abs() < 1e-9 && (s.band_energy(&upper) - 0.5).abs() < 1e-9);
    let shared = s.band_energies(&[lower, upper]);
    assert!((shared[0] - 2.25).abs() < 1e-9 && (shared[1] - 0.25).abs() < 1e-9, "{shared:?}");
    assert!((shared[0] + shared[1] - s.band_energy(&Band::new(0.04, 0.2))).abs() < 1e-9);
    assert!((s.band_energies(&[Band::new(0.2, 0.4)])[0] - 0.125).abs() < 1e-9, "one band: its whole energy");
    // First moment: Σ f·A²/2 = 0.08·2 + 0.12·0.5 + 0.3·0.125.
    assert!((s.moment(1) - (0.16 + 0.06 + 0.0375)).abs() < 1e-9);
    // Six segments reduce the error by 1/√6: the thesis's factor 2.45.
    assert!((1.0 / s.error_reduction() - 2.449_489_742_783_178).abs() < 1e-12);
    let (f, _) = s.peak_in(Some(&Band::new(0.1, 0.2))).unwrap();
    assert!((f - 0.12).abs() < 1e-12);
}

#[test]
fn m0_equals_the_variance_for_any_signal() {
    // Parseval: with the rectangular window the integral of the one-sided spectrum is the
    // population variance of the samples used, whatever the frequency content.
    for (n, p, dt) in [(6000, 6, 1.0), (1001, 1, 0.25), (999, 3, 2.0), (1234, 4, 1.0)] {
        let x = noise(n, n as u64);
        let used = n / p * p;
        let tr = Trace::new(0.0, dt, x.clone());
        let s = energy_spectrum(&tr, &SpectrumOptions { segments: p, window: Window::Rectangular }).unwrap();
        let var = population_std_dev(&x[..used]).powi(2);
        assert!((s.m0() - var).abs() < 1e-12 * var.max(1.0), "n={n} p={p}: m0 {} vs variance {var}", s.m0());
    }
    // With a Hann taper the power-gain correction keeps m0 close to the variance.
    let tr = three_tones();
    let s = energy_spectrum(&tr, &SpectrumOptions { segments: 6, window: Window::Hann }).unwrap();
    assert!((s.m0() - 2.625).abs() < 0.01 * 2.625, "Hann m0 {}", s.m0());
    assert!((s.peak().0 - 0.08).abs() < 1e-12);
}

#[test]
fn equal_energy_bins() {
    // A smooth spectrum: many on-bin tones with a Gaussian amplitude profile around 0.08 Hz
    // (N = 2000 at dt = 1 s, one segment: df = 0.0005 Hz), plus a weak floor.
    let n = 2000;
    let df = 1.0 / n as f64;
    let values: Vec<f64> = (0..n)
        .map(|i| {
            (1..400)
                .map(|k| {
                    let f = k as f64 * df;
                    let a = (-((f - 0.08) / 0.01).powi(2)).exp() + 0.02;
                    a * (2.0 * PI * f * i as f64 + 0.37 * k as f64).cos()
                })
                .sum::<f64>()
        })
        .collect();
    let s = energy_spectrum(&Trace::new(0.0, 1.0, values), &SpectrumOptions { segments: 1, window: Window::Rectangular }).unwrap();
    let bins = s.equal_energy_bins(5).unwrap();
    let total: f64 = bins.iter().map(|b| b.energy).sum();
    assert!((total - s.m0()).abs() < 1e-12 * s.m0(), "bins hold m0");
    let steps: usize = bins.iter().map(|b| b.steps).sum();
    assert_eq!(steps, s.frequencies.len(), "every line is in exactly one bin");

    // Thesis 5.3.3: the target is set so that the largest peak's bin is at most 5 steps
    // wide: it is the most energetic run of 5 lines, and that run is the peak's bin. Walking
    // away from it, every bin but the outermost two reaches the target and closes on the
    // line that does.
    let e: Vec<f64> = s.density.iter().map(|d| d * s.df).collect();
    let sums: Vec<f64> = e.windows(5).map(|w| w.iter().sum::<f64>()).collect();
    let target = sums.iter().copied().fold(0.0, f64::max);
    let peak_start = sums.iter().position(|&v| v == target).unwrap();
    let starts: Vec<usize> = bins.iter().scan(0, |at, b| {
        let first = *at;
        *at += b.steps;
        Some(first)
    }).collect();
    let p = starts.iter().position(|&f| f == peak_start).expect("a bin starts at the peak run");
    assert_eq!((bins[p].steps, bins[p].energy), (5, target), "the peak's bin is the run");
    assert!((bins[p].f_center - 0.08).abs() <= s.df, "the run is centred on the 0.08 Hz peak: {}-{}", bins[p].f_first, bins[p].f_last);
    for (i, b) in bins.iter().enumerate() {
        let (first, last) = (starts[i], starts[i] + b.steps - 1);
        if i != p && i != 0 && i + 1 != bins.len() {
            assert!(b.energy >= target * (1.0 - 1e-12), "bin {i} holds {} < {target}", b.energy);
            // The line it closed on is the one furthest from the peak.
            let closing = if i < p { e[first] } else { e[last] };
            assert!(b.energy - closing < target, "bin {i} should have closed one line earlier");
        }
        assert!((b.density - b.energy / (b.steps as f64 * s.df)).abs() <= 1e-12 * b.density.abs().max(1.0));
        assert!((b.f_center - 0.5 * (b.f_first + b.f_last)).abs() < 1e-15);
    }
    // Narrow at the peak, wide where the spectrum is weak.
    assert!(bins[0].steps > 20, "the low-energy start is one wide bin, {} steps", bins[0].steps);
    assert!(bins[bins.len() - 1].steps > 20, "and so is the high-frequency end, {} steps", bins[bins.len() - 1].steps);
    // A spectrum that is zero below its band (band-passed) still has a 5-step peak bin:
    // walking up from 0 Hz its first bin ran from 0 Hz into the peak.
    let mut flat = s.clone();
    for (f, d) in flat.frequencies.iter().zip(flat.density.iter_mut()) {
        if *f < 0.07 {
            *d = 0.0;
        }
    }
    let bins = flat.equal_energy_bins(5).unwrap();
    let peak_bin = bins.iter().find(|b| b.f_first <= 0.08 + 1e-12 && b.f_last >= 0.08 - 1e-12).unwrap();
    assert!(peak_bin.steps <= 5, "{} steps", peak_bin.steps);
    assert!((bins.iter().map(|b| b.energy).sum::<f64>() - flat.m0()).abs() < 1e-12 * flat.m0());
    // All zero: one bin.
    let mut zero = s.clone();
    zero.density.iter_mut().for_each(|d| *d = 0.0);
    assert_eq!(zero.equal_energy_bins(5).unwrap().len(), 1);
    assert!(s.equal_energy_bins(0).unwrap_err().to_string().contains("at least 1 step"));
}

#[test]
fn spectrogram_follows_a_frequency_change() {
    // 0.05 Hz for the first 1000 s, 0.15 Hz for the next 1000 s, dt = 1 s.
    let x: Vec<f64> = (0..2000).map(|i| if i < 1000 { (2.0 * PI * 0.05 * i as f64).sin() } else { (2.0 * PI * 0.15 * i as f64).sin() }).collect();
    let tr = Trace::new(100.0, 1.0, x);
    let opts = SpectrogramOptions { segment_len: Some(200), ..SpectrogramOptions::default() };
    assert_eq!(opts.window, Window::Hamming);
    let g = spectrogram(&tr, &opts).unwrap();
    // 50 % overlap: hop 100 samples, (2000 - 200)/100 + 1 = 19 segments.
    assert_eq!((g.hop, g.times.len(), g.power.len()), (100, 19, 19));
    assert!((g.df - 0.005).abs() < 1e-15);
    assert!((g.times[0] - (100.0 + 99.5)).abs() < 1e-12, "centre of the first segment");
    assert!((g.times[18] - (100.0 + 1800.0 + 99.5)).abs() < 1e-12);
    let dom = g.dominant_frequencies(None);
    for (j, f) in dom.iter().enumerate() {
        let f = f.unwrap();
        if j <= 8 {
            assert!((f - 0.05).abs() < 1e-12, "segment {j}: {f}");
        } else if j >= 10 {
            assert!((f - 0.15).abs() < 1e-12, "segment {j}: {f}");
        }
    }
    // Each column integrates to about its segment's variance (0.5 for a unit sine).
    for (j, col) in g.power.iter().enumerate().filter(|(j, _)| *j != 9) {
        let m0: f64 = col.iter().sum::<f64>() * g.df;
        assert!((m0 - 0.5).abs() < 0.02, "segment {j}: m0 {m0}");
    }
    // MATLAB's default: 8 segments with 50 % overlap, L = ⌊N/4.5⌋.
    let d = spectrogram(&tr, &SpectrogramOptions::default()).unwrap();
    assert_eq!((d.segment_len, d.times.len()), (444, 8));
}

#[test]
fn spectrum_and_spectrogram_errors() {
    let tr = Trace::new(0.0, 1.0, vec![1.0; 10]);
    let e = energy_spectrum(&tr, &SpectrumOptions { segments: 0, window: Window::Rectangular }).unwrap_err();
    assert_eq!(e.to_string(), "invalid number of spectrum segments: must be at least 1");
    let e = energy_spectrum(&tr, &SpectrumOptions { segments: 6, window: Window::Rectangular }).unwrap_err();
    assert_eq!(e.to_string(), "invalid number of spectrum segments: 6 segments of a 10-sample trace leave fewer than 2 samples each");
    let mut bad = tr.clone();
    bad.values[3] = f64::INFINITY;
    assert!(energy_spectrum(&bad, &SpectrumOptions::default()).unwrap_err().to_string().starts_with("sample 3 of the trace is not finite (inf)"));
    let e = spectrogram(&tr, &SpectrogramOptions { segment_len: Some(11), ..SpectrogramOptions::default() }).unwrap_err();
    assert_eq!(e.to_string(), "invalid spectrogram segment length: 11 samples must lie between 2 and the trace length 10");
    let e = spectrogram(&tr, &SpectrogramOptions { segment_len: Some(4), overlap: 1.0, ..SpectrogramOptions::default() }).unwrap_err();
    assert_eq!(e.to_string(), "invalid spectrogram overlap: 1 must lie in [0, 1)");
}

//! The operability table: every cell against the uplift probability by hand, grid
//! parsing, the CSV, the iso-line and the figures.

use std::path::PathBuf;

use hangoff::analyses::operability::{operability, GridRange};
use hangoff::analyses::plot::{iso_line, operability_plot};
use hangoff::analyses::response::{GridOptions, WaveTransfer};
use hangoff::analyses::{ModelSetup, OutputSel};
use hangoff::seastate::{RaoTable, WaveSpectrum};

fn root(p: &str) -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), "..", p].iter().collect()
}

/// P(Z > beta) for a standard normal Z, by Simpson's rule on its density over
/// [beta, beta + 40] (the rest is below 1e-300 of it), for the hand formula below.
fn upper_gaussian_tail(beta: f64) -> f64 {
    let n = 40_000;
    let h = 40.0 / n as f64;
    let pdf = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let inner: f64 = (1..n).map(|k| pdf(beta + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
    (pdf(beta) + inner + pdf(beta + 40.0)) * h / 3.0
}

#[test]
fn every_cell_is_the_uplift_estimate_of_its_sea_state() {
    let model = ModelSetup::load(&root("vessels/audacia.toml"), Some("adjusted")).unwrap().model();
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let sel = OutputSel::parse(&model, "total_force").unwrap();
    let t = WaveTransfer::new(&model, sel, &rao, &GridOptions::default()).unwrap();
    let template = WaveSpectrum::jonswap(1.0, 10.0, 3.3).unwrap();
    let (hs, tp) = (GridRange::parse("1:5:5", "--hs-range").unwrap(), GridRange::parse("6:14:5", "--tp-range").unwrap());
    let (threshold, duration) = (17.0e6, 3.0 * 3600.0);
    let table = operability(&t, &template, &hs, &tp, threshold, duration, None).unwrap();
    assert_eq!(table.hs_m, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
    assert_eq!(table.tp_s, vec![6.0, 8.0, 10.0, 12.0, 14.0]);
    assert!(table.note.is_none());
    for (i, row) in table.cells.iter().enumerate() {
        for (j, c) in row.iter().enumerate() {
            // The cell's sea state from a freshly normalised JONSWAP, its moments from the
            // transfer (checked against quadratures in analyses_response.rs), and the
            // probability by hand: Rice's down-crossing rate nu0 exp(-beta^2 / 2) as a
            // Poisson process, with the chance p0 = Phi(-beta) of starting below.
            let s = WaveSpectrum::jonswap(table.hs_m[j], table.tp_s[i], 3.3).unwrap();
            let st = t.statistics(&s).unwrap()[0];
            let beta = (st.mean - threshold) / st.m0.sqrt();
            let nu0 = (st.m2 / st.m0).sqrt() / (2.0 * std::f64::consts::PI);
            let p0 = upper_gaussian_tail(beta);
            // 1 - (1 - p0) e^-x, written so that probabilities of 1e-130 survive.
            let x = nu0 * (-0.5 * beta * beta).exp() * duration;
            let hand = -(-x).exp_m1() + p0 * (-x).exp();
            assert!((c.probability - hand).abs() <= 1e-9 * hand + 1e-300, "Hs {} Tp {}: {} vs {hand} by hand", c.hs_m, c.tp_s, c.probability);
            assert!((c.std - st.std).abs() <= 1e-12 * st.std);
            // Doubling Hs doubles the std (linear model).
            assert!((c.std / table.cells[i][0].std - table.hs_m[j]).abs() < 1e-9);
            if j > 0 {
                assert!(c.probability >= row[j - 1].probability, "P grows with Hs");
            }
        }
    }
    let csv = table.to_csv(0.01);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "hs_m,tp_s,std_kN,tz_s,probability,largest_segment,wave_energy_outside,acceptable");
    assert_eq!(lines.len(), 26);
    assert!(lines[1].starts_with("1,6,"));
    // The limiting Hs per Tp agrees with the cells.
    for ((tp, h), row) in table.limiting_hs(0.01).iter().zip(&table.cells) {
        let want = row.iter().filter(|c| c.probability <= 0.01).map(|c| c.hs_m).fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
        assert_eq!(*h, want, "Tp {tp}");
    }
    // Threshold above the mean: a note, every cell 1.
    let above = operability(&t, &template, &hs, &tp, 2.0e7, duration, None).unwrap();
    assert!(above.note.unwrap().contains("every sea state has probability 1"));
    assert!(above.cells.iter().flatten().all(|c| c.probability == 1.0));
    // Figures.
    let dir = tempfile::tempdir().unwrap();
    for name in ["map.svg", "map.png"] {
        let p = dir.path().join(name);
        operability_plot(&table, 0.01, &p, "test").unwrap();
        assert!(std::fs::metadata(&p).unwrap().len() > 1000, "{name}");
    }
    assert!(std::fs::read_to_string(dir.path().join("map.svg")).unwrap().starts_with("<svg"));
}

#[test]
fn grid_ranges_are_parsed_and_checked() {
    assert_eq!(GridRange::parse("0.5:4:8", "--hs-range").unwrap().values().len(), 8);
    assert_eq!(GridRange::parse("3:3:1", "--hs-range").unwrap().values(), vec![3.0]);
    let msg = |t: &str| GridRange::parse(t, "--hs-range").unwrap_err().to_string();
    assert!(msg("1:2").contains("--hs-range '1:2': three fields separated by ':' are needed"));
    assert!(msg("a:2:3").contains("start 'a' is not a number"));
    assert!(msg("1:2:x").contains("points 'x' is not a whole number"));
    assert!(msg("1:2:0").contains("--hs-range points = 0: the grid needs at least one point"), "{}", msg("1:2:0"));
    assert!(msg("2:1:3").contains("start 2 must not exceed end 1"));
    assert!(msg("0:1:3").contains("--hs-range = 0: must be finite and positive"));
}

/// Marching squares on z = x + 0 y: the iso-line z = 0.5 is the vertical line x = 0.5.
#[test]
fn iso_line_of_a_plane() {
    let x = [0.0, 1.0, 2.0];
    let y = [0.0, 1.0, 2.0, 3.0];
    let z: Vec<Vec<f64>> = y.iter().map(|_| x.to_vec()).collect();
    let segs = iso_line(&x, &y, &z, 0.5);
    assert_eq!(segs.len(), 3);
    for s in &segs {
        assert!((s[0].0 - 0.5).abs() < 1e-15 && (s[1].0 - 0.5).abs() < 1e-15);
        assert!((s[0].1 - s[1].1).abs() == 1.0);
    }
    // A saddle: two segments in the cell.
    let z = vec![vec![0.0, 1.0], vec![1.0, 0.0]];
    assert_eq!(iso_line(&[0.0, 1.0], &[0.0, 1.0], &z, 0.5).len(), 2);
}

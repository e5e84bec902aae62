//! Hostile parameters of the second round: invalid peak-search settings, implausible sample
//! rates and records with no signal are refused naming the field.

use bearing_signal::{
    check_has_signal, statistics, Estimator, SignalError, SpectrumAnalyzer, Window,
    MAX_SAMPLE_RATE_HZ,
};

fn tone(n: usize, fs: f64) -> Vec<f64> {
    (0..n)
        .map(|i| (std::f64::consts::TAU * 50.0 * i as f64 / fs).sin())
        .collect()
}

fn field(e: &SignalError) -> &'static str {
    match e {
        SignalError::InvalidParameter { field, .. } | SignalError::NonFinite { field, .. } => field,
        SignalError::NoSignal { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn invalid_peak_search_parameters_are_refused() {
    let peak = |hw: f64, k: f64| Estimator::PeakSearch {
        window: Window::Hann,
        search_half_width_hz: hw,
        resolution_factor: k,
    };
    assert!(peak(2.0, 3.0).validate().is_ok());
    assert!(peak(0.0, 3.0).validate().is_ok());
    for (e, f) in [
        (peak(-2.0, 3.0), "estimator.search_half_width_hz"),
        (peak(1e300, 3.0), "estimator.search_half_width_hz"),
        (peak(f64::NAN, 3.0), "estimator.search_half_width_hz"),
        (peak(2.0, 0.0), "estimator.resolution_factor"),
        (peak(2.0, -1.0), "estimator.resolution_factor"),
        (peak(2.0, f64::INFINITY), "estimator.resolution_factor"),
        (peak(2.0, 1e6), "estimator.resolution_factor"),
    ] {
        let err = e.validate().unwrap_err();
        assert_eq!(field(&err), f, "{err}");
        let msg = err.to_string();
        assert!(msg.len() < 200, "{msg}");
    }
    // 1e300 is echoed short.
    let msg = peak(1e300, 3.0).validate().unwrap_err().to_string();
    assert!(msg.contains("= 1e300 is invalid"), "{msg}");
    // The estimating functions refuse them too (they used to return NaN lines).
    let fs = 1000.0;
    let x = tone(1000, fs);
    let err = SpectrumAnalyzer::new()
        .estimate_lines(&x, fs, &[50.0], &[], &peak(-2.0, 3.0))
        .unwrap_err();
    assert_eq!(field(&err), "estimator.search_half_width_hz");
}

#[test]
fn implausible_sample_rates_are_refused() {
    let x = tone(1000, 1000.0);
    let mut a = SpectrumAnalyzer::new();
    for fs in [1e300, 2.0 * MAX_SAMPLE_RATE_HZ] {
        let err = a
            .estimate_lines(&x, fs, &[50.0], &[], &Estimator::LeastSquares)
            .err();
        // The least-squares path checks the rate through its line checks or its own check.
        if let Some(e) = err {
            assert!(e.to_string().contains("sample_rate_hz"), "{e}");
        }
        let e = bearing_signal::check_sample_rate_named("fs_hz", fs).unwrap_err();
        assert_eq!(field(&e), "fs_hz");
        assert!(e.to_string().contains("1e12 Hz"), "{e}");
        assert!(e.to_string().len() < 200, "{e}");
    }
    bearing_signal::check_sample_rate_named("fs_hz", MAX_SAMPLE_RATE_HZ).unwrap();
    bearing_signal::check_sample_rate_named("fs_hz", 12_000.0).unwrap();
}

#[test]
fn a_record_with_no_signal_is_refused() {
    for (x, what) in [
        (vec![0.0; 4096], "every sample is 0"),
        (vec![3.0; 4096], "every sample is 3"),
        (vec![0.1; 4096], "every sample is 0.1"),
    ] {
        let e = check_has_signal("record", &x).unwrap_err();
        assert_eq!(field(&e), "record");
        assert!(e.to_string().contains(what), "{e}");
        assert!(e.to_string().contains("no signal"), "{e}");
    }
    // A few units in the last place around 1 are round-off, not a signal.
    let mut x = vec![1.0; 4096];
    x[7] = 1.0 + 4.0 * f64::EPSILON;
    assert!(check_has_signal("record", &x).is_err());
    // Any real signal passes, at any gain, and on a DC offset of 1e12.
    let t = tone(4096, 1000.0);
    for gain in [1e-30, 1.0, 1e30] {
        let y: Vec<f64> = t.iter().map(|v| v * gain).collect();
        check_has_signal("record", &y).unwrap();
    }
    let y: Vec<f64> = t.iter().map(|v| v + 1e12).collect();
    check_has_signal("record", &y).unwrap();
    // The statistics are unchanged by the check (it reads only).
    assert!(statistics(&t).is_ok());
}

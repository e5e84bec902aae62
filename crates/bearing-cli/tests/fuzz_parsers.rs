//! Property-based "fuzzing" of the input parsers under `cargo test`: arbitrary bytes and
//! mutated valid inputs into the `.npy` reader, the CSV reader, the scenario RON parser with its
//! validation, and the sweep grid expansion. Each must return `Ok` or an error, never panic,
//! abort or allocate without bound. (The coverage-guided cargo-fuzz targets in `fuzz/` at the
//! workspace root cover the same entry points; see `fuzz/README.md`.)

#[path = "common/npy.rs"]
mod npy_file;

use bearing_cli::io::{npy_bytes, read_csv, Table};
use bearing_cli::sweep::{Grid, SweepFile};
use bearing_dynamics::Scenario;
use npy_file::npy_v1;
use proptest::prelude::*;

/// The `.npy` reader as the command line calls it, as a table.
fn read_npy(bytes: &[u8], len: Option<u64>) -> Result<Table, bearing_io::NpyError> {
    let columns = bearing_io::read_columns(bytes, len)?;
    let names = (0..columns.len()).map(|c| format!("col{c}")).collect();
    Ok(Table { names, columns })
}

fn valid_npy() -> Vec<u8> {
    let t = Table {
        names: vec!["a".into(), "b".into()],
        columns: vec![vec![1.0, 2.0, 3.0], vec![-1.0, 0.5, 1e300]],
    };
    npy_bytes(&t).unwrap()
}

/// Mutates `base` at a few positions (byte flips, insertions, truncation).
fn mutated(base: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let n = base.len();
    (
        proptest::collection::vec((0..n.max(1), any::<u8>()), 0..6),
        0..=n,
        proptest::collection::vec(any::<u8>(), 0..16),
    )
        .prop_map(move |(flips, cut, tail)| {
            let mut b = base.clone();
            for (i, v) in flips {
                if i < b.len() {
                    b[i] = v;
                }
            }
            b.truncate(cut);
            b.extend(tail);
            b
        })
}

fn header_text() -> impl Strategy<Value = String> {
    let dim = prop_oneof![
        Just("0".to_owned()),
        Just("1".to_owned()),
        Just("18446744073709551615".to_owned()),
        Just("4294967296".to_owned()),
        Just("-3".to_owned()),
        (0u64..10).prop_map(|v| v.to_string()),
        any::<u64>().prop_map(|v| v.to_string()),
    ];
    (
        prop_oneof![
            Just("<f8"),
            Just(">f4"),
            Just("|u1"),
            Just("<i8"),
            Just("O"),
            Just("<c16")
        ],
        any::<bool>(),
        proptest::collection::vec(dim, 0..4),
    )
        .prop_map(|(d, f, dims)| {
            let fo = if f { "True" } else { "False" };
            let shape = match dims.len() {
                1 => format!("({},)", dims[0]),
                _ => format!("({})", dims.join(", ")),
            };
            format!("{{'descr': '{d}', 'fortran_order': {fo}, 'shape': {shape}, }}")
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn npy_reader_never_panics_on_bytes(b in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = read_npy(&b[..], Some(b.len() as u64));
        let _ = read_npy(&b[..], None);
    }

    #[test]
    fn npy_reader_never_panics_on_mutations(b in mutated(valid_npy())) {
        let _ = read_npy(&b[..], Some(b.len() as u64));
        let _ = read_npy(&b[..], None);
    }

    #[test]
    fn npy_reader_checks_every_shape(h in header_text(), data in proptest::collection::vec(any::<u8>(), 0..64)) {
        let b = npy_v1(&h, &data);
        if let Ok(t) = read_npy(&b[..], Some(b.len() as u64)) {
            // What is read is what the header announced: rows x columns values of the data.
            let values: usize = t.columns.iter().map(Vec::len).sum();
            prop_assert!(values <= data.len(), "{h}: {values} values from {} bytes", data.len());
        }
        let _ = read_npy(&b[..], None);
    }

    #[test]
    fn csv_reader_never_panics(b in proptest::collection::vec(any::<u8>(), 0..300)) {
        if let Ok(t) = read_csv(&b[..]) {
            let rows = t.rows();
            prop_assert!(t.columns.iter().all(|c| c.len() == rows));
        }
    }

    #[test]
    fn csv_reader_never_panics_on_text(s in "[a-z0-9.,#\"\n eE+-]{0,200}") {
        let _ = read_csv(s.as_bytes());
    }

    #[test]
    fn scenario_parser_never_panics_on_bytes(b in proptest::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&b);
        let _ = Scenario::from_ron_str(&text);
    }

    #[test]
    fn scenario_parser_never_panics_on_fields(
        field in prop_oneof![
            Just("geometry: (n_balls: NUM, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3)"),
            Just("integrator: Newmark(dt: NUM)"),
            Just("integrator: Rk45(rtol: NUM, max_steps: 10)"),
            Just("output_rate_hz: NUM"),
            Just("duration_s: NUM"),
            Just("transient_s: NUM"),
            Just("theta0: Explicit(Deg(NUM))"),
            Just("faults: [CageFriction(balls: [NUM])]"),
            Just("contact: (load_deflection_factor: NUM)"),
            Just("mass_kg: NUM"),
        ],
        num in prop_oneof![
            Just("18446744073709551615".to_owned()),
            Just("1e308".to_owned()),
            Just("-0.0".to_owned()),
            Just("NaN".to_owned()),
            Just("inf".to_owned()),
            Just("1e-320".to_owned()),
            any::<u64>().prop_map(|v| v.to_string()),
            any::<f64>().prop_map(|v| format!("{v:e}")),
        ],
    ) {
        let text = format!("({})", field.replace("NUM", &num));
        if let Ok(s) = Scenario::from_ron_str(&text) {
            // Whatever validates has a bounded plan and model.
            let plan = s.plan().unwrap();
            prop_assert!(plan.samples >= 1);
            prop_assert!(s.geometry.n_balls() <= bearing_dynamics::scenario::MAX_BALLS);
        }
    }

    #[test]
    fn sweep_file_parser_never_panics(b in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = SweepFile::from_ron_str(&String::from_utf8_lossy(&b));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn sweep_grid_expansion_never_panics(
        sizes in proptest::collection::vec(
            prop_oneof![Just(0usize), 1usize..4, Just(65536), Just(2_000_000), Just(usize::MAX)],
            0..5,
        ),
    ) {
        let axes: Vec<String> = sizes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                // One scenario field per axis (two axes on one path are refused).
                let path = ["mass_kg", "damping_n_s_per_m", "gravity_m_s2", "speed.outer_rpm",
                    "contact.load_deflection_factor"][i];
                format!(
                    "(name: \"p{i}\", path: \"{path}\", linspace: (start: 0.1, stop: 1.0, n: {n}))"
                )
            })
            .collect();
        let text = format!(
            "(base: Inline(duration_s: 0.001, output_rate_hz: 1e4, transient_s: 0.0), grid: [{}])",
            axes.join(", ")
        );
        let file = SweepFile::from_ron_str(&text).unwrap();
        let product = sizes.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
        match Grid::build(&file, std::path::Path::new(".")) {
            Ok(grid) => {
                prop_assert!(product.is_some_and(|p| p <= 1_000_000), "{sizes:?}");
                prop_assert_eq!(grid.n_cases(), product);
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(
                    msg.contains("cases") || msg.contains("n >= 1"),
                    "{sizes:?}: {msg}"
                );
            }
        }
    }
}

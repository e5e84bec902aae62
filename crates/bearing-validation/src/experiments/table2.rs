//! Table 2 of the paper (kinematic frequencies of the MB-ER-16K as multiples of f_n) and the
//! second kinematic check: the multipliers CWRU publishes for the SKF 6205.

use crate::claims::{num, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::recordings::{read_manifest, RecordEntry};
use crate::table::Table;
use bearing_kinematics::{Geometry, RaceSpeeds, RotatingRace};

/// Table 2 + CWRU multiplier check.
pub struct Table2;

/// Paper speed (rpm).
pub const PAPER_SPEED_RPM: f64 = 3600.0;

/// Half a unit in the last printed digit of Table 2 (values printed to 3 decimals).
const TABLE2_PRINT_TOL: f64 = 5e-4;
/// Relative agreement demanded of the CWRU multipliers (published with 5 significant digits).
const CWRU_REL_TOL: f64 = 1e-4;

impl Experiment for Table2 {
    fn id(&self) -> &'static str {
        "table2"
    }
    fn title(&self) -> &'static str {
        "Kinematic frequencies"
    }
    fn paper_figures(&self) -> &'static str {
        "Table 2"
    }
    fn paper_shows(&self) -> &'static str {
        "With the inner race fixed and the outer race turning at f_n, the MB-ER-16K bearing has its ball spin \
         frequency at 2.375 f_n, its cage at 0.601 f_n and its varying-compliance frequency (nine balls passing \
         the fixed load direction) at 5.409 f_n. As a second check of the same formulas we compare with the \
         multipliers CWRU publishes for its SKF 6205 (inner race rotating)."
    }
    fn uses_recordings(&self) -> bool {
        true
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        paper_table(&mut out)?;
        // CWRU / MFPT tables from the recordings' manifest; without the full recordings, from the
        // manifest of the CWRU excerpts in fixtures/recordings/ (same bearing, same published
        // multipliers; the MFPT bearing is then not listed).
        let manifest_dir = match cfg.recordings_dir.found() {
            Ok(d) => d.to_path_buf(),
            Err(reason) => {
                out.notes.push(format!(
                    "Full recordings absent ({reason}): the published multipliers are read from \
                     fixtures/recordings/manifest.ron (CWRU only)."
                ));
                cfg.excerpts_dir()
            }
        };
        match read_manifest(&manifest_dir) {
            Err(e) => out
                .notes
                .push(format!("CWRU check skipped: manifest not readable ({e})")),
            Ok(entries) => published_multipliers(&entries, &mut out)?,
        }
        Ok(out)
    }
}

/// Table 2 of the paper against our kinematics, and its claim.
fn paper_table(out: &mut ExperimentOutput) -> Result<(), ValidationError> {
    let g = Geometry::paper_mb_er_16k();
    let speeds = RaceSpeeds::from_rpm(RotatingRace::Outer, PAPER_SPEED_RPM)
        .map_err(|e| ValidationError::analysis("race speeds", e))?;
    let f = g.frequencies(&speeds);
    let m = f.multiples();
    let mut t = Table::new(
        "table2",
        "Table 2: MB-ER-16K, inner race fixed, outer race at f_n = 60 Hz (3600 rpm)",
        &[
            "quantity",
            "paper (× f_n)",
            "ours (× f_n)",
            "difference (× f_n)",
            "ours at 3600 rpm (Hz)",
        ],
    );
    let rows = [
        ("ball spin f_b", 2.375, m.ball_spin, f.ball_spin_hz),
        ("cage f_c", 0.601, m.cage, f.cage_hz),
        (
            "varying compliance f_VC",
            5.409,
            m.varying_compliance,
            f.varying_compliance_hz,
        ),
    ];
    let mut worst = 0.0f64;
    for (q, paper, ours, hz) in rows {
        let d = ours - paper;
        worst = worst.max(d.abs());
        t.push(vec![
            q.into(),
            format!("{paper:.3}"),
            format!("{ours:.5}"),
            format!("{d:+.5}"),
            format!("{hz:.3}"),
        ]);
        out.golden.scalar(format!("{q} multiple"), ours);
    }
    out.tables.push(t);
    out.claims.push(Claim::new(
        "table2.frequencies",
        "Table 2: f_b = 2.375 f_n, f_c = 0.601 f_n, f_VC = 5.409 f_n",
        "kinematics of model.md §2 (no slip)",
        format!("|ours − paper| ≤ {TABLE2_PRINT_TOL} (half a unit of the printed 3rd decimal) for all three"),
        "closed-form kinematics",
        format!(
            "f_b {}, f_c {}, f_VC {} (× f_n); worst |diff| {:.2e}",
            num(m.ball_spin),
            num(m.cage),
            num(m.varying_compliance),
            worst
        ),
        Verdict::from_bool(worst <= TABLE2_PRINT_TOL),
    ));
    Ok(())
}

/// The published multipliers of each bearing of the manifest against ours: the table, its claim
/// and the golden numbers.
fn published_multipliers(
    entries: &[RecordEntry],
    out: &mut ExperimentOutput,
) -> Result<(), ValidationError> {
    let mut t = Table::new(
        "cwru_multipliers",
        "Published multipliers (of the shaft rate) vs ours from the manifest geometry",
        &[
            "bearing",
            "quantity",
            "published",
            "ours",
            "relative difference",
        ],
    );
    let mut seen: Vec<String> = Vec::new();
    let mut worst_rel = 0.0f64;
    let mut n_cmp = 0;
    for e in entries {
        if seen.contains(&e.bearing.name) {
            continue;
        }
        seen.push(e.bearing.name.clone());
        let geo = e.bearing.geometry()?;
        let sp = RaceSpeeds::from_rpm(e.rotating_race, 60.0)
            .map_err(|er| ValidationError::analysis("race speeds", er))?;
        let mm = geo.frequencies(&sp).multiples();
        let ours = [
            ("BPFI", mm.bpfi),
            ("BPFO", mm.bpfo),
            ("FTF", mm.cage),
            ("BSF (= 2 × ball spin)", mm.ball_spin_twice),
        ];
        let publ = e
            .published_multipliers
            .map(|p| [p.bpfi, p.bpfo, p.ftf, p.bsf_twice_spin]);
        for (k, (q, o)) in ours.into_iter().enumerate() {
            let (published, rel) = match publ {
                Some(p) => {
                    let rel = (o - p[k]) / p[k];
                    worst_rel = worst_rel.max(rel.abs());
                    n_cmp += 1;
                    (format!("{}", p[k]), format!("{rel:+.2e}"))
                }
                None => ("(not published)".into(), String::new()),
            };
            t.push(vec![
                e.bearing.name.clone(),
                q.to_string(),
                published,
                format!("{o:.5}"),
                rel,
            ]);
            out.golden.scalar(format!("{} {q}", e.bearing.name), o);
        }
    }
    out.tables.push(t);
    out.claims.push(Claim::new(
        "table2.cwru",
        "Our kinematics reproduces CWRU's published SKF 6205 multipliers (BPFI 5.4152, BPFO 3.5848, FTF 0.39828, BSF 4.7135)",
        "inner race rotating, outer fixed; CWRU BSF = 2 f_b",
        format!("|relative difference| ≤ {CWRU_REL_TOL:.0e} for all {n_cmp} values"),
        "closed-form kinematics",
        format!("worst relative difference {worst_rel:.2e}"),
        if n_cmp == 0 { Verdict::NotEvaluated("no published multipliers".into()) } else { Verdict::from_bool(worst_rel <= CWRU_REL_TOL) },
    ));
    Ok(())
}

//! The report: Markdown (`report.md`, figures linked) and self-contained HTML (`report.html`,
//! SVG inline). A summary table of all claims comes first, then one section per experiment.

use crate::claims::{Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::ExperimentOutput;
use crate::golden::GoldenFile;
use crate::io::write_atomic_creating_dirs;
use crate::runner::{ExperimentRun, RunSummary};
use crate::table::{html_escape, Table};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The summary table of all claims of the run (also `claims.csv`): one row per claim, with the
/// verdict and, for a claim not evaluated, the reason.
pub fn claims_table(s: &RunSummary) -> Table {
    let columns: Vec<&str> = std::iter::once("experiment")
        .chain(CLAIM_COLUMNS)
        .chain(["verdict", "reason"])
        .collect();
    let mut t = Table::new("claims", "All claims", &columns);
    for r in &s.runs {
        match &r.result {
            Ok(o) => {
                for c in &o.claims {
                    let mut row = vec![r.id.to_string()];
                    row.extend(claim_cells(c));
                    row.push(c.verdict.short().to_string());
                    row.push(c.verdict.reason().unwrap_or_default().to_string());
                    t.push(row);
                }
            }
            Err(e) => t.push(vec![
                r.id.to_string(),
                "(experiment failed to run)".into(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                "not evaluated".into(),
                format!("experiment failed: {e}"),
            ]),
        }
    }
    t
}

/// Claim counts of a run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Counts {
    /// Claims that hold.
    pub holds: usize,
    /// Claims that do not hold.
    pub does_not_hold: usize,
    /// Claims not evaluated (an experiment that failed to run counts as one).
    pub not_evaluated: usize,
    /// The reasons of the claims not evaluated, with how many claims each.
    pub reasons: BTreeMap<String, usize>,
}

impl Counts {
    /// `31 hold, 0 do not hold, 7 not evaluated`, followed by the reasons when there are any.
    pub fn summary(&self) -> String {
        let mut m = format!(
            "{} hold, {} do not hold, {} not evaluated",
            self.holds, self.does_not_hold, self.not_evaluated
        );
        if !self.reasons.is_empty() {
            let list: Vec<String> = self
                .reasons
                .iter()
                .map(|(r, n)| format!("{n} × {r}"))
                .collect();
            let _ = write!(m, " (not evaluated: {})", list.join("; "));
        }
        m
    }
}

/// Counts the claims of a run by verdict.
pub fn counts(s: &RunSummary) -> Counts {
    let mut c = Counts::default();
    for r in &s.runs {
        match &r.result {
            Ok(o) => {
                for claim in &o.claims {
                    match &claim.verdict {
                        Verdict::Holds => c.holds += 1,
                        Verdict::DoesNotHold => c.does_not_hold += 1,
                        Verdict::NotEvaluated(why) => {
                            c.not_evaluated += 1;
                            *c.reasons.entry(why.clone()).or_default() += 1;
                        }
                    }
                }
            }
            Err(_) => {
                c.not_evaluated += 1;
                *c.reasons
                    .entry(format!("experiment {} failed to run", r.id))
                    .or_default() += 1;
            }
        }
    }
    c
}

const INTRO: &str = "Reproduction of C. Chen, Z. Deng, H. Wang, T. He, \"Simulation of Friction Fault of \
Lightly Loaded Flywheel Bearing Cage and Its Fault Characteristics\", Sensors 2022, 22(21), 8346, \
doi:10.3390/s22218346, with the model and conventions of `docs/model.md`. Every claim of the paper is a \
predicate over numbers measured on our simulation; a claim that does not hold is a result, reported \
with its numbers. The model is never tuned to make a claim hold.";

/// How the numbers are made (shown after the summary).
const METHOD: &[&str] = &[
    "Model and protocol: docs/model.md (2-DOF Hertzian model of the MB-ER-16K with the outer race turning at 3600 rpm; Table 1 parameters; Newmark-β average acceleration, dt = 1 µs, Newton iterations, steps cut at the pulse edges; start at the static equilibrium). Full configuration: 0.2 s transient discarded, 4 s recorded (1 s for the contact-force and load-region figures). Quick configuration (goldens, tests): 0.05 s and 0.5 s (0.25 s).",
    "Signals: the simulator's ẍ at 1 MHz is decimated to 50 kHz with a zero-phase order-10 Butterworth anti-alias filter (cut-off 20 kHz). Envelope spectrum: ẍ minus its mean, |Hilbert| over the full band, envelope mean removed, Hann window, single-sided amplitude spectrum.",
    "Line amplitudes — primary estimator: a joint least-squares fit, weighted by a Hann window, of every line of the lattice m·f_b + n·f_c (|m| ≤ 4, 0 < f ≤ 800 Hz) to the envelope (decimated to 5 kHz); the window keeps lines outside the model from leaking in through rectangular side lobes (the unweighted fit, off by up to 3 % against an independent model, is `Estimator::LeastSquares`). Every line f_b ± k f_c has a neighbour 1.73 Hz away (e.g. f_b − 2f_c = 70.39 Hz and 2f_c = 72.12 Hz); the fit has both in its model. A line is resolved when its nearest known neighbour is farther than the Hann main-lobe half width 2/T (T the record length): all sideband lines are resolved in the 4 s records and none in the 0.5 s quick records, where claims that need them are reported as not evaluated.",
    "Contrast estimator: the largest Hann-spectrum bin within ±2 Hz of the nominal frequency (interpolated). Its ±2 Hz window contains the 1.73 Hz neighbour, so it reads 2f_c instead of f_b − 2f_c where 2f_c is stronger; both numbers are shown where they matter.",
    "Trend claims use Spearman's rank correlation over the sweep, with the count of rises and falls printed. Every threshold is stated in the claim's predicate; thresholds were fixed before the runs and never adjusted to the outcome.",
    "Readings: the default reading is docs/model.md's (outer-race sign of δ, θ₀ = π − μ = 100° for fault balls 2 and 4, φ = 5°, vertical channel ẍ). The readings section shows the light-load sideband claim under the printed sign, φ in radians, the horizontal channel and a θ₀ sweep.",
];

/// The run's configuration line, its profile between `open` and `close` (bold markers).
fn configuration(s: &RunSummary, (open, close): (&str, &str)) -> String {
    format!(
        "Configuration: {open}{}{close}; {} experiments, {} distinct simulations, wall time {:.1} s.",
        s.profile,
        s.runs.len(),
        s.n_simulations,
        s.wall_s
    )
}

/// Report as Markdown; figures are linked as `<experiment>/<figure>.svg`.
pub fn markdown(s: &RunSummary) -> String {
    let mut m = String::new();
    let summary = counts(s).summary();
    let _ = writeln!(m, "# Reproduction report: Chen et al., Sensors 2022\n");
    let _ = writeln!(m, "{INTRO}\n");
    let _ = writeln!(m, "{}\n", configuration(s, ("**", "**")));
    let _ = writeln!(m, "## Summary of claims\n\n{summary}.\n");
    m.push_str(&claims_table(s).to_markdown());
    m.push('\n');
    let _ = writeln!(m, "## Method\n");
    for p in METHOD {
        let _ = writeln!(m, "- {p}");
    }
    m.push('\n');
    for r in &s.runs {
        let _ = writeln!(m, "## {} — {} (`{}`)\n", r.paper_figures, r.title, r.id);
        let _ = writeln!(m, "**What the paper shows.** {}\n", r.paper_shows);
        match &r.result {
            Err(err) => {
                let _ = writeln!(m, "**The experiment failed to run:** {err}\n");
            }
            Ok(o) => {
                for f in &o.figures {
                    let _ = writeln!(
                        m,
                        "![{}]({}/{}.svg)\n\n*{}* (data: [`{}/{}.csv`]({}/{}.csv))\n",
                        f.caption, r.id, f.id, f.caption, r.id, f.id, r.id, f.id
                    );
                }
                for t in &o.tables {
                    let _ = writeln!(m, "**{}**\n\n{}", t.title, t.to_markdown());
                }
                if !o.claims.is_empty() {
                    let t = experiment_claims_table(&o.claims);
                    let _ = writeln!(m, "**Claims**\n\n{}", t.to_markdown());
                }
                for note in &o.notes {
                    let _ = writeln!(m, "> {note}\n");
                }
            }
        }
        let _ = writeln!(m, "*(ran in {:.2} s)*\n", r.wall_s);
    }
    m
}

const CSS: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
table{border-collapse:collapse;margin:0.8em 0;font-size:0.88em}th,td{border:1px solid #ccc;padding:3px 7px;vertical-align:top}\
th{background:#f0f0f0}td.holds{background:#dff3df}td.fails{background:#f8dcdc}td.noeval{background:#f3f0d8}\
figure{margin:1em 0}figcaption{font-style:italic;font-size:0.9em}blockquote{color:#555;border-left:3px solid #ccc;margin-left:0;padding-left:1em}\
svg{max-width:100%;height:auto}h2{border-top:2px solid #ddd;padding-top:0.6em}";

/// Strips an XML declaration so an SVG document can be inlined in HTML.
fn inline_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// Self-contained HTML report (SVG inline).
pub fn html(s: &RunSummary, svgs: &BTreeMap<(String, String), String>) -> String {
    let mut m = String::new();
    let summary = counts(s).summary();
    let _ = write!(
        m,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Reproduction report: Chen et al. 2022</title><style>{CSS}</style></head><body>\n"
    );
    let _ = writeln!(
        m,
        "<h1>Reproduction report: Chen et al., Sensors 2022</h1>\n<p>{}</p>",
        html_escape(INTRO)
    );
    let _ = writeln!(m, "<p>{}</p>", configuration(s, ("<b>", "</b>")));
    let _ = writeln!(
        m,
        "<h2>Summary of claims</h2><p>{}.</p>",
        html_escape(&summary)
    );
    m.push_str(&claims_table(s).to_html());
    m.push_str("<h2>Method</h2><ul>");
    for p in METHOD {
        let _ = write!(m, "<li>{}</li>", html_escape(p));
    }
    m.push_str("</ul>\n");
    for r in &s.runs {
        html_run(&mut m, r, svgs);
    }
    m.push_str("</body></html>\n");
    m
}

/// One experiment's section of the HTML report.
fn html_run(m: &mut String, r: &ExperimentRun, svgs: &BTreeMap<(String, String), String>) {
    let _ = writeln!(
        m,
        "<h2 id=\"{}\">{} — {} (<code>{}</code>)</h2>",
        r.id,
        html_escape(r.paper_figures),
        html_escape(r.title),
        r.id
    );
    let _ = writeln!(
        m,
        "<p><b>What the paper shows.</b> {}</p>",
        html_escape(r.paper_shows)
    );
    match &r.result {
        Err(err) => {
            let _ = writeln!(
                m,
                "<p><b>The experiment failed to run:</b> {}</p>",
                html_escape(&err.to_string())
            );
        }
        Ok(o) => html_output(m, r.id, o, svgs),
    }
    let _ = writeln!(m, "<p><small>ran in {:.2} s</small></p>", r.wall_s);
}

/// An experiment's figures (SVG inline), tables, claims and notes in HTML.
fn html_output(
    m: &mut String,
    id: &str,
    o: &ExperimentOutput,
    svgs: &BTreeMap<(String, String), String>,
) {
    for f in &o.figures {
        let svg = svgs
            .get(&(id.to_string(), f.id.clone()))
            .map(|s| inline_svg(s))
            .unwrap_or("");
        let _ = writeln!(
            m,
            "<figure>{svg}<figcaption>{} (data: {}/{}.csv)</figcaption></figure>",
            html_escape(&f.caption),
            id,
            f.id
        );
    }
    for t in &o.tables {
        let _ = writeln!(m, "<p><b>{}</b></p>{}", html_escape(&t.title), t.to_html());
    }
    if !o.claims.is_empty() {
        let t = experiment_claims_table(&o.claims);
        let _ = writeln!(m, "<p><b>Claims</b></p>{}", t.to_html());
    }
    for note in &o.notes {
        let _ = writeln!(m, "<blockquote>{}</blockquote>", html_escape(note));
    }
}
/// Writes figures, tables, report and run goldens under `out_dir`; returns the paths written.
pub fn write_outputs(
    out_dir: &Path,
    summary: &RunSummary,
) -> Result<Vec<PathBuf>, ValidationError> {
    let mut written = Vec::new();
    let mut put = |p: PathBuf, bytes: &[u8]| -> Result<(), ValidationError> {
        write_atomic_creating_dirs(&p, bytes)?;
        written.push(p);
        Ok(())
    };
    let mut svgs: BTreeMap<(String, String), String> = BTreeMap::new();
    for r in &summary.runs {
        let Ok(out) = &r.result else { continue };
        let dir = out_dir.join(r.id);
        for f in &out.figures {
            let svg = f.to_svg()?;
            put(dir.join(format!("{}.svg", f.id)), svg.as_bytes())?;
            put(dir.join(format!("{}.csv", f.id)), f.to_csv().as_bytes())?;
            svgs.insert((r.id.to_string(), f.id.clone()), svg);
        }
        for t in &out.tables {
            put(dir.join(format!("{}.md", t.id)), t.to_markdown().as_bytes())?;
            put(dir.join(format!("{}.csv", t.id)), t.to_csv().as_bytes())?;
        }
        let g = GoldenFile::new(r.id, summary.profile, out.golden.clone());
        put(
            out_dir.join("golden-run").join(format!("{}.ron", r.id)),
            g.to_ron()?.as_bytes(),
        )?;
    }
    put(
        out_dir.join("claims.csv"),
        claims_table(summary).to_csv().as_bytes(),
    )?;
    put(out_dir.join("report.md"), markdown(summary).as_bytes())?;
    put(out_dir.join("report.html"), html(summary, &svgs).as_bytes())?;
    Ok(written)
}

/// The columns of [`claim_cells`].
const CLAIM_COLUMNS: [&str; 5] = ["claim", "reading", "predicate", "measured", "estimator"];

/// The cells of a claim that every claims table shows: statement, reading, predicate, measured,
/// estimator.
fn claim_cells(c: &Claim) -> [String; 5] {
    [
        c.statement.clone(),
        c.reading.clone(),
        c.predicate.clone(),
        c.measured.clone(),
        c.estimator.clone(),
    ]
}

/// One experiment's claims as a table (claim, reading, predicate, measured, estimator, verdict),
/// the same for the Markdown and the HTML report.
fn experiment_claims_table(claims: &[Claim]) -> Table {
    let columns: Vec<&str> = CLAIM_COLUMNS.into_iter().chain(["verdict"]).collect();
    let mut t = Table::new("c", "claims", &columns);
    for c in claims {
        let mut row = claim_cells(c).to_vec();
        row.push(c.verdict.label());
        t.push(row);
    }
    t
}

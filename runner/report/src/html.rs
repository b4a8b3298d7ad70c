//! `report.html`: the same content as `report.md` in one self-contained page (inline CSS, the
//! SVG plots inline, no scripts, fonts or links to fetch), so it opens offline from a CI
//! artifact.

use super::batch_report::BatchReport;
use super::markdown::{
    actual_label, baseline_label, expected_label, failed_bounds, pacing_label, totals,
};
use super::svg_plot::xml_escape as esc;
use super::Verdict;
use std::fmt::Write as _;
use stewart_exec::baseline::Severity;
use stewart_exec::paper_claims::ClaimVerdict;
use stewart_scenario::format::sig4;

const STYLE: &str = "body{font-family:DejaVu Sans,Arial,Helvetica,sans-serif;margin:24px;color:#222;max-width:1100px}\
table{border-collapse:collapse;margin:8px 0 16px}th,td{border:1px solid #bbb;padding:3px 8px;text-align:left;vertical-align:top}\
th{background:#eee}td.num{text-align:right}.pass,.holds{color:#11702b;font-weight:bold}\
.fail,.does-not-hold{color:#b00020;font-weight:bold}.not-run,.note{color:#666}\
blockquote{border-left:4px solid #ccc;margin:8px 0;padding:4px 12px;color:#444}\
figure{margin:8px 0}svg{max-width:100%;height:auto}code{background:#f3f3f3;padding:0 3px}";

/// Escapes free text (messages, notes, criteria) and sets its `code` spans as `<code>`, as
/// report.md's Markdown shows them; an unpaired backtick stays as it is.
fn prose(text: &str) -> String {
    let escaped = esc(text);
    let pieces: Vec<&str> = escaped.split('`').collect();
    let mut out = String::with_capacity(escaped.len() + 16);
    let paired = pieces.len() - (1 - pieces.len() % 2);
    for (i, piece) in pieces.iter().enumerate() {
        if i > 0 {
            out.push_str(match (i % 2 == 1, i < paired) {
                (true, true) => "<code>",
                (false, _) => "</code>",
                (true, false) => "`",
            });
        }
        out.push_str(piece);
    }
    out
}

/// Opens a `<table>` (with `attrs`, e.g. ` id="x"`) and its header row; rows follow, then
/// `</tbody></table>`.
fn open_table(html: &mut String, attrs: &str, headers: &[&str]) {
    let cells: String = headers.iter().map(|h| format!("<th>{h}</th>")).collect();
    let _ = writeln!(
        html,
        "<table{attrs}>\n<thead><tr>{cells}</tr></thead>\n<tbody>"
    );
}

/// The CSS class of a pass/fail cell.
fn pass_class(pass: bool) -> &'static str {
    if pass {
        "pass"
    } else {
        "fail"
    }
}

fn verdict_class(v: Verdict) -> &'static str {
    if v.is_success() {
        "pass"
    } else {
        "fail"
    }
}

fn claim_class(v: ClaimVerdict) -> &'static str {
    match v {
        ClaimVerdict::Holds => "holds",
        ClaimVerdict::DoesNotHold => "does-not-hold",
        ClaimVerdict::NotRun | ClaimVerdict::NotCheckedOnTarget => "not-run",
    }
}

/// A plot inlined: its `<svg>` element in a figure named after its file stem.
fn figure(html: &mut String, file_stem: &str, svg_element: &str) {
    let _ = writeln!(
        html,
        "<figure id=\"plot-{}\">{svg_element}</figure>",
        esc(file_stem)
    );
}

pub fn render(batch: &BatchReport) -> String {
    let mut html = String::new();
    let (passed, failed, errors) = totals(batch);
    let _ = writeln!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>stewart-run report</title>\n<style>{STYLE}</style>\n</head>\n<body>"
    );
    let _ = writeln!(html, "<h1>stewart-run report</h1>");
    let _ = writeln!(
        html,
        "<p>Target <code>{}</code> · {} scenario(s): {passed} passed, {failed} failed, {errors} error(s) · stewart-run {}</p>",
        esc(&batch.target),
        batch.reports.len(),
        env!("CARGO_PKG_VERSION")
    );
    if batch.baseline_failed() {
        let _ = writeln!(
            html,
            "<p class=\"fail\">Baseline: regression detected (see <a href=\"#baseline\">Baseline</a>).</p>"
        );
    }
    let _ = writeln!(html, "<h2 id=\"summary\">Summary</h2>");
    open_table(
        &mut html,
        " id=\"summary-table\"",
        &[
            "scenario",
            "target",
            "verdict",
            "expected",
            "failed bounds",
            "baseline",
        ],
    );
    for r in batch.reports {
        let _ = writeln!(
            html,
            "<tr><td><a href=\"#scenario-{0}\">{0}</a></td><td>{1}</td><td class=\"{2}\">{3}</td><td>{4}</td><td class=\"num\">{5}</td><td>{6}</td></tr>",
            esc(&r.name),
            esc(&r.target),
            verdict_class(r.verdict),
            r.verdict.label(),
            expected_label(r),
            failed_bounds(r),
            esc(&baseline_label(batch, &r.name))
        );
    }
    let _ = writeln!(html, "</tbody>\n</table>");
    html.push_str(&super::law_comparison::html(
        &super::law_comparison::of_reports(batch.reports),
    ));

    render_paper(batch, &mut html);
    render_baseline(batch, &mut html);

    let _ = writeln!(html, "<h2 id=\"scenarios\">Scenarios</h2>");
    for (r, figures) in batch.reports.iter().zip(&batch.figures) {
        let _ = writeln!(html, "<h3 id=\"scenario-{0}\">{0}</h3>", esc(&r.name));
        let _ = writeln!(
            html,
            "<p><span class=\"{}\">{}</span> (expected {}) · <code>{}</code> · target {}{} · integrator {} (h = {} s) · controller period {} s · simulated {} s of {} s · {} samples</p>",
            verdict_class(r.verdict),
            r.verdict.label(),
            expected_label(r),
            esc(&r.file),
            esc(&r.target),
            esc(&pacing_label(r)),
            esc(&r.integrator),
            sig4(r.plant_step_s),
            sig4(r.controller_period_s),
            sig4(r.simulated_s),
            sig4(r.duration_s),
            r.samples
        );
        if !r.description.trim().is_empty() {
            let _ = writeln!(html, "<p>{}</p>", prose(r.description.trim()));
        }
        if let Some(error) = &r.error {
            let _ = writeln!(html, "<p class=\"fail\">Error: {}</p>", prose(error));
        }
        if !r.bounds.is_empty() {
            open_table(
                &mut html,
                " class=\"bounds\"",
                &["bound", "actual", "expected", "result"],
            );
            for b in &r.bounds {
                let _ = writeln!(
                    html,
                    "<tr><td>{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
                    esc(&b.name),
                    actual_label(b),
                    prose(&b.expected),
                    pass_class(b.pass),
                    if b.pass { "held" } else { "violated" }
                );
            }
            let _ = writeln!(html, "</tbody>\n</table>");
        }
        if let Some(note) = &figures.note {
            let _ = writeln!(html, "<p class=\"note\">{}</p>", prose(note));
        }
        for plot in &figures.plots {
            figure(&mut html, &plot.file_stem, &plot.svg_element);
        }
    }
    let _ = writeln!(html, "</body>\n</html>");
    html
}

fn render_paper(batch: &BatchReport, html: &mut String) {
    let _ = writeln!(
        html,
        "<h2 id=\"paper\">Paper comparison (Section IV, Figs. 4–6, HIL)</h2>"
    );
    let paper = match &batch.paper {
        Ok(p) => p,
        Err(why) => {
            let _ = writeln!(html, "<p class=\"note\">{}</p>", prose(&why.to_string()));
            return;
        }
    };
    let _ = writeln!(
        html,
        "<p>Claims and criteria from <code>{}</code>.</p>",
        esc(&paper.file)
    );
    open_table(html, " id=\"paper-table\"", &["claim", "verdict"]);
    for c in &paper.claims {
        let _ = writeln!(
            html,
            "<tr><td><a href=\"#claim-{}\">{}</a></td><td class=\"{}\">{}</td></tr>",
            esc(&c.id),
            esc(&c.title),
            claim_class(c.verdict),
            c.verdict.label()
        );
    }
    let _ = writeln!(html, "</tbody>\n</table>");
    for (c, plots) in paper.claims_with_plots() {
        let _ = writeln!(
            html,
            "<h3 id=\"claim-{}\">{}</h3>",
            esc(&c.id),
            esc(&c.title)
        );
        let _ = writeln!(html, "<blockquote>{}</blockquote>", prose(&c.paper));
        open_table(html, "", &["criterion", "measured", "verdict"]);
        for check in &c.checks {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
                prose(&check.criterion),
                prose(&check.measured),
                claim_class(check.verdict),
                check.verdict.label()
            );
        }
        let _ = writeln!(html, "</tbody>\n</table>");
        if !c.targets.is_empty() {
            open_table(html, "", &["target", "verdict"]);
            for (target, verdict) in &c.targets {
                let _ = writeln!(
                    html,
                    "<tr><td>{}</td><td class=\"{}\">{}</td></tr>",
                    esc(target),
                    claim_class(*verdict),
                    verdict.label()
                );
            }
            let _ = writeln!(html, "</tbody>\n</table>");
        }
        for plot in plots {
            figure(html, &plot.file_stem, &plot.html_svg_element());
        }
    }
}

fn render_baseline(batch: &BatchReport, html: &mut String) {
    let _ = writeln!(html, "<h2 id=\"baseline\">Baseline</h2>");
    let Some(b) = &batch.baseline else {
        let _ = writeln!(
            html,
            "<p class=\"note\">No baseline given (use <code>--baseline reports/baseline.json</code>).</p>"
        );
        return;
    };
    if b.updated {
        let _ = writeln!(
            html,
            "<p>Baseline <code>{}</code> rewritten from this run (<code>--update-baseline</code>).</p>",
            esc(&b.file)
        );
        return;
    }
    let failures = b.failures().count() + b.traces.iter().filter(|t| !t.pass).count();
    let _ = writeln!(
        html,
        "<p><code>{}</code>: {} metric(s) and {} trace(s) compared, <span class=\"{}\">{failures} failure(s)</span>.</p>",
        esc(&b.file),
        b.compared_metrics,
        b.traces.len(),
        pass_class(failures == 0)
    );
    for (severity, heading, class) in [
        (Severity::Failure, "Failures", "fail"),
        (Severity::Warning, "Warnings", ""),
        (Severity::Note, "Notes", "note"),
    ] {
        let items: Vec<String> = b
            .findings
            .iter()
            .filter(|f| f.severity == severity)
            .map(|f| format!("<li>{}</li>", prose(&f.message)))
            .collect();
        if !items.is_empty() {
            let _ = writeln!(
                html,
                "<p class=\"{class}\">{heading}:</p>\n<ul>\n{}\n</ul>",
                items.join("\n")
            );
        }
    }
    if !b.traces.is_empty() {
        open_table(html, "", &["scenario", "signal", "reference", "result"]);
        for t in &b.traces {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
                esc(&t.scenario),
                esc(&t.signal),
                esc(&t.file),
                pass_class(t.pass),
                prose(&t.detail)
            );
        }
        let _ = writeln!(html, "</tbody>\n</table>");
    }
}

#[cfg(test)]
mod tests {
    use super::prose;

    #[test]
    fn code_spans_become_code_elements_and_text_is_escaped() {
        assert_eq!(
            prose("pid_step_heave on target `sim`: a < b & `c`"),
            "pid_step_heave on target <code>sim</code>: a &lt; b &amp; <code>c</code>"
        );
        assert_eq!(prose("no code"), "no code");
        assert_eq!(prose("one ` alone"), "one ` alone");
        assert_eq!(prose("`a` and ` b"), "<code>a</code> and ` b");
    }
}

//! report.html: one self-contained page (inline CSS, inline SVG figures, no scripts, nothing
//! fetched).

use std::fmt::Write as _;

use super::features::BAT_MASS_KG;
use super::markup::escape;
use super::tables::{fmt_num, Cell, Table};
use super::{StudyReport, SMOOTHNESS};

/// Tables longer than this are collapsed (`<details>`), so the long per-game, exclusion and
/// open-answer lists do not fill the first screens; their CSV is linked.
const COLLAPSE_ROWS: usize = 20;

fn table_html(out: &mut String, t: &Table) {
    table_html_collapsing(out, t, t.rows.len() > COLLAPSE_ROWS);
}

fn table_html_collapsing(out: &mut String, t: &Table, collapsed: bool) {
    if collapsed {
        let _ = write!(out, "<details class=\"long\"><summary>{} — {} rows (<a href=\"tables/{}.csv\">tables/{}.csv</a>)</summary>", escape(&t.title), t.rows.len(), escape(&t.name), escape(&t.name));
    }
    out.push_str("<div class=\"wide\">");
    let _ = write!(out, "<figure class=\"table\" id=\"{}\"><figcaption>{} <span class=\"file\">(tables/{}.csv)</span></figcaption><table><thead><tr>", escape(&t.name), escape(&t.title), escape(&t.name));
    for c in &t.columns {
        let _ = write!(out, "<th>{}</th>", escape(c));
    }
    out.push_str("</tr></thead><tbody>");
    for r in &t.rows {
        out.push_str("<tr>");
        for c in r {
            match c {
                Cell::Text(_) => {
                    let _ = write!(out, "<td class=\"t\">{}</td>", c.html());
                }
                _ => {
                    let _ = write!(out, "<td>{}</td>", c.html());
                }
            }
        }
        out.push_str("</tr>");
    }
    if t.rows.is_empty() {
        let _ = write!(
            out,
            "<tr><td colspan=\"{}\">(none)</td></tr>",
            t.columns.len().max(1)
        );
    }
    out.push_str("</tbody></table></figure></div>");
    out.push_str(if collapsed { "</details>\n" } else { "\n" });
}

/// A figure inline, its caption linking the SVG file [`super::figure_file_name`] wrote.
fn figure(out: &mut String, study: &str, id: &str, caption: &str, svg: &str) {
    let file = escape(&super::figure_file_name(study, id));
    let _ = writeln!(
        out,
        "<figure class=\"svg\" id=\"{}\">{svg}<figcaption>{} <span class=\"file\">(<a href=\"figures/{file}\">figures/{file}</a>)</span></figcaption></figure>",
        escape(id),
        escape(caption)
    );
}

/// The whole page: the findings first (one screen), then every figure, then each study's
/// tables, then the missing-data rules and what they excluded. `synthetic` is (synthetic
/// participants, all participants).
pub fn page(input: &str, studies: &[StudyReport], findings: &Table, exclusions: &Table, rules: &str, synthetic: (usize, usize)) -> String {
    let mut out = String::new();
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>Fencing: post-study report</title><style>\
body{font-family:sans-serif;margin:2em auto;max-width:1200px;padding:0 1em;color:#222}\
h1,h2,h3{font-weight:600}table{border-collapse:collapse;font-size:12px;margin:.4em 0 1.4em}\
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f0f0f0}\
td:first-child,th:first-child,th{text-align:left}figure{margin:0 0 1em}figcaption{font-size:13px;color:#444;margin:.3em 0}\
.file{color:#888;font-size:11px}.note{background:#f8f8f0;border-left:3px solid #cc9;padding:.4em .8em;font-size:13px}\
.scroll{max-height:420px;overflow:auto}.wide{overflow-x:auto}td.t{text-align:left}\
details.long{margin:0 0 1em}details.long>summary{font-size:13px;color:#444;cursor:pointer}\
figure.svg svg{max-width:100%;height:auto}#findings td{vertical-align:top;padding:1px 6px}#findings table{width:100%}#findings td:first-child{width:38%}#findings td:nth-child(2){width:24%}\
</style></head><body>\n");
    let _ = writeln!(out, "<h1>Fencing: post-study report</h1><p>Input: <code>{}</code>. Studies: {}. Every number below is in <code>summary.json</code>; every table is also a CSV file in <code>tables/</code>, every figure an SVG file in <code>figures/</code>.</p>", escape(input), studies.iter().map(|s| escape(s.name())).collect::<Vec<_>>().join(", "));
    if synthetic.0 > 0 {
        let _ = writeln!(out, "<div class=\"note\" style=\"border-left-color:#c33;background:#fbeeee\"><p><b>Synthetic data.</b> {} of {} participants are synthetic (testing mode): the person model held the bat, the heart rate was simulated and the answers were modelled (<code>sessions.synthetic_participant</code> and <code>games.attacker_record</code> in the store say who each was). Their figures describe the simulation, not people.</p></div>", synthetic.0, synthetic.1);
    }
    out.push_str("<h2 id=\"findings-heading\">Findings</h2>");
    // One table per study without the study column, so that the findings fit a screen; the
    // CSV keeps the column.
    let _ = writeln!(out, "<div id=\"findings\"><p class=\"file\">The seed's figures are quoted as section 4.4 prints them; every number of this study is also in the tables below (<a href=\"tables/findings.csv\">tables/findings.csv</a>).</p>");
    for s in studies {
        let rows: Vec<Vec<Cell>> = findings.rows.iter().filter(|r| matches!(r.first(), Some(Cell::Text(t)) if t == s.name())).map(|r| r[1..].to_vec()).collect();
        let kind = match s {
            StudyReport::One { .. } => "study one, section 4.4.1",
            StudyReport::Two { .. } => "study two, section 4.4.2",
        };
        let _ = write!(out, "<h3>{} ({kind})</h3><div class=\"wide\"><table><thead><tr>", escape(s.name()));
        for c in &findings.columns[1..] {
            let _ = write!(out, "<th>{}</th>", escape(c));
        }
        out.push_str("</tr></thead><tbody>");
        for r in rows {
            out.push_str("<tr>");
            for c in r {
                let _ = write!(out, "<td class=\"t\">{}</td>", c.html());
            }
            out.push_str("</tr>");
        }
        out.push_str("</tbody></table></div>\n");
    }
    out.push_str("</div>\n<h2>Figures</h2>\n");
    for s in studies {
        let (summary_study, figures) = match s {
            StudyReport::One { summary, figures, .. } => (&summary.study, figures),
            StudyReport::Two { summary, figures, .. } => (&summary.study, figures),
        };
        for f in figures {
            figure(&mut out, summary_study, &f.0, &format!("{}: {}", summary_study, f.1), &f.2);
        }
    }
    out.push_str("<p class=\"note\">The tables of each study follow; the missing-data rules and everything they excluded are at the end of the page.</p>\n");
    for s in studies {
        match s {
            StudyReport::One { summary, tables, .. } => {
                let _ = writeln!(out, "<h2>{} — study one (section 4.4.1)</h2><p>{} participants ({} complete), {} counted games, policies: {}.</p>", escape(&summary.study), summary.participants, summary.participants_complete, summary.games_counted, escape(&summary.policies.join(", ")));
                let by = |name: &str| tables.iter().find(|t| t.name.ends_with(name));
                out.push_str("<h3>Participants</h3>");
                if let Some(t) = by("_demographics") {
                    table_html(&mut out, t);
                }
                out.push_str("<h3>User acceptance</h3>");
                if let Some(t) = by("_tam_distribution") {
                    table_html(&mut out, t);
                }
                if let Some(t) = by("_ie_by_exercise") {
                    table_html(&mut out, t);
                }
                out.push_str("<h3>Heart rate</h3>");
                if let Some(t) = by("_heart_rate_shares") {
                    table_html(&mut out, t);
                }
                if let Some(t) = by("_adjectives_by_heart_rate") {
                    table_html(&mut out, t);
                }
                out.push_str("<div class=\"scroll\">");
                if let Some(t) = by("_heart_rate_sections") {
                    table_html(&mut out, t);
                }
                out.push_str("</div><div class=\"scroll\">");
                if let Some(t) = by("_heart_rate_games") {
                    table_html(&mut out, t);
                }
                out.push_str("</div><h3>The human learning effect</h3>");
                for name in ["_policy_scores", "_scores_by_position", "_best_participant", "_score_anovas"] {
                    if let Some(t) = by(name) {
                        table_html(&mut out, t);
                    }
                }
                out.push_str("<h3>Human performance</h3>");
                for name in [
                    "_spread_correlations",
                    "_score_spread",
                    "_style_variance_top_bottom",
                    "_person_style",
                ] {
                    if let Some(t) = by(name) {
                        table_html(&mut out, t);
                    }
                }
                out.push_str("<h3>Policy styles</h3>");
                match &summary.style.robot.undefined {
                    Some(why) => {
                        let _ = write!(out, "<p>Not computed: {}</p>", escape(why));
                    }
                    None => {
                        if let Some(r) = &summary.style.robot.value {
                            let _ = write!(out, "<p>The first three components keep {} % of the variance ({} games).</p>", fmt_num(r.retained_variance_3 * 100.0), r.games);
                        }
                    }
                }
                for name in ["_robot_style_pca", "_robot_style_components"] {
                    if let Some(t) = by(name) {
                        table_html(&mut out, t);
                    }
                }
                out.push_str("<h3>Enjoyment and difficulty</h3>");
                match &summary.rankings.value {
                    Some(r) => {
                        let _ = write!(
                            out,
                            "<p>{} participants. {}.</p>",
                            r.participants,
                            escape(&r.method)
                        );
                    }
                    None => {
                        let _ = write!(
                            out,
                            "<p>Not computed: {}</p>",
                            escape(summary.rankings.undefined.as_deref().unwrap_or(""))
                        );
                    }
                }
                for name in ["_rankings", "_ranking_omnibus", "_ranking_paired_t", "_ranking_correlation"] {
                    if let Some(t) = by(name) {
                        table_html(&mut out, t);
                    }
                }
            }
            StudyReport::Two { summary, tables, .. } => {
                let _ = writeln!(out, "<h2>{} — study two (section 4.4.2)</h2><p>{} participants ({} complete), {} counted games, policies: {}.</p>", escape(&summary.study), summary.participants, summary.participants_complete, summary.games_counted, escape(&summary.policies.join(", ")));
                for t in tables {
                    table_html(&mut out, t);
                }
            }
        }
    }
    let _ = writeln!(out, "<h2>Missing data</h2><div class=\"note\"><p>{}</p><p><b>Gameplay features</b> (section 4.3.3) are computed from the centre of the bat (the midpoint of its two ends) per 10 ms frame: total displacement change |Δx|, |Δy|, |Δz| summed; mean |velocity|, |acceleration|, |jerk| by finite differences; total kinetic energy Σ ½ m |v|² over the frames with an assumed bat mass m = {BAT_MASS_KG} kg; smoothness = {}. The person's bat gives each participant's style; the robot's bat gives each policy's style (PCA of standardised per-game features).</p><p>\"undefined\" marks a statistic that is not defined for the data (as scipy's nan: zero variance, ties); a test that could not be run at all names the reason.</p></div>", escape(rules), escape(SMOOTHNESS));
    out.push_str("<h3>Excluded or noted data</h3>");
    table_html(&mut out, exclusions);
    out.push_str("</body></html>\n");
    out
}

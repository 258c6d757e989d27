//! The screening's text table: one row per file, the counts last.

use super::Summary;

/// `file  verdict  coverage  duration_s  finding`, the file column as wide as the longest
/// name, and the counts line under it.
pub fn render(s: &Summary) -> String {
    let width = s
        .files
        .iter()
        .map(|o| o.file.chars().count())
        .chain(std::iter::once(4))
        .max()
        .unwrap_or(4);
    let mut out = format!(
        "{:<width$}  {:<7}  {:<9}  {:>10}  {}\n",
        "file", "verdict", "coverage", "duration_s", "tightest margin, first violation or error"
    );
    for o in &s.files {
        let coverage = o.coverage.map_or("-", |c| c.into());
        out.push_str(&format!(
            "{:<width$}  {:<7}  {:<9}  {:>10.3}  {}\n",
            o.file,
            o.status.label(),
            coverage,
            o.duration_s,
            one_line(&o.detail)
        ));
    }
    out.push_str(&s.line());
    out.push('\n');
    out
}

/// A row stays one line whatever an error message holds.
fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

//! The screening as JUnit XML, the report format CI systems (GitLab, GitHub Actions,
//! Jenkins) show as tests: one `testcase` per file, a `failure` for a file that fails its
//! check, an `error` for one that could not be checked.

use super::{Outcome, Status, Summary};

/// The document, one `testsuite` named `suite`.
pub fn render(s: &Summary, suite: &str) -> String {
    let c = &s.counts;
    let head = format!(
        "tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"0\" time=\"{:.3}\"",
        c.files, c.fail, c.error, s.wall_s
    );
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str(&format!("<testsuites name=\"{}\" {head}>\n", escape(suite)));
    out.push_str(&format!(
        "  <testsuite name=\"{}\" {head}>\n",
        escape(suite)
    ));
    for o in &s.files {
        testcase(&mut out, o);
    }
    out.push_str("  </testsuite>\n</testsuites>\n");
    out
}

fn testcase(out: &mut String, o: &Outcome) {
    out.push_str(&format!(
        "    <testcase name=\"{}\" classname=\"{}\" file=\"{}\" time=\"{:.3}\"",
        escape(&o.file),
        escape(o.platform.as_deref().unwrap_or("hexguard")),
        escape(&o.file),
        o.duration_s
    ));
    let (tag, kind) = match o.status {
        Status::Pass => {
            out.push_str(&format!(
                ">\n      <system-out>{}</system-out>\n    </testcase>\n",
                escape(&o.detail)
            ));
            return;
        }
        Status::Fail => ("failure", "limit_violation"),
        Status::Error => ("error", "not_checked"),
    };
    // The whole text answer when it is at hand (the CLI), else where it is (a job).
    let body = match (&o.text, &o.link) {
        (Some(text), _) => text.clone(),
        (None, Some(link)) => format!("{}\nthe whole check: {link}", o.detail),
        (None, None) => o.detail.clone(),
    };
    out.push_str(&format!(
        ">\n      <{tag} message=\"{}\" type=\"{kind}\">{}</{tag}>\n    </testcase>\n",
        escape(&o.detail),
        escape(&body)
    ));
}

/// Text for an attribute or an element: the five markup characters as entities, and the
/// control characters XML 1.0 cannot hold dropped.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(ch),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => out.push(c),
        }
    }
    out
}

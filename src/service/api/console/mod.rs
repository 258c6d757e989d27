//! The console page at `/`: HTML, CSS and a small script built into the binary. It talks to
//! this service only (its Content-Security-Policy says so), with no build step and no CDN.

use axum::http::header;
use axum::response::{IntoResponse, Response};

const INDEX_HTML: &str = include_str!("index.html");
const CONSOLE_CSS: &str = include_str!("console.css");
const CONSOLE_JS: &str = include_str!("console.js");

/// Same origin only; the charts are shown from `blob:` URLs of the SVG the check returned.
const POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
                      img-src 'self' blob:; connect-src 'self'; form-action 'self'; \
                      base-uri 'none'; frame-ancestors 'none'";

fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CONTENT_SECURITY_POLICY, POLICY),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

/// GET /: the console page.
pub async fn index() -> Response {
    asset("text/html; charset=utf-8", INDEX_HTML)
}

/// GET /console.css.
pub async fn css() -> Response {
    asset("text/css; charset=utf-8", CONSOLE_CSS)
}

/// GET /console.js.
pub async fn js() -> Response {
    asset("text/javascript; charset=utf-8", CONSOLE_JS)
}

//! The console page at `/`: its weight and origins over plain HTTP (always), and the page
//! driven in Debian's headless Chromium through chromium-driver (when `HEXGUARD_TEST_BROWSER`
//! is set, as `.ci/run` does; without it the browser test says why it skips).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::Server;
use fantoccini::actions::{InputSource, KeyAction, KeyActions};
use fantoccini::key::Key;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{Value, json};

/// The page, its stylesheet and its script: what a first load fetches.
const ASSETS: [&str; 3] = ["/", "/console.css", "/console.js"];

#[tokio::test]
async fn the_page_is_light_and_names_no_other_origin() {
    let server = Server::default().await;
    let c = common::client();
    let mut total = 0;
    for path in ASSETS {
        let res = c.get(server.url(path)).send().await.unwrap();
        assert_eq!(res.status(), 200, "{path}");
        let csp = res.headers()["content-security-policy"]
            .to_str()
            .unwrap()
            .to_string();
        assert!(
            csp.contains("default-src 'none'") && csp.contains("connect-src 'self'"),
            "{csp}"
        );
        let body = res.text().await.unwrap();
        total += body.len();
        // No absolute URL to fetch from: every src, href and fetch is a path on this service.
        for needle in ["http://", "https://", "//cdn", "@import"] {
            assert!(!body.contains(needle), "{path} names {needle}");
        }
    }
    assert!(total < 300_000, "first load {total} bytes");
    let html = c
        .get(server.url("/"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    for r in ["/console.css", "/console.js"] {
        assert!(html.contains(r), "the page loads {r}");
    }
}

/// The environment variable that asks for the browser test.
const ASK: &str = "HEXGUARD_TEST_BROWSER";

fn examples(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

fn screenshots() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/screenshots");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// chromium-driver on a free port, killed when dropped.
struct Driver(Child, u16);

impl Driver {
    fn start() -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let exe = ["/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver"]
            .into_iter()
            .find(|p| Path::new(p).exists())
            .expect("chromium-driver is installed (apt-get install chromium chromium-driver)");
        let child = Command::new(exe)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        // Owned before the wait, so that a failure below still kills and reaps it.
        let driver = Driver(child, port);
        for _ in 0..100 {
            if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
                return driver;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("chromedriver did not listen on {port}");
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

async fn browser(driver: &Driver) -> Client {
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({"binary": "/usr/bin/chromium",
               "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                        "--window-size=1366,900"]}),
    );
    let connector = hyper_util::client::legacy::connect::HttpConnector::new();
    ClientBuilder::new(connector)
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{}", driver.1))
        .await
        .expect("a Chromium session")
}

/// A screenshot of the whole page (the window stretched to it, then put back).
async fn shot(c: &Client, name: &str) {
    let h = script(c, "return document.documentElement.scrollHeight")
        .await
        .as_u64()
        .unwrap_or(900);
    c.set_window_size(1366, h.clamp(900, 8000) as u32)
        .await
        .unwrap();
    let png = c.screenshot().await.unwrap();
    c.set_window_size(1366, 900).await.unwrap();
    std::fs::write(screenshots().join(format!("console-{name}.png")), png).unwrap();
}

async fn script(c: &Client, js: &str) -> Value {
    c.execute(js, vec![]).await.unwrap()
}

/// Choose `file` (with aerospace axes for the console exports), run, and wait for an answer.
async fn run_file(c: &Client, file: &Path, aerospace: bool) {
    let input = c.find(Locator::Id("trajectory-file")).await.unwrap();
    input.send_keys(file.to_str().unwrap()).await.unwrap();
    let axes = c.find(Locator::Id("axes")).await.unwrap();
    axes.select_by_value(if aerospace { "aerospace" } else { "" })
        .await
        .unwrap();
    click(c, "run").await;
    wait_answer(c).await;
}

/// Until the result or the error panel shows (and the run button is back).
async fn wait_answer(c: &Client) {
    for _ in 0..600 {
        let v = script(c, "return !document.getElementById('run').disabled && \
            (!document.getElementById('result').hidden || !document.getElementById('error').hidden)").await;
        if v == json!(true) {
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("no answer on the page within 60 s");
}

/// The check the page ran, asked of the API directly.
async fn expected(server: &Server, file: &Path) -> Value {
    let body = std::fs::read_to_string(file).unwrap();
    let url = server.url("/v1/check?platform=flight-simulator&axes=aerospace");
    let res = common::client()
        .post(url)
        .header("content-type", "text/csv")
        .body(body)
        .send()
        .await
        .unwrap();
    res.json().await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_console_page_works_in_headless_chromium() {
    if std::env::var_os(ASK).is_none() {
        // Straight to the terminal: the test harness would hide a println! of a passing test.
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED the browser test: set {ASK}=1 with chromium and chromium-driver installed (.ci/run does)"
        );
        return;
    }
    let server = Server::default().await;
    let driver = Driver::start();
    let c = browser(&driver).await;
    open_on_the_flight_simulator(&c, &server).await;
    shot(&c, "1-empty").await;
    let tabs = keyboard_reaches_run(&c).await;
    assert!(
        tabs > 5,
        "the form's controls come before the run button ({tabs} tabs)"
    );

    // A passing export.
    let pass = examples("console/1-takeoff-roll.csv");
    run_file(&c, &pass, true).await;
    assert_eq!(
        c.find(Locator::Id("verdict"))
            .await
            .unwrap()
            .text()
            .await
            .unwrap(),
        "PASS"
    );
    assert_eq!(rows(&c).await, 0);
    charts_with_limits(&c, &["strokes", "speeds"]).await;
    shot(&c, "2-pass").await;

    // A failing one: as many rows as the API lists, and a row marks its time on the charts.
    let fail = examples("console/3-hard-landing.csv");
    run_file(&c, &fail, true).await;
    assert_eq!(
        c.find(Locator::Id("verdict"))
            .await
            .unwrap()
            .text()
            .await
            .unwrap(),
        "FAIL"
    );
    let want = expected(&server, &fail).await;
    assert_eq!(rows(&c).await, want["violations"].as_array().unwrap().len());
    assert!(rows(&c).await > 0);
    charts_with_limits(&c, &["strokes", "speeds"]).await;
    c.find(Locator::Css("#violations tbody tr"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let marks = script(
        &c,
        "return document.querySelectorAll('.chart .mark').length",
    )
    .await;
    assert!(
        marks.as_u64() > Some(0),
        "a clicked row marks the charts: {marks}"
    );
    // Sorting by excess, largest first, on a second click.
    let excess = c
        .find(Locator::Css("#violations th button[data-key=excess]"))
        .await
        .unwrap();
    excess.click().await.unwrap();
    excess.click().await.unwrap();
    let first = script(
        &c,
        "return document.querySelector('#violations tbody tr td:nth-child(7)').textContent",
    )
    .await;
    let most = want["violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["excess"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let shown: f64 = first
        .as_str()
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (shown - most).abs() <= 1e-3 * most.max(1.0),
        "{shown} vs {most}"
    );
    shot(&c, "3-fail").await;

    // A bad file: the error panel names the field.
    let bad = std::env::temp_dir().join(format!("hexguard-bad-{}.csv", std::process::id()));
    std::fs::write(&bad, "time_s,heave_m\n0.0,0.0\n0.01,zero\n0.02,0.0\n").unwrap();
    run_file(&c, &bad, false).await;
    assert!(
        !c.find(Locator::Id("error"))
            .await
            .unwrap()
            .text()
            .await
            .unwrap()
            .is_empty()
    );
    let panel = c
        .find(Locator::Id("error"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        panel.contains("trajectory") && panel.contains("heave"),
        "{panel}"
    );
    assert_eq!(
        script(&c, "return document.getElementById('result').hidden").await,
        json!(true)
    );
    shot(&c, "4-error").await;
    let _ = std::fs::remove_file(&bad);
    let summary = sinusoids_with_a_record(&c, &server).await;
    sinusoids_as_a_job(&c, &summary).await;
    c.close().await.unwrap();
}

/// The sinusoid form with a soft start, a phase and an offset, recorded: the page checks
/// what the API checks for the same analytic trajectory (and not the one without the soft
/// start, phase and offset), shows the advice above the violation table, and the record.
/// Gives the summary shown.
async fn sinusoids_with_a_record(c: &Client, server: &Server) -> String {
    open_on_the_flight_simulator(c, server).await;
    script(
        c,
        "document.getElementById('sinusoid-box').open = true; return true",
    )
    .await;
    let fields = [
        ("duration", "10"),
        ("soft-start", "2"),
        ("heave-amplitude", "0.6"),
        ("heave-frequency", "0.4"),
        ("heave-phase", "90"),
        ("heave-offset", "0.05"),
    ];
    for (id, value) in fields {
        let input = c.find(Locator::Id(id)).await.unwrap();
        input.clear().await.unwrap();
        input.send_keys(value).await.unwrap();
    }
    click(c, "record").await;
    shot(c, "5-sinusoids").await;
    click(c, "run").await;
    wait_answer(c).await;
    let summary = text_of(c, "summary").await;
    let api = |heave: Value, soft: Option<f64>| {
        let mut a = json!({"duration_s": 10, "sample_rate_hz": 100, "heave": heave});
        if let Some(d) = soft {
            a["soft_start"] = json!({"duration_s": d});
        }
        let body = json!({"platform": "flight-simulator", "trajectory": {"continues_motion": true, "analytic": a}});
        async move {
            let res = common::client()
                .post(server.url("/v1/check"))
                .json(&body)
                .send()
                .await
                .unwrap();
            res.json::<Value>().await.unwrap()["summary"].clone()
        }
    };
    let full = json!({"offset": 0.05, "sinusoids": [{"amplitude": 0.6, "frequency_hz": 0.4, "phase": 90}]});
    let plain = json!({"sinusoids": [{"amplitude": 0.6, "frequency_hz": 0.4}]});
    assert_eq!(json!(summary), api(full, Some(2.0)).await);
    assert_ne!(json!(summary), api(plain, None).await);
    assert!(summary.starts_with("FAIL"), "{summary}");
    let above = script(
        c,
        "return !!(document.getElementById('advice').compareDocumentPosition(\
         document.getElementById('violations')) & Node.DOCUMENT_POSITION_FOLLOWING)",
    )
    .await;
    assert_eq!(
        above,
        json!(true),
        "the advice comes before the violation table"
    );
    let advice = text_of(c, "advice").await;
    assert!(advice.starts_with("Scale the motion"), "{advice}");
    let recorded = text_of(c, "record-id").await;
    let id = recorded
        .strip_prefix("Recorded as ")
        .expect("the record is shown");
    let res = common::client()
        .get(server.url(&format!("/v1/checks/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200, "record {id}");
    shot(c, "6-sinusoid-result").await;
    summary
}

/// The same form run as a job: the progress bar only goes forward and ends full, and the
/// job's report is the direct check's (`summary`), recorded.
async fn sinusoids_as_a_job(c: &Client, summary: &str) {
    click(c, "as-job").await;
    click(c, "run").await;
    wait_answer(c).await;
    let shown = text_of(c, "summary").await;
    assert_eq!(shown, summary);
    let progress = script(c, "return state.progress").await;
    let p: Vec<f64> = serde_json::from_value(progress).unwrap();
    assert!(p.windows(2).all(|w| w[0] <= w[1]), "{p:?}");
    assert_eq!(p.last(), Some(&1.0), "{p:?}");
    let job = text_of(c, "job-state").await;
    assert!(job.contains(": done (100 %)"), "{job}");
    let recorded = text_of(c, "record-id").await;
    assert!(recorded.starts_with("Recorded as "), "{recorded}");
    let charts = text_of(c, "charts").await;
    assert!(charts.contains("?chart=KIND"), "{charts}");
    shot(c, "7-job").await;
}

/// The page, once the preset list has arrived from /v1/platforms, on the flight simulator.
async fn open_on_the_flight_simulator(c: &Client, server: &Server) {
    c.goto(&server.url("/")).await.unwrap();
    for _ in 0..100 {
        let n = script(
            c,
            "return document.querySelectorAll('#platform option').length",
        )
        .await;
        if n.as_u64() > Some(1) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    c.find(Locator::Id("platform"))
        .await
        .unwrap()
        .select_by_value("flight-simulator")
        .await
        .unwrap();
}

/// Click the element with id `id`.
async fn click(c: &Client, id: &str) {
    c.find(Locator::Id(id))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
}

/// The text of the element with id `id`.
async fn text_of(c: &Client, id: &str) -> String {
    c.find(Locator::Id(id)).await.unwrap().text().await.unwrap()
}

async fn rows(c: &Client) -> usize {
    c.find_all(Locator::Css("#violations tbody tr"))
        .await
        .unwrap()
        .len()
}

/// Each chart is on the page (an image with its title) and its SVG draws a limit line.
async fn charts_with_limits(c: &Client, kinds: &[&str]) {
    let got = script(
        c,
        "return state.charts.map(c => [c.kind, c.svg.includes('stroke=\"#AA0011\"'), \
        document.querySelector('.chart[data-kind=' + c.kind + '] img').naturalWidth])",
    )
    .await;
    let got = got.as_array().unwrap();
    for k in kinds {
        let row = got
            .iter()
            .find(|r| r[0] == *k)
            .unwrap_or_else(|| panic!("no {k} chart: {got:?}"));
        assert_eq!(row[1], json!(true), "{k} draws its limits");
        assert_eq!(row[2], json!(1200), "{k} is shown");
    }
}

/// Press `key` on whatever has the focus (as a person does, not typed into an element).
async fn press(c: &Client, key: Key) {
    let k: char = key.into();
    let a = KeyActions::new("keyboard".into())
        .then(KeyAction::Down { value: k })
        .then(KeyAction::Up { value: k });
    c.perform_actions(a).await.unwrap();
}

/// Tab from the top of the page reaches the run button through every control on the way.
async fn keyboard_reaches_run(c: &Client) -> usize {
    script(
        c,
        "document.activeElement && document.activeElement.blur(); window.scrollTo(0, 0)",
    )
    .await;
    for tabs in 1..=60 {
        press(c, Key::Tab).await;
        if script(c, "return document.activeElement.id").await == json!("run") {
            return tabs;
        }
    }
    panic!("60 tabs never reached the run button");
}

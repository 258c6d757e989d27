//! A real server on an ephemeral loopback port, for the integration tests.
#![allow(dead_code)]

use serde_json::Value;

use hexguard::service::api::{self, ServiceConfig};
use tokio::sync::oneshot;

pub struct Server {
    pub base: String,
    stop: Option<oneshot::Sender<()>>,
    pub handle: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl Server {
    pub async fn start(config: ServiceConfig) -> Server {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let base = format!("http://{}", listener.local_addr().unwrap());
        let (tx, rx) = oneshot::channel();
        let handle = tokio::spawn(async move {
            api::serve_on(listener, &config, async {
                let _ = rx.await;
            })
            .await
        });
        Server {
            base,
            stop: Some(tx),
            handle,
        }
    }

    pub async fn default() -> Server {
        Self::start(ServiceConfig::default()).await
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Ask for a graceful shutdown.
    pub fn shutdown(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
    }
}

pub fn client() -> reqwest::Client {
    reqwest::Client::builder().build().unwrap()
}

/// POST a JSON string; returns status, content type and parsed body.
pub async fn post(server: &Server, path: &str, body: &str) -> (u16, String, serde_json::Value) {
    send(server, path, body, "application/json").await
}

pub async fn send(
    server: &Server,
    path: &str,
    body: &str,
    content_type: &str,
) -> (u16, String, serde_json::Value) {
    let res = client()
        .post(server.url(path))
        .header("content-type", content_type)
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    let status = res.status().as_u16();
    let ct = res
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    let text = res.text().await.unwrap();
    let json = serde_json::from_str(&text).unwrap_or(serde_json::Value::String(text));
    (status, ct, json)
}

/// Asserts a problem+json body of `status` whose fields or detail mention `needle`.
pub fn assert_problem(got: &(u16, String, serde_json::Value), status: u16, needle: &str) {
    let (s, ct, body) = got;
    assert_eq!(*s, status, "body: {body}");
    assert_eq!(ct, "application/problem+json", "body: {body}");
    assert_eq!(body["status"], status);
    let text = body.to_string();
    assert!(text.contains(needle), "expected '{needle}' in {text}");
}

/// An analytic heave trajectory request on a preset.
pub fn heave_request(preset: &str, amplitude_m: f64, duration_s: f64) -> String {
    serde_json::json!({
        "platform": preset,
        "trajectory": {"continues_motion": true,
            "analytic": {"duration_s": duration_s, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": amplitude_m, "omega_rad_s": 1.0}]}}}
    })
    .to_string()
}

/// The server binary at a path another user can reach: the build's own may lie under a
/// folder only its owner may enter (a clone in `mktemp -d` is 0700), so a hard link (or a
/// copy, across file systems) in the temp folder, made once per test process. The folder is
/// named after the build's path, not the process: each run replaces the link of the one
/// before (a folder per process kept a 70 to 140 MB executable alive per test run).
fn binary_for_others() -> std::path::PathBuf {
    use std::hash::{Hash, Hasher};
    use std::os::unix::fs::PermissionsExt;
    static LINK: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    LINK.get_or_init(|| {
        let from = env!("CARGO_BIN_EXE_hexguard");
        let mut h = std::hash::DefaultHasher::new();
        from.hash(&mut h);
        let dir = std::env::temp_dir().join(format!("hexguard-bin-{:016x}", h.finish()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
        let to = dir.join("hexguard");
        let _ = std::fs::remove_file(&to);
        if std::fs::hard_link(from, &to).is_err() {
            std::fs::copy(from, &to).unwrap();
        }
        std::fs::set_permissions(&to, std::fs::Permissions::from_mode(0o755)).unwrap();
        to
    })
    .clone()
}

/// The real `hexguard serve` as a child process on an ephemeral loopback port (for what an
/// in-process server cannot show: signals, the process's own CPU time, its exit).
pub struct Process {
    pub child: std::process::Child,
    pub base: String,
    pub addr: std::net::SocketAddr,
    /// Every line the process has written to stdout so far (its JSON log).
    pub log: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

impl Process {
    /// Start `hexguard serve --addr 127.0.0.1:0 <args>` and wait for its "listening" line.
    pub fn start(args: &[&str]) -> Process {
        Self::start_as(args, None)
    }

    /// `start`, as the user `uid` when given (the test runs as root).
    pub fn start_as(args: &[&str], uid: Option<u32>) -> Process {
        use std::io::BufRead;
        use std::os::unix::process::CommandExt;
        let mut command = match uid {
            Some(_) => std::process::Command::new(binary_for_others()),
            None => std::process::Command::new(env!("CARGO_BIN_EXE_hexguard")),
        };
        if let Some(uid) = uid {
            command.uid(uid).gid(uid);
        }
        let mut child = command
            .args(["serve", "--addr", "127.0.0.1:0"])
            .args(args)
            // A database of its own unless the test names one.
            .args(if args.contains(&"--database") {
                &[][..]
            } else {
                &["--database", "sqlite::memory:"][..]
            })
            .env("RUST_LOG", "info")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::inherit())
            .spawn()
            .unwrap();
        let stdout = child.stdout.take().unwrap();
        let mut lines = std::io::BufReader::new(stdout).lines();
        let addr = loop {
            let line = lines
                .next()
                .expect("the server printed its address")
                .unwrap();
            let v: serde_json::Value = serde_json::from_str(&line).unwrap_or_default();
            if let Some(a) = v["fields"]["addr"].as_str() {
                break a.parse::<std::net::SocketAddr>().unwrap();
            }
        };
        // Keep draining the log so the child never blocks on a full pipe.
        let log = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let keep = log.clone();
        std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                keep.lock().unwrap().push(line);
            }
        });
        Process {
            child,
            base: format!("http://{addr}"),
            addr,
            log,
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// User plus system CPU time of the process so far (s), from /proc/PID/stat.
    pub fn cpu_seconds(&self) -> f64 {
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", self.child.id())).unwrap();
        // Fields after the command name (which is in parentheses and may hold spaces).
        let rest = &stat[stat.rfind(')').unwrap() + 2..];
        let f: Vec<&str> = rest.split_whitespace().collect();
        let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
        // SAFETY: sysconf reads a constant of the system.
        let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
        ticks / hz
    }

    /// Threads of the process now.
    pub fn threads(&self) -> usize {
        std::fs::read_dir(format!("/proc/{}/task", self.child.id()))
            .unwrap()
            .count()
    }

    /// Resident memory of the process now (bytes).
    pub fn rss_bytes(&self) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id())).unwrap();
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .unwrap_or(0)
            * 1024
    }

    /// Send SIGTERM.
    pub fn terminate(&self) {
        // SAFETY: kill sends a signal to our own child.
        unsafe {
            libc::kill(self.child.id() as i32, libc::SIGTERM);
        }
    }

    /// SIGTERM, and wait for the process to exit (its graceful shutdown).
    pub fn stop(mut self) {
        self.terminate();
        let _ = self.child.wait();
    }
}

/// The effective user id of the test (0: root).
pub fn euid() -> u32 {
    // SAFETY: geteuid reads the process's effective user id.
    unsafe { libc::geteuid() }
}

/// Poll `GET path` on `base` until it answers `status`, for at most `within`; the last
/// answer's body.
pub async fn wait_for_status(
    base: &str,
    path: &str,
    status: u16,
    within: std::time::Duration,
) -> Result<Value, (u16, Value)> {
    let start = std::time::Instant::now();
    loop {
        let res = client().get(format!("{base}{path}")).send().await.unwrap();
        let got = res.status().as_u16();
        let body: Value = serde_json::from_str(&res.text().await.unwrap()).unwrap_or_default();
        if got == status {
            return Ok(body);
        }
        if start.elapsed() > within {
            return Err((got, body));
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// JSON calls to one base URL, with a bearer token or none.
pub struct Http {
    pub base: String,
    pub token: Option<String>,
}

impl Http {
    pub async fn send(
        &self,
        method: reqwest::Method,
        path: &str,
        body: Option<Value>,
    ) -> (u16, Value, reqwest::header::HeaderMap) {
        let mut r = client().request(method, format!("{}{path}", self.base));
        if let Some(t) = &self.token {
            r = r.bearer_auth(t);
        }
        if let Some(b) = body {
            r = r
                .header("content-type", "application/json")
                .body(b.to_string());
        }
        let res = r.send().await.unwrap();
        let (status, headers) = (res.status().as_u16(), res.headers().clone());
        let text = res.text().await.unwrap();
        (
            status,
            serde_json::from_str(&text).unwrap_or(Value::String(text)),
            headers,
        )
    }
    pub async fn get(&self, path: &str) -> (u16, Value) {
        let (s, v, _) = self.send(reqwest::Method::GET, path, None).await;
        (s, v)
    }
    pub async fn put(&self, path: &str, body: Value) -> (u16, Value) {
        let (s, v, _) = self.send(reqwest::Method::PUT, path, Some(body)).await;
        (s, v)
    }
    pub async fn post(&self, path: &str, body: Value) -> (u16, Value, reqwest::header::HeaderMap) {
        self.send(reqwest::Method::POST, path, Some(body)).await
    }
    pub async fn delete(&self, path: &str) -> (u16, Value) {
        let (s, v, _) = self.send(reqwest::Method::DELETE, path, None).await;
        (s, v)
    }
}

/// The `hexguard` binary run with `args` in the repository's folder, to its end.
pub fn hexguard(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_hexguard"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

pub fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The events of a server-sent event stream's whole body: (event name, data) each.
pub fn sse_events(body: &str) -> Vec<(&str, &str)> {
    body.split("\n\n")
        .filter_map(|e| {
            let name = e.lines().find_map(|l| l.strip_prefix("event: "))?;
            let data = e.lines().find_map(|l| l.strip_prefix("data: "))?;
            Some((name, data))
        })
        .collect()
}

/// A console export of heave alone: `seconds` at 100 Hz, a 0.3 Hz sine of `amplitude_m`
/// eased in over 1 s, quantised to 0.1 mm.
pub fn heave_export(amplitude_m: f64, seconds: usize) -> String {
    let mut s = String::from("t,heave\n");
    for i in 0..=seconds * 100 {
        let t = i as f64 * 0.01;
        let e = t.min(1.0);
        let ease = e * e * e * (10.0 - 15.0 * e + 6.0 * e * e);
        let z = amplitude_m * ease * (std::f64::consts::PI * 0.6 * t).sin();
        s.push_str(&format!("{t:.2},{:.4}\n", (z * 1e4).round() / 1e4));
    }
    s
}

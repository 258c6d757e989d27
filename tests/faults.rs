//! Storage faults, made for real, against the real server: a full disk (a small tmpfs), a
//! read-only database file, a removed database folder, a PostgreSQL server stopped and
//! started. In each, every acknowledged record (200 with a `record_id`), registration
//! (201), job (202) and screening or rerun of one (202, its files with it) is in the
//! database after a restart, nothing refused is (records and revisions), writes are
//! refused at once with 503 `storage-unavailable`, checks that record nothing go on, and
//! `/readyz` says what is wrong; once the fault is gone, writes succeed again without a
//! restart.
//!
//! The tmpfs needs the right to mount (root); the PostgreSQL test a cluster of its own,
//! started with `.ci/postgres`. Each runs when it can; with `HEXGUARD_TEST_FAULTS=1`
//! (`.ci/run` sets it) each must run, and one that cannot is a failure; otherwise a test
//! that cannot run says why it skipped.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{Http, Process, Server, wait_for_status};
use hexguard::service::api::ServiceConfig;
use serde_json::{Value, json};

fn required() -> bool {
    std::env::var("HEXGUARD_TEST_FAULTS").is_ok_and(|v| v == "1")
}

/// Say why a test does not run, or fail when it must.
fn skip(test: &str, why: &str) {
    assert!(
        !required(),
        "HEXGUARD_TEST_FAULTS=1 but {test} cannot run: {why}"
    );
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: {why} (HEXGUARD_TEST_FAULTS=1 makes it a failure)"
    );
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hexguard-{tag}-{}", uuid_like()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn uuid_like() -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    format!("{}-{t}", std::process::id())
}

/// A tmpfs of `bytes` mounted for the test, unmounted when dropped.
struct Tmpfs {
    path: PathBuf,
}

impl Tmpfs {
    fn mount(bytes: usize) -> Result<Tmpfs, String> {
        let path = temp_dir("tmpfs");
        let out = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs"])
            .arg(&path)
            .output()
            .map_err(|e| format!("mount cannot be run: {e}"))?;
        if !out.status.success() {
            let _ = std::fs::remove_dir(&path);
            return Err(format!(
                "mount -t tmpfs failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        Ok(Tmpfs { path })
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg("-l")
            .arg(&self.path)
            .status();
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Fill the file system of `dir` until `leave` bytes are free (or less).
fn fill(dir: &Path, name: &str, leave: u64) {
    let free = free_bytes(dir);
    let mut f = std::fs::File::create(dir.join(name)).unwrap();
    let chunk = vec![0u8; 4096];
    let mut left = free.saturating_sub(leave);
    while left > 0 {
        let n = left.min(chunk.len() as u64) as usize;
        if f.write_all(&chunk[..n]).is_err() {
            break;
        }
        left -= n as u64;
    }
    let _ = f.sync_all();
}

fn free_bytes(dir: &Path) -> u64 {
    let c = std::ffi::CString::new(dir.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: statvfs fills the struct it is given from a NUL-terminated path.
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::statvfs(c.as_ptr(), &mut s) }, 0);
    s.f_bavail * s.f_frsize
}

/// A small recorded check (1001 samples) whose report is some tens of kB.
fn recorded_check(i: usize) -> Value {
    json!({
        "platform": "hexapod-6x3",
        "record": true,
        "trajectory": {"continues_motion": true, "analytic": {"duration_s": 1, "sample_rate_hz": 1000,
            "heave": {"sinusoids": [{"amplitude": 0.01 + 0.0001 * i as f64, "omega_rad_s": 1.0}]}}}
    })
}

fn unrecorded_check() -> Value {
    let mut c = recorded_check(0);
    c["record"] = json!(false);
    c
}

/// The flight simulator with leg 1's speed limit `speed_m_s`: a new revision per speed.
fn platform(speed_m_s: f64) -> Value {
    let p = hexguard::model::presets::get("flight-simulator").unwrap();
    let mut v = serde_json::to_value(&p.description).unwrap();
    v["legs"][0]["max_speed_m_s"] = json!(speed_m_s);
    v
}

/// What the callers were told, to hold against what the database has after a restart.
#[derive(Default)]
struct Acknowledged {
    records: BTreeSet<String>,
    jobs: BTreeSet<String>,
    revisions: BTreeSet<i64>,
    /// Screenings and reruns, with the number of files each was acknowledged with.
    screenings: BTreeMap<String, usize>,
    refused: usize,
}

impl Acknowledged {
    /// A recorded check: 200 with its record id, or 503 storage-unavailable.
    async fn check(&mut self, h: &Http, i: usize) -> u16 {
        let started = Instant::now();
        let (status, body, _) = h.post("/v1/check", recorded_check(i)).await;
        match status {
            200 => {
                let id = body["record_id"].as_str().expect("a record id").to_string();
                self.records.insert(id);
            }
            503 => self.refused(&body, started),
            s => panic!("a recorded check answered {s}: {body}"),
        }
        status
    }

    /// A job: 202 with its id, or 503; never a 429 from a count that sees lost rows.
    async fn job(&mut self, h: &Http) -> u16 {
        let started = Instant::now();
        let (status, body, _) = h.post("/v1/checks", unrecorded_check()).await;
        match status {
            202 => {
                self.jobs.insert(body["id"].as_str().unwrap().to_string());
            }
            503 => self.refused(&body, started),
            s => panic!("a job submission answered {s}: {body}"),
        }
        status
    }

    /// A registration of `rig` with leg 1 at `speed_m_s`: 201 (or 200, the same as the
    /// latest), or 503.
    async fn register(&mut self, h: &Http, speed_m_s: f64) -> u16 {
        let started = Instant::now();
        let (status, body) = h.put("/v1/platforms/rig", platform(speed_m_s)).await;
        match status {
            200 | 201 => {
                self.revisions.insert(body["revision"].as_i64().unwrap());
            }
            503 => self.refused(&body, started),
            s => panic!("a registration answered {s}: {body}"),
        }
        status
    }

    /// A screening of one unrecorded check: 202 with its id, or 503.
    async fn screening(&mut self, h: &Http) -> u16 {
        self.screening_of(h, json!([unrecorded_check()])).await
    }

    /// A screening of `checks` (a JSON list): 202 with its id, or 503.
    async fn screening_of(&mut self, h: &Http, checks: Value) -> u16 {
        let started = Instant::now();
        let body = json!({ "checks": checks });
        let (status, body, _) = h.post("/v1/screenings", body).await;
        self.screened(status, &body, started);
        status
    }

    /// A recorded job (202), run to its end: its record's id.
    async fn recorded_job(&mut self, h: &Http, i: usize) -> String {
        let (status, body, _) = h.post("/v1/checks", recorded_check(i)).await;
        assert_eq!(status, 202, "{body}");
        let job = body["id"].as_str().unwrap().to_string();
        self.jobs.insert(job.clone());
        let end = Instant::now() + Duration::from_secs(60);
        let record = loop {
            let (_, j) = h.get(&format!("/v1/checks/{job}")).await;
            if let Some(id) = j["report"]["record_id"].as_str() {
                break id.to_string();
            }
            assert!(Instant::now() < end, "the recorded job ends: {j}");
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        self.records.insert(record.clone());
        record
    }

    /// Screening `id` run again in one call (its new screening is committed as a whole):
    /// 202 with the new id, or 503.
    async fn rerun(&mut self, h: &Http, id: &str) -> u16 {
        let started = Instant::now();
        let path = format!("/v1/screenings/{id}/rerun");
        let (status, body, _) = h.send(reqwest::Method::POST, &path, None).await;
        self.screened(status, &body, started);
        status
    }

    fn screened(&mut self, status: u16, body: &Value, started: Instant) {
        match status {
            202 => {
                let id = body["id"].as_str().expect("a screening id").to_string();
                let files = body["files"].as_array().expect("its files").len();
                self.screenings.insert(id, files);
            }
            503 => self.refused(body, started),
            s => panic!("a screening answered {s}: {body}"),
        }
    }

    /// Any one acknowledged screening.
    fn a_screening(&self) -> String {
        self.screenings.keys().next().expect("a screening").clone()
    }

    fn refused(&mut self, body: &Value, started: Instant) {
        assert_eq!(
            body["type"], "https://hexguard.dev/problems/storage-unavailable",
            "{body}"
        );
        assert!(
            body["detail"]
                .as_str()
                .unwrap()
                .contains("nothing was stored"),
            "{body}"
        );
        // At once: not after a lock wait or the pool's timeout.
        assert!(
            started.elapsed() < Duration::from_secs(4),
            "{:?}",
            started.elapsed()
        );
        self.refused += 1;
    }

    /// Everything acknowledged is there, and no other record.
    async fn assert_stored(&self, h: &Http) {
        let (status, page) = h.get("/v1/checks?limit=500").await;
        assert_eq!(status, 200, "{page}");
        let stored: BTreeSet<String> = page["records"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["id"].as_str().unwrap().to_string())
            .collect();
        assert_eq!(
            stored, self.records,
            "the records are exactly the acknowledged ones"
        );
        for id in &self.jobs {
            let (status, job) = h.get(&format!("/v1/checks/{id}")).await;
            assert_eq!(status, 200, "acknowledged job {id} is stored: {job}");
        }
        for (id, files) in &self.screenings {
            let (status, sc) = h.get(&format!("/v1/screenings/{id}")).await;
            assert_eq!(status, 200, "acknowledged screening {id} is stored: {sc}");
            let stored = sc["files"].as_array().map_or(0, Vec::len);
            assert_eq!(stored, *files, "screening {id} has all its files: {sc}");
        }
        let (status, revs) = h.get("/v1/platforms/rig/revisions").await;
        let stored: BTreeSet<i64> = if status == 200 {
            revs["revisions"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r["revision"].as_i64().unwrap())
                .collect()
        } else {
            BTreeSet::new()
        };
        assert_eq!(
            stored, self.revisions,
            "the revisions are the acknowledged ones"
        );
    }
}

fn http(base: &str) -> Http {
    Http {
        base: base.to_string(),
        token: None,
    }
}

/// Screening `id` once it is no longer running.
async fn until_final(h: &Http, id: &str) {
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let (status, s) = h.get(&format!("/v1/screenings/{id}")).await;
        assert_eq!(status, 200, "{s}");
        if s["state"] != "running" {
            return;
        }
        assert!(Instant::now() < end, "the screening ends: {s}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn readiness_fault(base: &str) -> Value {
    let body = wait_for_status(base, "/readyz", 503, Duration::from_secs(5))
        .await
        .unwrap_or_else(|(s, b)| panic!("/readyz stayed {s}: {b}"));
    assert_eq!(body["status"], "storage_unavailable", "{body}");
    assert_eq!(body["storage"]["available"], false, "{body}");
    body["storage"]["fault"].clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_loses_no_acknowledged_write_and_recovers_by_itself() {
    const TEST: &str = "a_full_disk_loses_no_acknowledged_write_and_recovers_by_itself";
    let fs = match Tmpfs::mount(2 << 20) {
        Ok(fs) => fs,
        Err(why) => return skip(TEST, &why),
    };
    let config = ServiceConfig {
        database: Some(format!("sqlite://{}/x.db", fs.path.display())),
        ..Default::default()
    };
    let mut server = Server::start(config.clone()).await;
    let h = http(&server.base);
    let mut acked = Acknowledged::default();
    assert_eq!(acked.register(&h, 0.5).await, 201);
    assert_eq!(acked.screening(&h).await, 202);
    let first = acked.a_screening();
    fill(&fs.path, "filler", 256 << 10);
    // Records and jobs (which the runner claims, heartbeats and finishes meanwhile) until
    // the disk is full; then more of both on the full disk.
    let mut i = 0;
    while acked.refused < 10 {
        i += 1;
        assert!(i < 500, "the disk never filled");
        acked.check(&h, i).await;
        acked.job(&h).await;
        acked.screening(&h).await;
        acked.rerun(&h, &first).await;
    }
    fill(&fs.path, "filler-2", 0);
    for _ in 0..10 {
        i += 1;
        acked.check(&h, i).await;
        acked.job(&h).await;
        acked.screening(&h).await;
        acked.rerun(&h, &first).await;
    }
    acked.register(&h, 0.51).await;
    assert_eq!(readiness_fault(&server.base).await, "full");
    let (status, report, _) = h.post("/v1/check", unrecorded_check()).await;
    assert_eq!(
        status, 200,
        "a check that records nothing still runs: {report}"
    );
    acked.assert_stored(&h).await;

    // Space comes back: ready again, and writes succeed without a restart.
    std::fs::remove_file(fs.path.join("filler")).unwrap();
    std::fs::remove_file(fs.path.join("filler-2")).unwrap();
    wait_for_status(&server.base, "/readyz", 200, Duration::from_secs(10))
        .await
        .unwrap_or_else(|(s, b)| panic!("not ready after the space came back: {s} {b}"));
    assert_eq!(acked.check(&h, i + 1).await, 200);
    assert_eq!(acked.job(&h).await, 202);
    assert_eq!(acked.register(&h, 0.52).await, 201);
    assert_eq!(acked.screening(&h).await, 202);
    assert_eq!(acked.rerun(&h, &first).await, 202);
    acked.assert_stored(&h).await;

    server.shutdown();
    server.handle.await.unwrap().unwrap();
    let again = Server::start(config).await;
    acked.assert_stored(&http(&again.base)).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_removed_database_folder_refuses_writes_at_once() {
    let dir = temp_dir("vanish");
    let server = Server::start(ServiceConfig {
        database: Some(format!("sqlite://{}/x.db", dir.display())),
        ..Default::default()
    })
    .await;
    let h = http(&server.base);
    let mut acked = Acknowledged::default();
    assert_eq!(acked.check(&h, 0).await, 200);
    assert_eq!(acked.screening(&h).await, 202);
    let first = acked.a_screening();
    std::fs::remove_dir_all(&dir).unwrap();
    // SQLite would write on into the unlinked file, to be lost at the next start.
    assert_eq!(acked.check(&h, 1).await, 503);
    assert_eq!(acked.job(&h).await, 503);
    assert_eq!(acked.register(&h, 0.5).await, 503);
    assert_eq!(acked.screening(&h).await, 503);
    assert_eq!(acked.rerun(&h, &first).await, 503);
    let (_, body, _) = h.post("/v1/check", recorded_check(2)).await;
    assert!(
        body["detail"]
            .as_str()
            .unwrap()
            .contains("no longer at its path"),
        "{body}"
    );
    assert_eq!(readiness_fault(&server.base).await, "vanished");
    let (status, _, _) = h.post("/v1/check", unrecorded_check()).await;
    assert_eq!(status, 200);
}

/// The user the read-only test's server runs as: `nobody` under root (whom file modes do
/// not bind), else the test's own.
fn unprivileged() -> Option<u32> {
    (common::euid() == 0).then_some(65534)
}

fn chmod_all(dir: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.file_name().unwrap().to_string_lossy().starts_with("x.db") {
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(mode)).unwrap();
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_read_only_database_refuses_writes_and_recovers_when_writable() {
    use std::os::unix::fs::PermissionsExt;
    let dir = temp_dir("readonly");
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o777)).unwrap();
    let url = format!("sqlite://{}/x.db", dir.display());
    let args = ["--database", url.as_str()];
    let mut acked = Acknowledged::default();
    let first = Process::start_as(&args, unprivileged());
    let h = http(&first.base);
    assert_eq!(acked.check(&h, 0).await, 200);
    assert_eq!(acked.screening(&h).await, 202);
    let screened = acked.a_screening();
    until_final(&h, &screened).await;
    first.stop();

    chmod_all(&dir, 0o444);
    let p = Process::start_as(&args, unprivileged());
    let h = http(&p.base);
    acked.assert_stored(&h).await;
    assert_eq!(acked.check(&h, 1).await, 503);
    assert_eq!(acked.job(&h).await, 503);
    assert_eq!(acked.register(&h, 0.5).await, 503);
    assert_eq!(acked.screening(&h).await, 503);
    assert_eq!(acked.rerun(&h, &screened).await, 503);
    assert_eq!(readiness_fault(&p.base).await, "read_only");
    let (status, _, _) = h.post("/v1/check", unrecorded_check()).await;
    assert_eq!(status, 200);

    chmod_all(&dir, 0o666);
    wait_for_status(&p.base, "/readyz", 200, Duration::from_secs(10))
        .await
        .unwrap_or_else(|(s, b)| panic!("not ready once writable: {s} {b}"));
    assert_eq!(acked.check(&h, 2).await, 200);
    assert_eq!(acked.register(&h, 0.5).await, 201);
    assert_eq!(acked.rerun(&h, &screened).await, 202);
    p.stop();
    let last = Process::start_as(&args, unprivileged());
    acked.assert_stored(&http(&last.base)).await;
    drop(last);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A PostgreSQL cluster of this test's own (the other tests share CI's), by `.ci/postgres`.
struct Cluster {
    env: [(&'static str, String); 2],
}

impl Cluster {
    fn script(&self, verb: &str) -> Result<String, String> {
        let out = std::process::Command::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.ci/postgres"))
            .arg(verb)
            .envs(self.env.iter().map(|(k, v)| (*k, v.as_str())))
            .output()
            .map_err(|e| format!(".ci/postgres cannot be run: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                ".ci/postgres {verb} failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self.script("stop");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stopped_postgresql_refuses_writes_and_recovers_when_started() {
    const TEST: &str = "a_stopped_postgresql_refuses_writes_and_recovers_when_started";
    if !required() || std::env::var("HEXGUARD_TEST_POSTGRES").is_err() {
        return skip(
            TEST,
            "it starts and stops a PostgreSQL cluster of its own: set HEXGUARD_TEST_FAULTS=1 \
             and HEXGUARD_TEST_POSTGRES (PostgreSQL installed; .ci/run does)",
        );
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let cluster = Cluster {
        env: [
            ("HEXGUARD_PG_PORT", port.to_string()),
            (
                "HEXGUARD_PG_DATA",
                format!("/tmp/hexguard-faults-pg-{port}"),
            ),
        ],
    };
    let url = cluster
        .script("start")
        .expect("a cluster of the test's own");
    let server = Server::start(ServiceConfig {
        database: Some(url),
        ..Default::default()
    })
    .await;
    let h = http(&server.base);
    let mut acked = Acknowledged::default();
    assert_eq!(acked.check(&h, 0).await, 200);
    assert_eq!(acked.register(&h, 0.5).await, 201);
    assert_eq!(acked.screening(&h).await, 202);
    let first = acked.a_screening();
    let record = acked.recorded_job(&h, 5).await;
    let again = json!([{ "from_record": record }]);

    cluster.script("halt").unwrap();
    for i in 1..4 {
        assert_eq!(acked.check(&h, i).await, 503);
    }
    assert_eq!(acked.job(&h).await, 503);
    assert_eq!(acked.screening(&h).await, 503);
    assert_eq!(acked.rerun(&h, &first).await, 503);
    // It reads the record first: refused at once too, not after the pool's wait.
    assert_eq!(acked.screening_of(&h, again).await, 503);
    assert_eq!(readiness_fault(&server.base).await, "unreachable");
    let (status, _, _) = h.post("/v1/check", unrecorded_check()).await;
    assert_eq!(status, 200, "a check that records nothing still runs");

    cluster.script("start").unwrap();
    wait_for_status(&server.base, "/readyz", 200, Duration::from_secs(15))
        .await
        .unwrap_or_else(|(s, b)| panic!("not ready after the server came back: {s} {b}"));
    assert_eq!(acked.check(&h, 4).await, 200);
    assert_eq!(acked.job(&h).await, 202);
    assert_eq!(acked.rerun(&h, &first).await, 202);
    acked.assert_stored(&h).await;
}

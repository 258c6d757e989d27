//! The store on SQLite always, and on PostgreSQL when `HEXGUARD_TEST_POSTGRES` names a
//! server (CI sets it; without it those runs say why they skip).

use super::*;

/// A fresh SQLite file in a temporary folder.
async fn sqlite() -> (Store, tempdir::Dir) {
    let dir = tempdir::Dir::new();
    let url = format!("sqlite://{}", dir.path.join("t.db").display());
    (Store::open(&url, 4).await.unwrap(), dir)
}

/// A fresh PostgreSQL database, or None with the reason printed.
pub(crate) async fn postgres() -> Option<Store> {
    let Ok(base) = std::env::var("HEXGUARD_TEST_POSTGRES") else {
        // Straight to the terminal: the test harness would hide an eprintln! of a passing test.
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED on PostgreSQL: set HEXGUARD_TEST_POSTGRES=postgres://... to run it"
        );
        return None;
    };
    let admin = Store::open(&base, 1)
        .await
        .expect("HEXGUARD_TEST_POSTGRES reachable");
    let db = format!("t{}", uuid::Uuid::new_v4().simple());
    sqlx::query(&format!("CREATE DATABASE {db}"))
        .execute(admin.pool())
        .await
        .unwrap();
    let (head, _) = base.rsplit_once('/').expect("a database in the URL");
    Some(Store::open(&format!("{head}/{db}"), 8).await.unwrap())
}

mod tempdir {
    pub struct Dir {
        pub path: std::path::PathBuf,
    }
    impl Dir {
        pub fn new() -> Dir {
            let path = std::env::temp_dir().join(format!("hexguard-{}", uuid::Uuid::new_v4()));
            std::fs::create_dir_all(&path).unwrap();
            Dir { path }
        }
    }
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

async fn registry_revisions(s: &Store) {
    let (r1, new) = s
        .put(Kind::Platform, "rig", "{\"a\":1}", "h1", Some("ops"))
        .await
        .unwrap();
    assert_eq!((r1.revision, new), (1, true));
    let (again, new) = s
        .put(Kind::Platform, "rig", "{\"a\":1}", "h1", None)
        .await
        .unwrap();
    assert_eq!(
        (again.revision, new),
        (1, false),
        "identical: the existing revision"
    );
    let (r2, _) = s
        .put(Kind::Platform, "rig", "{\"a\":2}", "h2", None)
        .await
        .unwrap();
    assert_eq!(r2.revision, 2);
    assert_eq!(
        s.get(Kind::Platform, "rig", None)
            .await
            .unwrap()
            .unwrap()
            .revision
            .revision,
        2
    );
    let old = s
        .get(Kind::Platform, "rig", Some(1))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(
        (old.description.as_str(), old.revision.created_by.as_deref()),
        ("{\"a\":1}", Some("ops"))
    );
    assert!(
        s.get(Kind::Payload, "rig", None).await.unwrap().is_none(),
        "kinds apart"
    );
    assert!(s.retire(Kind::Platform, "rig").await.unwrap());
    assert!(
        s.get(Kind::Platform, "rig", None).await.unwrap().is_none(),
        "retired"
    );
    assert!(
        s.get(Kind::Platform, "rig", Some(2))
            .await
            .unwrap()
            .is_some(),
        "still readable"
    );
    let (revs, retired) = s.revisions(Kind::Platform, "rig").await.unwrap();
    assert_eq!((revs.len(), retired), (2, true));
    assert!(!s.retire(Kind::Platform, "nothing").await.unwrap());
}

/// 50 concurrent registrations of one name: revisions 1..50, none lost or doubled.
async fn concurrent_puts(s: &Store) {
    let tasks: Vec<_> = (0..50)
        .map(|i| {
            let s = s.clone();
            tokio::spawn(async move {
                let d = format!("{{\"i\":{i}}}");
                s.put(Kind::Platform, "busy", &d, &sha256_hex(d.as_bytes()), None)
                    .await
                    .unwrap()
                    .0
                    .revision
            })
        })
        .collect();
    let mut got = Vec::new();
    for t in tasks {
        got.push(t.await.unwrap());
    }
    got.sort();
    assert_eq!(got, (1..=50).collect::<Vec<i64>>());
}

fn record(platform: &str, verdict: &str) -> Record {
    Record {
        summary: RecordSummary {
            id: String::new(),
            created_at: String::new(),
            requester: Some("console".into()),
            platform: platform.into(),
            platform_revision: Some(0),
            platform_sha256: "p".into(),
            payload: None,
            payload_revision: None,
            payload_sha256: None,
            trajectory_sha256: "t".into(),
            label: Some(format!("{platform} {verdict}")),
            file_name: None,
            duration_s: 60.0,
            verdict: verdict.into(),
            coverage: Some("certified".into()),
            summary: format!("{verdict}!"),
            violation_count: 0,
            job_id: None,
        },
        options: serde_json::json!({}),
        report: serde_json::json!({"verdict": verdict}),
    }
}

async fn records_and_pages(s: &Store) {
    for i in 0..7 {
        s.record(record(
            if i % 2 == 0 { "a" } else { "b" },
            if i < 3 { "fail" } else { "pass" },
        ))
        .await
        .unwrap();
    }
    let all = RecordFilter {
        limit: Some(3),
        ..RecordFilter::default()
    };
    let (p1, next) = s.records(&all).await.unwrap();
    assert_eq!(p1.len(), 3);
    let (p2, next2) = s
        .records(&RecordFilter {
            cursor: next,
            ..all.clone()
        })
        .await
        .unwrap();
    let (p3, end) = s
        .records(&RecordFilter {
            cursor: next2,
            ..all.clone()
        })
        .await
        .unwrap();
    assert_eq!((p2.len(), p3.len(), end), (3, 1, None));
    let mut ids: Vec<_> = p1
        .iter()
        .chain(&p2)
        .chain(&p3)
        .map(|r| r.id.clone())
        .collect();
    ids.dedup();
    assert_eq!(ids.len(), 7, "pages neither repeat nor skip");
    let a_fail = RecordFilter {
        platform: Some("a".into()),
        verdict: Some("fail".into()),
        since: Some("2000-01-01".into()),
        ..RecordFilter::default()
    };
    assert_eq!(s.records(&a_fail).await.unwrap().0.len(), 2);
    let one = s.get_record(&p1[0].id).await.unwrap().unwrap();
    assert_eq!(
        one.report["verdict"],
        serde_json::json!(one.summary.verdict)
    );
    let future = RecordFilter {
        since: Some("2999-01-01".into()),
        ..RecordFilter::default()
    };
    assert!(s.records(&future).await.unwrap().0.is_empty());
}

async fn jobs_lifecycle(s: &Store) {
    let new = |r: &str| NewJob {
        request: r.into(),
        record: true,
        requester: None,
    };
    let a = s.enqueue(new("{}"), 10).await.unwrap().unwrap();
    let b = s.enqueue(new("{}"), 10).await.unwrap().unwrap();
    assert!(
        s.enqueue(new("{}"), 2).await.unwrap().is_none(),
        "queue full"
    );
    let first = s.claim("r1").await.unwrap().unwrap();
    assert_eq!(
        (first.id.as_str(), first.state),
        (a.id.as_str(), JobState::Running)
    );
    assert!(s.heartbeat(&a.id, "r1", 5, 10).await.unwrap());
    assert!(!s.heartbeat(&a.id, "r2", 5, 10).await.unwrap(), "not r2's");
    let mut rec = record("a", "pass");
    rec.summary.id = uuid::Uuid::new_v4().to_string();
    rec.summary.created_at = now();
    rec.summary.job_id = Some(a.id.clone());
    assert!(
        s.finish(
            &a.id,
            "r1",
            Ok(Finished {
                report: "{\"verdict\":\"pass\"}".into(),
                record: Some(rec.clone()),
                basis: None,
            }),
            None
        )
        .await
        .unwrap()
    );
    assert_eq!(s.job(&a.id).await.unwrap().unwrap().state, JobState::Done);
    assert!(
        s.get_record(&rec.summary.id).await.unwrap().is_some(),
        "recorded with it"
    );
    // b: claimed by a replica that dies; recovered to the queue, claimed again.
    s.claim("dead").await.unwrap().unwrap();
    assert_eq!(
        s.recover("2000-01-01T00:00:00Z", 3).await.unwrap(),
        (0, 0),
        "fresh heartbeat"
    );
    assert_eq!(s.recover("2999-01-01T00:00:00Z", 3).await.unwrap(), (1, 0));
    let again = s.claim("r2").await.unwrap().unwrap();
    assert_eq!((again.id.as_str(), again.attempts), (b.id.as_str(), 2));
    assert_eq!(s.cancel(&b.id).await.unwrap(), Some(JobState::Cancelled));
    assert!(
        !s.finish(&b.id, "r2", Err("{}".into()), None).await.unwrap(),
        "cancelled stays so"
    );
    assert_eq!(s.cancel("none").await.unwrap(), None);
}

/// Sixty submissions at once against a limit of ten: exactly ten accepted (the count and
/// the insert are one serialised statement, not a read and a later write).
async fn the_job_limit_holds_under_concurrent_submissions(s: &Store) {
    let open = |s: &Store| {
        let s = s.clone();
        async move {
            s.job_counts()
                .await
                .unwrap()
                .iter()
                .filter(|(st, _)| !st.is_final())
                .map(|(_, n)| n)
                .sum::<i64>()
        }
    };
    let before = open(s).await;
    let limit = before as usize + 10;
    let tasks: Vec<_> = (0..60)
        .map(|_| {
            let s = s.clone();
            tokio::spawn(async move {
                let job = NewJob {
                    request: "{}".into(),
                    record: false,
                    requester: None,
                };
                s.enqueue(job, limit).await.unwrap().is_some()
            })
        })
        .collect();
    let mut accepted = 0;
    for t in tasks {
        accepted += usize::from(t.await.unwrap());
    }
    assert_eq!(accepted, 10);
    assert_eq!(open(s).await, before + 10);
}

/// A screening's jobs committed with it, claimed in the order sent, a refused file final
/// from the start, rows written at the finish, the rest cancelled together.
async fn screenings_lifecycle(s: &Store) {
    let file = |name: &str, ok: bool| NewScreeningFile {
        name: name.into(),
        work: if ok {
            FileWork::Check("{}".into())
        } else {
            FileWork::Refused {
                request: String::new(),
                problem: "{\"status\":422}".into(),
                row: "{\"refused\":true}".into(),
            }
        },
        record: false,
    };
    let files = vec![file("r0", true), file("bad", false), file("r1", true)];
    let sc = s
        .enqueue_screening(None, files.clone(), 100, None)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(s.screening(&sc.id).await.unwrap(), Some(sc.clone()));
    assert_eq!(sc.files, 3);
    let listed = s.screening_files(&sc.id).await.unwrap();
    let names: Vec<&str> = listed.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["r0", "bad", "r1"]);
    let states: Vec<JobState> = listed.iter().map(|f| f.state).collect();
    assert_eq!(
        states,
        [JobState::Queued, JobState::Failed, JobState::Queued]
    );
    assert_eq!(listed[1].outcome.as_deref(), Some("{\"refused\":true}"));
    assert!(
        s.enqueue_screening(None, files, 2, None)
            .await
            .unwrap()
            .is_none(),
        "two jobs are open: the queue is full"
    );
    let first = s.claim("r").await.unwrap().unwrap();
    assert_eq!(
        (first.name.as_deref(), first.screening_id.as_deref()),
        (Some("r0"), Some(sc.id.as_str()))
    );
    let row = Some("{\"status\":\"pass\"}".to_string());
    assert!(
        s.finish(&first.id, "r", Ok(done("b1")), row.clone())
            .await
            .unwrap()
    );
    assert_eq!(s.cancel_screening(&sc.id).await.unwrap(), 1);
    let listed = s.screening_files(&sc.id).await.unwrap();
    assert_eq!(
        (listed[0].state, &listed[0].outcome),
        (JobState::Done, &row)
    );
    assert_eq!(listed[2].state, JobState::Cancelled);
    assert!(s.screening("nope").await.unwrap().is_none());
    screening_rerun(s, &sc, &row).await;
}

fn done(basis: &str) -> Finished {
    Finished {
        report: "{\"verdict\":\"pass\"}".into(),
        record: None,
        basis: Some(basis.into()),
    }
}

/// A rerun of `old` (r0 done with basis b1, bad refused, r1 cancelled): a reused file is
/// done from the start with its result and basis; one whose job is not done is queued.
async fn screening_rerun(s: &Store, old: &Screening, row: &Option<String>) {
    let (_, sources) = s.rerun_basis(&old.id).await.unwrap().unwrap();
    assert_eq!(
        (sources[0].basis.as_deref(), sources[0].state),
        (Some("b1"), JobState::Done)
    );
    assert_eq!(sources[1].request, "", "refused unread");
    let reuse = |f: &RerunSource| NewScreeningFile {
        name: f.name.clone(),
        work: FileWork::Reused {
            from: f.job_id.clone(),
            request: f.request.clone(),
        },
        record: false,
    };
    let files = vec![reuse(&sources[0]), reuse(&sources[2])];
    let again = s
        .enqueue_screening(None, files, 100, Some(old.id.clone()))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(
        s.screening(&again.id).await.unwrap().unwrap().rerun_of,
        Some(old.id.clone())
    );
    let listed = s.screening_files(&again.id).await.unwrap();
    assert_eq!(
        (
            listed[0].state,
            &listed[0].outcome,
            listed[0].reused_from.as_deref()
        ),
        (JobState::Done, row, Some(sources[0].job_id.as_str()))
    );
    let job = s.job(&listed[0].job_id).await.unwrap().unwrap();
    assert_eq!(job.result.as_deref(), Some("{\"verdict\":\"pass\"}"));
    assert_eq!(
        (listed[1].state, listed[1].reused_from.as_deref()),
        (JobState::Queued, None),
        "its old job was cancelled: checked again"
    );
    let (_, next) = s.rerun_basis(&again.id).await.unwrap().unwrap();
    assert_eq!(next[0].basis.as_deref(), Some("b1"), "reusable again");
    s.cancel_screening(&again.id).await.unwrap();
}

async fn everything(s: &Store) {
    screenings_lifecycle(s).await;
    registry_revisions(s).await;
    concurrent_puts(s).await;
    records_and_pages(s).await;
    jobs_lifecycle(s).await;
    the_job_limit_holds_under_concurrent_submissions(s).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn on_sqlite() {
    let (s, _dir) = sqlite().await;
    everything(&s).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn on_postgres() {
    if let Some(s) = postgres().await {
        everything(&s).await;
    }
}

#[tokio::test]
async fn bad_databases_are_clear_errors() {
    let e = Store::open("mysql://x", 1).await.unwrap_err();
    assert!(e.to_string().contains("neither sqlite"), "{e}");
    let dir = tempdir::Dir::new();
    let junk = dir.path.join("junk.db");
    std::fs::write(
        &junk,
        b"this is not a database, it is a text file of some length......",
    )
    .unwrap();
    let e = Store::open(&format!("sqlite://{}", junk.display()), 1)
        .await
        .unwrap_err();
    assert!(e.to_string().contains("storage unavailable"), "{e}");
    let e = Store::open("postgres://nobody@127.0.0.1:1/none", 1)
        .await
        .unwrap_err();
    assert!(e.to_string().contains("cannot open the database"), "{e}");
}

/// An in-memory database lives in its one connection: the pool never retires it for age or
/// idleness (a replacement would be an empty database, as a service idle for ten minutes
/// once found); a file's connections are retired as usual.
#[tokio::test]
async fn the_memory_database_keeps_its_connection() {
    let memory = Store::open("sqlite::memory:", 4).await.unwrap();
    let o = memory.pool().options();
    assert_eq!(
        (
            o.get_max_connections(),
            o.get_idle_timeout(),
            o.get_max_lifetime()
        ),
        (1, None, None)
    );
    let (file, _dir) = sqlite().await;
    assert!(file.pool().options().get_idle_timeout().is_some());
}

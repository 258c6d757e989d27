//! Progress on stderr for the CLI's long calls: a bar that appears after about a second,
//! only when stderr is a terminal (scripts and pipes see nothing).

use std::io::IsTerminal;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use hexguard::ground::budget::{Budget, Progress};
use indicatif::{ProgressBar, ProgressStyle};

/// Work shorter than this shows no bar.
const QUIET_FOR: Duration = Duration::from_secs(1);
const TICK: Duration = Duration::from_millis(100);

/// A budget that counts progress, and the thread that shows it until dropped.
pub struct Shown {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// An unlimited budget whose progress shows as `label` on a terminal.
pub fn budget(label: &'static str) -> (Budget, Shown) {
    let progress = Arc::new(Progress::default());
    let stop = Arc::new(AtomicBool::new(false));
    let thread = std::io::stderr().is_terminal().then(|| {
        let (progress, stop) = (progress.clone(), stop.clone());
        std::thread::spawn(move || show(label, &progress, &stop))
    });
    (
        Budget::unlimited().with_progress(progress),
        Shown { stop, thread },
    )
}

fn show(label: &'static str, progress: &Progress, stop: &AtomicBool) {
    let start = Instant::now();
    while start.elapsed() < QUIET_FOR {
        if stop.load(Ordering::Relaxed) {
            return;
        }
        std::thread::sleep(TICK);
    }
    let bar = ProgressBar::new(0).with_message(label);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {pos}/{len} ({eta} left)")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    while !stop.load(Ordering::Relaxed) {
        let (done, total) = progress.get();
        bar.set_length(total);
        bar.set_position(done.min(total));
        std::thread::sleep(TICK);
    }
    bar.finish_and_clear();
}

impl Drop for Shown {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

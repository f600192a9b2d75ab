//! Points on every core, rows in order. Each thread takes the next point
//! index and runs it with its own cache; the caller's thread puts the rows
//! back in order and hands them on as soon as the next one is there. A thread
//! never runs more than `WINDOW` points ahead of the rows handed on, so the
//! rows waiting in memory stay bounded however many points there are.
//!
//! A point's row depends on its scenario only (each thread's cache holds a
//! design built from the same texts), so the rows are the same to the bit
//! whatever the number of threads.

use super::{Cache, Row, Sweep};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Condvar, Mutex};

/// Most rows finished ahead of the next one handed on.
const WINDOW: u64 = 4096;
/// Points a thread takes at once.
const BATCH: u64 = 8;

/// What the caller learns as rows arrive: rows handed on and the total.
pub trait Progress {
    fn update(&mut self, done: u64, total: u64);
}

impl Progress for () {
    fn update(&mut self, _: u64, _: u64) {}
}

/// Runs the points `range` (all: `0..sweep.points()`) on `threads` threads
/// and hands the rows to `emit` in order. Stops early when `stop` is set or
/// `emit` returns false: the rows handed on are then a prefix of the range's.
/// Returns how many were.
pub fn run_parallel(
    sweep: &Sweep,
    range: std::ops::Range<u64>,
    threads: usize,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
    mut emit: impl FnMut(Row) -> bool,
) -> u64 {
    let (first, end) = (range.start, range.end.min(sweep.points()));
    let total = end.saturating_sub(first);
    let threads = threads.clamp(1, 256) as u64;
    let next = AtomicU64::new(first);
    // The index of the next row to hand on, which bounds how far threads run ahead.
    let written = Mutex::new(first);
    let moved = Condvar::new();
    let quit = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<Vec<Row>>();
    let mut handed = first;
    std::thread::scope(|scope| {
        for _ in 0..threads.min(total.max(1)) {
            let tx = tx.clone();
            let (next, written, moved, quit) = (&next, &written, &moved, &quit);
            scope.spawn(move || {
                let mut cache = Cache::default();
                loop {
                    if quit.load(Ordering::Relaxed) || stop.load(Ordering::Relaxed) {
                        return;
                    }
                    // A few points at a time: one wake-up of the receiver per batch.
                    let i = next.fetch_add(BATCH, Ordering::Relaxed);
                    if i >= end {
                        return;
                    }
                    {
                        let mut w = written.lock().unwrap_or_else(|p| p.into_inner());
                        while i >= *w + WINDOW && !quit.load(Ordering::Relaxed) && !stop.load(Ordering::Relaxed) {
                            w = moved.wait(w).unwrap_or_else(|p| p.into_inner());
                        }
                    }
                    let mut rows = Vec::with_capacity(BATCH as usize);
                    for j in i..(i + BATCH).min(end) {
                        rows.push(sweep.run_point(j, &mut cache));
                        if stop.load(Ordering::Relaxed) {
                            break;
                        }
                    }
                    if tx.send(rows).is_err() {
                        return;
                    }
                }
            });
        }
        drop(tx);
        let mut pending: BTreeMap<u64, Row> = BTreeMap::new();
        let mut open = true;
        // Poll so that an interrupt is seen while a long point runs.
        loop {
            match rx.recv_timeout(std::time::Duration::from_millis(50)) {
                Ok(rows) => {
                    for row in rows {
                        pending.insert(row.index, row);
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            // On an interrupt the threads finish the points they hold, and
            // the rows that continue the prefix are still handed on.
            if stop.load(Ordering::Relaxed) {
                moved.notify_all();
            }
            while open {
                let Some(row) = pending.remove(&handed) else { break };
                if !emit(row) {
                    open = false;
                    break;
                }
                handed += 1;
                *written.lock().unwrap_or_else(|p| p.into_inner()) = handed;
                moved.notify_all();
            }
            progress.update(handed - first, total);
            if !open {
                quit.store(true, Ordering::Relaxed);
                moved.notify_all();
            }
        }
    });
    handed - first
}

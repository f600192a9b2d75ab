//! The page's side of the worker protocol: one dedicated Worker per page,
//! shared by every handle, with a watchdog. A request still unanswered after
//! [`BUDGET_MS`] is abandoned: the worker is terminated and a fresh one
//! started, and the handle that asked shows that its last edit took too long.
//! Each handle has at most one request in flight; edits made meanwhile are
//! coalesced into the next one (the latest texts win).

use super::protocol::{self, Attached, Reply, Request};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{MessageEvent, Worker};

/// How long a request may take before the worker is replaced.
pub(super) const BUDGET_MS: i32 = 2000;

struct Engine {
    worker: Worker,
    /// Counts the workers started: canvases transferred to one are its own.
    generation: u32,
}

thread_local! {
    /// Numbers requests across workers, so an answer is matched to its request.
    static SEQ: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
    /// Makes the worker: a function from the loader, which creates it from a
    /// Trusted Types script URL where the page enforces Trusted Types.
    static FACTORY: RefCell<Option<js_sys::Function>> = const { RefCell::new(None) };
    /// The requests the worker holds, oldest first: it answers them in turn, so
    /// only the oldest is running, and only its time counts against the budget.
    static QUEUE: RefCell<std::collections::VecDeque<(usize, u32)>> = const { RefCell::new(std::collections::VecDeque::new()) };
    /// Which arming of the watchdog is current; an older timer does nothing.
    static ARMED: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
    static ENGINE: RefCell<Option<Engine>> = const { RefCell::new(None) };
    static STARTED: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// How to make the worker, set by the loader (main.js, embed.js): a function
/// returning a new module Worker (www/main.js and embed.js make it from a
/// Trusted Types policy, so the page can require Trusted Types).
#[wasm_bindgen]
pub fn set_worker_factory(make: js_sys::Function) {
    FACTORY.with(|f| *f.borrow_mut() = Some(make));
}

pub(super) fn new_worker() -> Option<Worker> {
    let make = FACTORY.with(|f| f.borrow().clone())?;
    make.call0(&JsValue::NULL).ok()?.dyn_into().ok()
}

fn start() -> Option<Engine> {
    let worker = new_worker()?;
    let generation = STARTED.with(|g| {
        g.set(g.get() + 1);
        g.get()
    });
    let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |e: MessageEvent| {
        // A terminated worker's last words (its canvases have new owners) are dropped.
        let current = ENGINE.with(|en| en.borrow().as_ref().map(|en| en.generation));
        if current != Some(generation) {
            return;
        }
        let data = e.data();
        let Some((reply, seq, att)) = protocol::decode::<Reply>(&data) else {
            return;
        };
        if let Some(h) = reply.handle() {
            answered(h, seq);
        }
        super::on_reply(reply, seq, att)
    });
    worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
    on_message.forget();
    // A worker that dies (a trap after a panic, a failed load) is replaced at the next request.
    let on_error = Closure::<dyn FnMut(web_sys::Event)>::new(|_| {
        super::on_worker_lost("the simulator stopped unexpectedly");
        ENGINE.with(|e| {
            if let Some(old) = e.borrow_mut().take() {
                old.worker.terminate();
            }
        });
    });
    worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
    on_error.forget();
    Some(Engine { worker, generation })
}

/// Runs `f` on the worker, starting it if needed; `None` if it cannot start.
fn running<R>(f: impl FnOnce(&Engine) -> Option<R>) -> Option<R> {
    ENGINE.with(|e| {
        let mut e = e.borrow_mut();
        if e.is_none() {
            *e = start();
        }
        f(e.as_ref()?)
    })
}

/// The current worker's number (starting it if needed; 0 if it cannot start).
pub(super) fn generation() -> u32 {
    running(|e| Some(e.generation)).unwrap_or(0)
}

/// Sends a request to the worker (starting it if needed); returns its sequence number.
pub(super) fn post(req: &Request) -> Option<u32> {
    post_with(req, Attached::default())
}

/// Sends a request, moving what `att` carries (canvases) to the worker.
pub(super) fn post_with(req: &Request, att: Attached) -> Option<u32> {
    running(|engine| {
        let seq = SEQ.with(|s| {
            s.set(s.get() + 1);
            s.get()
        });
        let (msg, transfer) = protocol::encode(req, seq, att);
        engine
            .worker
            .post_message_with_transfer(&msg, &transfer)
            .ok()?;
        Some(seq)
    })
}

/// Queues the watchdog for request `seq` of handle `id`: its 2 s start when
/// the worker starts on it, after the requests before it are answered. Only a
/// run is abandoned past its budget (the handle's `still_waiting`); a CSV file,
/// bounded by the page's sample budget, holds the queue until it is done.
pub(super) fn watch(id: usize, seq: u32) {
    let first = QUEUE.with(|q| {
        let mut q = q.borrow_mut();
        q.push_back((id, seq));
        q.len() == 1
    });
    if first {
        arm(id, seq);
    }
}

fn arm(id: usize, seq: u32) {
    let generation = ARMED.with(|a| {
        a.set(a.get() + 1);
        a.get()
    });
    let cb = super::once(move || {
        let current = ARMED.with(|a| a.get()) == generation;
        let head = QUEUE.with(|q| q.borrow().front().copied()) == Some((id, seq));
        if current && head && super::still_waiting(id, seq) {
            // The handle gives up first, so the restart does not send its request again.
            super::on_timeout(id);
            restart();
        }
    });
    if let Some(w) = web_sys::window() {
        let _ =
            w.set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), BUDGET_MS);
    }
}

/// A request was answered: the next one in the queue starts its budget now.
fn answered(h: u32, seq: u32) {
    // Only the answer to the running request starts the next one's budget: any
    // other reply (a live frame) must not restart the running one's.
    let next = QUEUE.with(|q| {
        let mut q = q.borrow_mut();
        let was_head = q.front() == Some(&(h as usize, seq));
        q.retain(|&(i, s)| !(i == h as usize && s == seq));
        was_head.then(|| q.front().copied()).flatten()
    });
    if let Some((id, seq)) = next {
        arm(id, seq);
    }
}

/// Terminates the worker; the next request starts a fresh one.
pub(super) fn restart() {
    ENGINE.with(|e| {
        if let Some(old) = e.borrow_mut().take() {
            old.worker.terminate();
        }
    });
    QUEUE.with(|q| q.borrow_mut().clear());
    ARMED.with(|a| a.set(a.get() + 1));
    super::on_worker_lost("");
}

/// Tells the worker a handle is gone, so it frees the handle's canvases and outcome.
pub(super) fn release(id: usize) {
    let (msg, _) = protocol::encode(&Request::Release { handle: id as u32 }, 0, Attached::default());
    ENGINE.with(|e| {
        if let Some(engine) = e.borrow().as_ref() {
            let _ = engine.worker.post_message(&msg);
        }
    });
}

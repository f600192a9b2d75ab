//! A handle's edit loop as a state machine, without the page: what an edit,
//! an answer, the watchdog or a lost worker does to the requests in flight,
//! and what the page is to do about it (issue 21). `web/page/frame.rs` feeds
//! it events and carries out the effects; `tests/it/edit_loop.rs` walks it
//! natively and under node.
//!
//! One request is in flight at a time. Edits made meanwhile mark the loop
//! dirty, and the texts as they are then go when the answer comes. A preview
//! (every k-th sample, while an input moves) owes the full run, asked for
//! once the input rests. Texts the watchdog gave up on are not sent again
//! until an edit changes them.

/// What the page is to do, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect<T> {
    /// Run [`EditLoop::frame`] once the current task ends (a microtask).
    QueueFrame,
    /// Send these texts: a full run or a redraw, or a preview of one.
    Post { texts: T, resimulate: bool, preview: bool },
    /// Start the watchdog on request `seq`.
    Watch(u32),
    /// The handle's `data-busy`: whether anything is asked or on its way.
    Busy(bool),
    /// Show the answer (its pixels and panel).
    Show,
    /// An answer to a request given up on: close its bitmaps, show nothing.
    Drop,
    /// The answer was a preview: start the rest timer for edit `edits`.
    ArmRest(u32),
    /// The answer was a preview (the page counts them).
    Previewed,
    /// The answer was a full run (the page counts frames).
    Completed,
    /// The watchdog gave up: the plots stay, marked stale, with its message.
    TimedOut,
    /// The worker is gone with this handle's request: say so.
    Lost,
    /// No worker could be started for the request.
    CannotStart,
}

/// The loop's state; `T` is the handle's texts.
#[derive(Clone, Debug, Default)]
pub struct EditLoop<T> {
    /// The sequence number of the request in flight.
    pub in_flight: Option<u32>,
    /// Edits made while a request was in flight.
    pub dirty: bool,
    /// A frame is queued.
    pub frame_pending: bool,
    /// The next request simulates (else it only redraws).
    resimulate: bool,
    /// The next request is a preview (an input moving).
    preview_next: bool,
    /// A preview answered and its full run has not.
    pub refine_owed: bool,
    /// The edit whose rest timer runs.
    refine_armed: Option<u32>,
    /// Edits so far (a rest timer names the edit it waits after).
    pub edits: u32,
    /// The texts of the last request sent.
    pub sent: T,
    /// Texts the watchdog gave up on.
    gave_up: Option<T>,
    /// The handle was removed: nothing more is done.
    removed: bool,
}

impl<T: Clone + PartialEq + Default> EditLoop<T> {
    /// A new handle's loop: its first request simulates.
    pub fn new() -> EditLoop<T> {
        EditLoop { resimulate: true, ..EditLoop::default() }
    }

    /// A request is wanted: a run (`resimulate`) or a redraw.
    pub fn schedule(&mut self, resimulate: bool) -> Vec<Effect<T>> {
        if self.removed {
            return Vec::new();
        }
        self.resimulate |= resimulate;
        if self.frame_pending {
            return Vec::new();
        }
        self.frame_pending = true;
        vec![Effect::QueueFrame]
    }

    /// The user edited a field (its text is already in the handle's texts): a
    /// preview while the input moves, a full run once `commit`ted.
    pub fn edit(&mut self, commit: bool) -> Vec<Effect<T>> {
        self.edits = self.edits.wrapping_add(1);
        self.preview_next = !commit;
        self.schedule(true)
    }

    /// Texts set at once (a preset, Back, a shared link): a full run.
    pub fn restore(&mut self) -> Vec<Effect<T>> {
        self.edits = self.edits.wrapping_add(1);
        self.preview_next = false;
        self.schedule(true)
    }

    /// The queued frame, with the texts as they are now.
    pub fn frame(&mut self, texts: &T) -> Vec<Effect<T>> {
        self.frame_pending = false;
        if self.removed {
            return Vec::new();
        }
        if self.in_flight.is_some() {
            self.dirty = true;
            return Vec::new();
        }
        if self.gave_up.as_ref() == Some(texts) {
            return vec![Effect::Busy(false)];
        }
        self.sent = texts.clone();
        let post = Effect::Post { texts: texts.clone(), resimulate: self.resimulate, preview: self.preview_next && self.resimulate };
        self.resimulate = false;
        self.preview_next = false;
        vec![post]
    }

    /// What became of a [`Effect::Post`]: its sequence number, or none when
    /// no worker could take it.
    pub fn posted(&mut self, seq: Option<u32>) -> Vec<Effect<T>> {
        match seq {
            Some(seq) => {
                self.in_flight = Some(seq);
                vec![Effect::Busy(true), Effect::Watch(seq)]
            }
            None => vec![Effect::CannotStart],
        }
    }

    /// The answer to request `seq`, a preview or a full run.
    pub fn answer(&mut self, seq: u32, preview: bool) -> Vec<Effect<T>> {
        if self.removed || self.in_flight != Some(seq) {
            return vec![Effect::Drop];
        }
        self.in_flight = None;
        let mut out = vec![Effect::Show];
        if preview {
            self.refine_owed = true;
            // One timer per edit: a redraw answered as a preview (a plot
            // scrolled into view) must not ask for the same full run again.
            if self.refine_armed != Some(self.edits) {
                self.refine_armed = Some(self.edits);
                out.push(Effect::ArmRest(self.edits));
            }
            out.push(Effect::Previewed);
        } else {
            self.refine_owed = false;
            out.push(Effect::Completed);
        }
        if self.dirty {
            self.dirty = false;
            out.extend(self.schedule(false));
        }
        out.push(Effect::Busy(self.busy()));
        out
    }

    /// The rest timer of edit `edits` ran out: the full run a preview owes,
    /// unless another edit came since.
    pub fn rest(&mut self, edits: u32) -> Vec<Effect<T>> {
        if self.removed || self.edits != edits || !self.refine_owed {
            return Vec::new();
        }
        let mut out = self.schedule(true);
        out.push(Effect::Busy(true));
        out
    }

    /// A plot came into view while a preview's full run is owed: redrawn.
    pub fn came_into_view(&mut self) -> Vec<Effect<T>> {
        if self.refine_owed {
            self.schedule(false)
        } else {
            Vec::new()
        }
    }

    /// The watchdog gave up on the request in flight: its texts are not sent
    /// again until an edit changes them; edits made meanwhile are.
    pub fn timeout(&mut self) -> Vec<Effect<T>> {
        if self.removed {
            return Vec::new();
        }
        self.resimulate = true;
        self.in_flight = None;
        self.refine_owed = false;
        self.gave_up = Some(self.sent.clone());
        let mut out = vec![Effect::Busy(false)];
        if std::mem::take(&mut self.dirty) {
            out.extend(self.schedule(true));
        }
        out.push(Effect::TimedOut);
        out
    }

    /// The worker is gone (a crash, a restart): a request it held is asked
    /// of the next worker, or, when `say`, reported.
    pub fn worker_lost(&mut self, say: bool) -> Vec<Effect<T>> {
        if self.removed {
            return Vec::new();
        }
        let lost = self.in_flight.take().is_some();
        if lost && say {
            return vec![Effect::Lost];
        }
        if lost || self.dirty {
            self.dirty = false;
            return self.schedule(true);
        }
        Vec::new()
    }

    /// The handle was removed: every later event does nothing.
    pub fn remove(&mut self) {
        self.removed = true;
        self.in_flight = None;
        self.frame_pending = false;
        self.refine_owed = false;
    }

    /// Whether anything is asked or on its way (the page's `data-busy`).
    pub fn busy(&self) -> bool {
        self.in_flight.is_some() || self.frame_pending || self.refine_owed
    }
}

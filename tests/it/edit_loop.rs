//! The page's edit loop (`edit_loop::EditLoop`) walked through its events:
//! preview then full run, edits while a request is in flight, the watchdog,
//! Back, a restarted worker, a widget removed mid-run.

use ftc_playground::edit_loop::{EditLoop, Effect};

type Texts = Vec<(&'static str, &'static str)>;
type E = Effect<Texts>;

fn post(texts: &Texts, resimulate: bool, preview: bool) -> E {
    Effect::Post { texts: texts.clone(), resimulate, preview }
}

check! {
    fn a_preview_then_the_full_run_once_the_input_rests() {
        let mut l: EditLoop<Texts> = EditLoop::new();
        let t1 = vec![("fault_time", "6")];
        assert_eq!(l.edit(false), vec![E::QueueFrame]);
        // A second keystroke in the same task queues nothing more.
        assert_eq!(l.edit(false), vec![]);
        assert!(l.busy());
        assert_eq!(l.frame(&t1), vec![post(&t1, true, true)]);
        assert_eq!(l.posted(Some(1)), vec![E::Busy(true), E::Watch(1)]);
        // The preview answers: the rest timer starts for the edit it answers.
        assert_eq!(l.answer(1, true), vec![E::Show, E::ArmRest(2), E::Previewed, E::Busy(true)]);
        assert!(l.refine_owed);
        // A rest timer of an older edit does nothing.
        assert_eq!(l.rest(1), vec![]);
        assert_eq!(l.rest(2), vec![E::QueueFrame, E::Busy(true)]);
        assert_eq!(l.frame(&t1), vec![post(&t1, true, false)]);
        l.posted(Some(2));
        assert_eq!(l.answer(2, false), vec![E::Show, E::Completed, E::Busy(false)]);
        assert!(!l.busy());
        // A redraw answered as a preview after it arms no second timer for the same edit.
        l.schedule(false);
        l.frame(&t1);
        l.posted(Some(3));
        assert_eq!(l.answer(3, true), vec![E::Show, E::Previewed, E::Busy(true)]);
    }
}

check! {
    fn edits_while_a_request_is_in_flight_go_when_it_answers() {
        let mut l: EditLoop<Texts> = EditLoop::new();
        let (t1, t2) = (vec![("q", "1/(0.1s+1)")], vec![("q", "1/(0.2s+1)")]);
        l.edit(true);
        assert_eq!(l.frame(&t1), vec![post(&t1, true, false)]);
        l.posted(Some(7));
        assert_eq!(l.edit(true), vec![E::QueueFrame]);
        // The frame finds a request in flight: nothing is sent, the loop is dirty.
        assert_eq!(l.frame(&t2), vec![]);
        assert!(l.dirty);
        // The stale answer is shown, and the newer texts go at once.
        assert_eq!(l.answer(7, false), vec![E::Show, E::Completed, E::QueueFrame, E::Busy(true)]);
        assert_eq!(l.frame(&t2), vec![post(&t2, true, false)]);
        // An answer to a request never sent, or answered already, is dropped.
        assert_eq!(l.answer(7, false), vec![E::Drop]);
    }
}

check! {
    fn the_watchdog_gives_up_until_an_edit_changes_the_texts() {
        let mut l: EditLoop<Texts> = EditLoop::new();
        let slow = vec![("dt", "1e-7")];
        l.edit(true);
        l.frame(&slow);
        l.posted(Some(1));
        assert_eq!(l.timeout(), vec![E::Busy(false), E::TimedOut]);
        assert!(!l.busy());
        // The answer that comes after all is not shown.
        assert_eq!(l.answer(1, false), vec![E::Drop]);
        // A redraw of the same texts is not sent again.
        l.schedule(false);
        assert_eq!(l.frame(&slow), vec![E::Busy(false)]);
        // An edit that changes them is, as a full run (the timeout owes one).
        let fast = vec![("dt", "1e-3")];
        l.schedule(false);
        assert_eq!(l.frame(&fast), vec![post(&fast, true, false)]);
    }
}

check! {
    fn edits_made_while_the_watchdog_waited_go_to_the_next_worker() {
        let mut l: EditLoop<Texts> = EditLoop::new();
        let (a, b) = (vec![("g1", "1/(s+1)")], vec![("g1", "2/(s+1)")]);
        l.edit(true);
        l.frame(&a);
        l.posted(Some(1));
        l.edit(true);
        l.frame(&b);
        assert_eq!(l.timeout(), vec![E::Busy(false), E::QueueFrame, E::TimedOut]);
        assert_eq!(l.frame(&b), vec![post(&b, true, false)]);
    }
}

check! {
    fn back_restores_texts_as_a_full_run() {
        let mut l: EditLoop<Texts> = EditLoop::new();
        let (a, b) = (vec![("fault_time", "5")], vec![("fault_time", "8")]);
        l.edit(false);
        l.frame(&a);
        l.posted(Some(1));
        l.answer(1, true);
        // Back (or a preset) while the preview's full run is owed: a full run of
        // the restored texts, and the old rest timer no longer counts.
        assert_eq!(l.restore(), vec![E::QueueFrame]);
        assert_eq!(l.frame(&b), vec![post(&b, true, false)]);
        assert_eq!(l.rest(1), vec![]);
    }
}

check! {
    fn a_lost_worker_hands_the_request_to_the_next_or_says_so() {
        let mut l: EditLoop<Texts> = EditLoop::new();
        let a = vec![("q", "1/(s+1)")];
        l.edit(true);
        l.frame(&a);
        l.posted(Some(4));
        // A restart: asked again of the next worker.
        assert_eq!(l.worker_lost(false), vec![E::QueueFrame]);
        assert_eq!(l.frame(&a), vec![post(&a, true, false)]);
        l.posted(Some(5));
        // A crash: said, and nothing is asked until an edit.
        assert_eq!(l.worker_lost(true), vec![E::Lost]);
        assert!(!l.busy());
        // With nothing in flight and nothing pending, a lost worker changes nothing.
        assert_eq!(l.worker_lost(false), vec![]);
        // No worker at all: the page says so.
        l.edit(true);
        l.frame(&a);
        assert_eq!(l.posted(None), vec![E::CannotStart]);
    }
}

check! {
    fn a_widget_removed_mid_run_does_nothing_more() {
        let mut l: EditLoop<Texts> = EditLoop::new();
        let a = vec![("g2", "1/(s+2)")];
        l.edit(false);
        l.frame(&a);
        l.posted(Some(9));
        l.remove();
        assert!(!l.busy());
        assert_eq!(l.answer(9, true), vec![E::Drop]);
        assert_eq!(l.rest(1), vec![]);
        assert_eq!(l.timeout(), vec![]);
        assert_eq!(l.worker_lost(false), vec![]);
        assert_eq!(l.edit(true), vec![]);
        assert_eq!(l.frame(&a), vec![]);
        assert_eq!(l.came_into_view(), vec![]);
    }
}

//! The only module that touches the DOM, split by thread around one typed
//! protocol:
//!
//! - `page/`: the page's thread: handles, their DOM, edit loops and the
//!   transport that starts the engine's worker. It never simulates or draws a
//!   plot.
//! - `worker/`: the engine's worker and the sweep pool's: runs, plots drawn on
//!   transferred canvases, replies. It never touches a document and never
//!   imports `page/`.
//! - `protocol.rs`: the messages between them, the only place that reads or
//!   writes a JavaScript object's keys; it imports neither side.
//!
//! `tests/it/architecture.rs` reads the `use` lines and holds these.

mod page;
mod protocol;
mod worker;

pub use page::{mount_playground, mount_widget, mounted_handles, set_widget_attribute, set_worker_factory, unmount_widget};
pub use worker::worker_message;

//! placeholder
use crate::error::{Error, ErrorKind, Result};
pub fn write_file(_o: &crate::Outcome, _s: &crate::Scenario, _fig: u32, _format: &str, _path: &str) -> Result<()> {
    Err(Error::new(ErrorKind::Format, "not yet"))
}

//! cgrail's one integration-test binary. Each module is one area.

mod agent;
mod util;

//! cgrail's one integration-test binary. Each module is one area.

mod util;
mod agent;

//! Recordings: the versioned record schema, the MCAP writer and reader, checkpoints.
//!
//! (Skeleton: see issue "record, replay, diff, summarize".)

//! The one place a chunk's messages become trials (or a reason the chunk
//! is not used), for [`super::assemble`] and [`crate::record::Index`].

use mcap::records::Record;

use crate::experiment::TrialRecord;
use crate::record::open_trial::OpenTrial;
use crate::record::schema;

/// The trials of one intact chunk's `records`, or why the chunk is not
/// used: every message on `channel` must decode as a trial record whose
/// trial is its log time, after the previous one (the first at `next` or
/// later) and below the `requested` trial count. An outside agent's
/// recording (`open`) holds [`super::outside::OpenTrial`]s: their
/// views ([`super::outside::OpenTrial::view`]).
pub(in crate::record) fn chunk_trials(
    records: &[Record<'_>],
    channel: Option<u16>,
    next: u64,
    requested: u64,
    open: bool,
) -> std::result::Result<Vec<TrialRecord>, String> {
    if open {
        let got = chunk_messages(records, channel, next, requested, |d| {
            schema::decode_open_trial(d).map(|t| (t.trial, t))
        })?;
        return Ok(got.iter().map(|t| t.view()).collect());
    }
    chunk_messages(records, channel, next, requested, |d| {
        schema::decode_trial(d).map(|t| (t.trial, t))
    })
}

/// [`chunk_trials`] of an outside agent's recording, with every command.
pub(in crate::record) fn chunk_open_trials(
    records: &[Record<'_>],
    channel: Option<u16>,
    next: u64,
) -> std::result::Result<Vec<OpenTrial>, String> {
    chunk_messages(records, channel, next, u64::MAX, |d| {
        schema::decode_open_trial(d).map(|t| (t.trial, t))
    })
}

fn chunk_messages<T>(
    records: &[Record<'_>],
    channel: Option<u16>,
    next: u64,
    requested: u64,
    decode: impl Fn(&[u8]) -> std::result::Result<(u64, T), postcard::Error>,
) -> std::result::Result<Vec<T>, String> {
    let mut got: Vec<T> = Vec::new();
    let mut last: Option<u64> = None;
    for rec in records {
        let Record::Message { header: mh, data } = rec else {
            continue;
        };
        if Some(mh.channel_id) != channel {
            continue;
        }
        let due = last.map_or(next, |t| t + 1);
        match decode(data) {
            Err(e) => return Err(format!("trial {} does not decode: {e}", mh.log_time)),
            Ok((t, _)) if t != mh.log_time || t < due || t >= requested => {
                return Err(format!(
                    "found trial {t} (log time {}) where one of trials {due}..{} was due",
                    mh.log_time,
                    if requested == u64::MAX {
                        "".to_string()
                    } else {
                        requested.to_string()
                    }
                ));
            }
            Ok((t, r)) => {
                last = Some(t);
                got.push(r);
            }
        }
    }
    Ok(got)
}

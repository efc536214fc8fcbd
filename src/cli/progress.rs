//! The one progress bar of every long command: done/total, a rate with
//! sensible precision and an ETA, drawn on a terminal only.

use std::io::IsTerminal;
use std::sync::OnceLock;

/// A progress bar (units/s, ETA) on a terminal; nothing otherwise. It can be
/// updated from several threads at once.
pub struct Progress {
    bar: OnceLock<indicatif::ProgressBar>,
    label: String,
    unit: &'static str,
    on_terminal: bool,
}

impl Progress {
    /// A bar counting trials, labelled `label`, shown only when stderr is a terminal.
    pub fn new(label: impl Into<String>) -> Self {
        Self::counting(label, "trials")
    }

    /// A bar counting `unit`s.
    pub fn counting(label: impl Into<String>, unit: &'static str) -> Self {
        Progress {
            bar: OnceLock::new(),
            label: label.into(),
            unit,
            on_terminal: std::io::stderr().is_terminal(),
        }
    }

    /// `done` of `total` units.
    pub fn update(&self, done: u64, total: u64) {
        if !self.on_terminal {
            return;
        }
        let bar = self.bar.get_or_init(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(style(self.unit));
            b.set_message(self.label.clone());
            b.set_position(done);
            b.reset_eta();
            b
        });
        let total = total.max(done);
        if bar.length() != Some(total) {
            bar.set_length(total);
        }
        if done > bar.position() || done == 0 {
            bar.set_position(done);
        }
    }

    /// Remove the bar.
    pub fn finish(&self) {
        if let Some(b) = self.bar.get() {
            b.finish_and_clear();
        }
    }
}

/// `{msg} {bar} {pos}/{len} UNIT  RATE UNIT/s  ETA {eta}`.
pub fn style(unit: &'static str) -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(&format!(
        "{{msg}} {{bar:30}} {{pos}}/{{len}} {unit}  {{rate}}  ETA {{eta}}"
    ))
    .expect("a valid template")
    .with_key(
        "rate",
        move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{} {unit}/s", rate(s.per_sec()));
        },
    )
}

/// A rate with sensible precision: whole numbers from 10 on, one decimal
/// below.
pub fn rate(per_sec: f64) -> String {
    if !per_sec.is_finite() {
        "-".into()
    } else if per_sec >= 10.0 {
        format!("{per_sec:.0}")
    } else {
        format!("{per_sec:.1}")
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn rates_have_sensible_precision() {
        assert_eq!(super::rate(891.0929), "891");
        assert_eq!(super::rate(2.345), "2.3");
        assert_eq!(super::rate(f64::INFINITY), "-");
    }
}

//! The `status` column of trials.csv: how one iteration of one method ended, written by
//! name (`ok`, `crashed`, `diverged`, `unavailable`) or with the reason of a failed fit or
//! synthesis. A diverging learned model is a result, not an error (STYLE).

use std::fmt;

/// How an iteration (or a reference row) ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Every evaluation roll-out finished.
    Ok,
    /// An evaluation roll-out failed (non-finite state or cost): its cost is the cap.
    Crashed,
    /// The learned model's roll-out blew up while the controller planned on it.
    Diverged,
    /// A reference row without a value (the expert could not be built).
    Unavailable,
    /// The learner failed on the data: `fit_failed: <why>`.
    FitFailed(String),
    /// The controller failed on the model for another reason: its message.
    SynthesisFailed(String),
}

impl Status {
    /// The name written to trials.csv: one line, runs of whitespace in a reason joined by
    /// one space.
    pub fn name(&self) -> String {
        let one_line = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
        match self {
            Status::Ok => "ok".into(),
            Status::Crashed => "crashed".into(),
            Status::Diverged => "diverged".into(),
            Status::Unavailable => "unavailable".into(),
            Status::FitFailed(why) => one_line(&format!("fit_failed: {why}")),
            Status::SynthesisFailed(why) => one_line(why),
        }
    }
}

impl Status {
    /// The status a trials.csv `status` cell names ([`Status::name`] read back): the four
    /// names, `fit_failed: <why>`, and any other text as a synthesis failure's reason.
    pub fn from_name(name: &str) -> Status {
        match name {
            "ok" => Status::Ok,
            "crashed" => Status::Crashed,
            "diverged" => Status::Diverged,
            "unavailable" => Status::Unavailable,
            other => match other.strip_prefix("fit_failed: ") {
                Some(why) => Status::FitFailed(why.into()),
                None => Status::SynthesisFailed(other.into()),
            },
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl PartialEq<&str> for Status {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_column_values_and_reasons_stay_one_line() {
        assert_eq!(Status::Ok.name(), "ok");
        assert_eq!(Status::Crashed.name(), "crashed");
        assert_eq!(Status::Diverged.name(), "diverged");
        assert_eq!(Status::Unavailable.name(), "unavailable");
        assert_eq!(
            Status::FitFailed("singular\n  matrix".into()).name(),
            "fit_failed: singular matrix"
        );
        assert_eq!(Status::SynthesisFailed(" a\tb ".into()).name(), "a b");
        assert!(Status::Diverged == "diverged");
    }

    #[test]
    fn a_written_name_reads_back_as_its_status() {
        for s in [
            Status::Ok,
            Status::Crashed,
            Status::Diverged,
            Status::Unavailable,
            Status::FitFailed("singular matrix".into()),
            Status::SynthesisFailed("riccati did not converge".into()),
        ] {
            assert_eq!(Status::from_name(&s.name()), s);
        }
    }
}

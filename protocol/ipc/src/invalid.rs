//! Why a message read from shared memory was dropped (at the bottom: the checks of
//! [`crate::messages`] and [`crate::delta`] both say it).

/// Why a message was dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Invalid {
    RobotOutOfRange(u32),
    NonFinite(&'static str),
    Shape(&'static str),
    Stale {
        tick: u64,
        expected: u64,
    },
    UnknownKind(u32),
    /// A report of a kind its sender does not send (an agent's verdict, a referee's kill).
    NotFromSender {
        kind: u32,
        sender: u32,
    },
    /// A delta that starts after the reader's copy: the reader missed samples.
    Gap {
        held: u64,
        from: u64,
    },
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Invalid::RobotOutOfRange(r) => write!(f, "robot id {r} out of range"),
            Invalid::NonFinite(what) => write!(f, "{what} is not a finite number"),
            Invalid::Shape(what) => write!(f, "{what} does not match the scenario"),
            Invalid::Stale { tick, expected } => write!(f, "tick {tick}, expected {expected}"),
            Invalid::UnknownKind(k) => write!(f, "unknown kind {k}"),
            Invalid::NotFromSender { kind, sender } => {
                write!(
                    f,
                    "a report of kind {kind} from sender {sender}, which does not send it"
                )
            }
            Invalid::Gap { held, from } => {
                write!(f, "delta from label {from} but the copy held is {held}")
            }
        }
    }
}

impl std::error::Error for Invalid {}

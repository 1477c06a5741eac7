//! The default lifecycle state machine of REP-2002, as rcl_lifecycle defines it: its states,
//! its 25 transitions with their ids and labels, and which one a `change_state` request
//! names. Plain data, no I/O, so the services and the tests read the same table.

use crate::msgs::lifecycle_msgs::{State, Transition, TransitionDescription};

/// A state's id and label.
pub type StateId = (u8, &'static str);

pub const UNKNOWN: StateId = (State::PRIMARY_STATE_UNKNOWN, "unknown");
pub const UNCONFIGURED: StateId = (State::PRIMARY_STATE_UNCONFIGURED, "unconfigured");
pub const INACTIVE: StateId = (State::PRIMARY_STATE_INACTIVE, "inactive");
pub const ACTIVE: StateId = (State::PRIMARY_STATE_ACTIVE, "active");
pub const FINALIZED: StateId = (State::PRIMARY_STATE_FINALIZED, "finalized");
pub const CONFIGURING: StateId = (State::TRANSITION_STATE_CONFIGURING, "configuring");
pub const CLEANINGUP: StateId = (State::TRANSITION_STATE_CLEANINGUP, "cleaningup");
pub const SHUTTINGDOWN: StateId = (State::TRANSITION_STATE_SHUTTINGDOWN, "shuttingdown");
pub const ACTIVATING: StateId = (State::TRANSITION_STATE_ACTIVATING, "activating");
pub const DEACTIVATING: StateId = (State::TRANSITION_STATE_DEACTIVATING, "deactivating");
pub const ERRORPROCESSING: StateId = (State::TRANSITION_STATE_ERRORPROCESSING, "errorprocessing");

/// Every state, in rcl's registration order.
pub const STATES: [StateId; 11] = [
    UNKNOWN,
    UNCONFIGURED,
    INACTIVE,
    ACTIVE,
    FINALIZED,
    CONFIGURING,
    CLEANINGUP,
    SHUTTINGDOWN,
    ACTIVATING,
    DEACTIVATING,
    ERRORPROCESSING,
];

/// One edge of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    pub id: u8,
    pub label: &'static str,
    pub start: StateId,
    pub goal: StateId,
}

const fn edge(id: u8, label: &'static str, start: StateId, goal: StateId) -> Edge {
    Edge {
        id,
        label,
        start,
        goal,
    }
}

const OK: &str = "transition_success";
const FAIL: &str = "transition_failure";
const ERR: &str = "transition_error";

/// rcl_lifecycle's default graph: the requested transitions out of the primary states, then
/// the outcomes out of the transition states (ids 10-62: success, failure, error).
pub const EDGES: [Edge; 25] = [
    edge(1, "configure", UNCONFIGURED, CONFIGURING),
    edge(10, OK, CONFIGURING, INACTIVE),
    edge(11, FAIL, CONFIGURING, UNCONFIGURED),
    edge(12, ERR, CONFIGURING, ERRORPROCESSING),
    edge(2, "cleanup", INACTIVE, CLEANINGUP),
    edge(20, OK, CLEANINGUP, UNCONFIGURED),
    edge(21, FAIL, CLEANINGUP, INACTIVE),
    edge(22, ERR, CLEANINGUP, ERRORPROCESSING),
    edge(3, "activate", INACTIVE, ACTIVATING),
    edge(30, OK, ACTIVATING, ACTIVE),
    edge(31, FAIL, ACTIVATING, INACTIVE),
    edge(32, ERR, ACTIVATING, ERRORPROCESSING),
    edge(4, "deactivate", ACTIVE, DEACTIVATING),
    edge(40, OK, DEACTIVATING, INACTIVE),
    edge(41, FAIL, DEACTIVATING, ACTIVE),
    edge(42, ERR, DEACTIVATING, ERRORPROCESSING),
    edge(5, "shutdown", UNCONFIGURED, SHUTTINGDOWN),
    edge(6, "shutdown", INACTIVE, SHUTTINGDOWN),
    edge(7, "shutdown", ACTIVE, SHUTTINGDOWN),
    edge(50, OK, SHUTTINGDOWN, FINALIZED),
    edge(51, FAIL, SHUTTINGDOWN, FINALIZED),
    edge(52, ERR, SHUTTINGDOWN, ERRORPROCESSING),
    edge(60, OK, ERRORPROCESSING, UNCONFIGURED),
    edge(61, FAIL, ERRORPROCESSING, FINALIZED),
    edge(62, ERR, ERRORPROCESSING, FINALIZED),
];

pub fn state(s: StateId) -> State {
    State {
        id: s.0,
        label: s.1.to_string(),
    }
}

impl Edge {
    pub fn transition(&self) -> Transition {
        Transition {
            id: self.id,
            label: self.label.to_string(),
        }
    }

    pub fn description(&self) -> TransitionDescription {
        TransitionDescription {
            transition: self.transition(),
            start_state: state(self.start),
            goal_state: state(self.goal),
        }
    }
}

/// The transitions a client may ask for in `current`.
pub fn available(current: StateId) -> impl Iterator<Item = &'static Edge> {
    EDGES.iter().filter(move |e| e.start == current)
}

/// The transition a `change_state` request names in `current`, or `None` (refused). As in
/// rclcpp, a non-empty label decides (`ros2 service call` leaves the id 0), else the id.
pub fn requested(current: StateId, t: &Transition) -> Option<&'static Edge> {
    available(current).find(|e| match t.label.is_empty() {
        true => e.id == t.id,
        false => e.label == t.label,
    })
}

/// How a transition's work ended, as rclcpp's callback return codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Success,
    Failure,
}

/// The edge out of transition state `via` that `outcome` takes.
pub fn finished(via: StateId, outcome: Outcome) -> Option<&'static Edge> {
    let label = match outcome {
        Outcome::Success => OK,
        Outcome::Failure => FAIL,
    };
    available(via).find(|e| e.label == label)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(id: u8, label: &str) -> Transition {
        Transition {
            id,
            label: label.to_string(),
        }
    }

    #[test]
    fn shutdown_by_label_takes_each_states_own_transition() {
        for (s, id) in [(UNCONFIGURED, 5), (INACTIVE, 6), (ACTIVE, 7)] {
            let e = requested(s, &t(0, "shutdown")).unwrap();
            assert_eq!((e.id, e.goal), (id, SHUTTINGDOWN));
            assert_eq!(finished(e.goal, Outcome::Success).unwrap().goal, FINALIZED);
        }
        assert!(requested(FINALIZED, &t(0, "shutdown")).is_none());
    }

    #[test]
    fn refused_transitions_are_the_ones_the_state_does_not_have() {
        assert!(requested(UNCONFIGURED, &t(3, "")).is_none());
        assert!(requested(UNCONFIGURED, &t(0, "activate")).is_none());
        assert!(requested(ACTIVE, &t(1, "")).is_none());
        // A label wins over a wrong id, as in rclcpp.
        assert_eq!(requested(UNCONFIGURED, &t(9, "configure")).unwrap().id, 1);
        assert_eq!(requested(INACTIVE, &t(3, "")).unwrap().goal, ACTIVATING);
    }

    #[test]
    fn every_transition_state_has_its_three_outcomes() {
        for via in [
            CONFIGURING,
            CLEANINGUP,
            ACTIVATING,
            DEACTIVATING,
            SHUTTINGDOWN,
            ERRORPROCESSING,
        ] {
            let labels: Vec<_> = available(via).map(|e| e.label).collect();
            assert_eq!(labels, [OK, FAIL, ERR], "{via:?}");
            assert_eq!(finished(via, Outcome::Success).unwrap().start, via);
        }
        assert_eq!(
            finished(CONFIGURING, Outcome::Failure).unwrap().goal,
            UNCONFIGURED
        );
        assert_eq!(
            finished(ACTIVATING, Outcome::Failure).unwrap().goal,
            INACTIVE
        );
    }
}

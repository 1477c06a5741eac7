//! `run --lifecycle`: the five services of a managed node and `~/transition_event`, built on
//! ros2-client's `Server` (it has no lifecycle support of its own). The state lives in a
//! `Cell` so the request stream and the replies can both borrow this value.

use std::cell::Cell;
use std::pin::Pin;

use futures::{Stream, StreamExt};
use ros2_client::{Message, RmwRequestId, dds::ServiceMapping};

use super::graph::{GraphError, RELIABLE_10, RosGraph};
use super::lifecycle_machine::{
    self as machine, Edge, Outcome, STATES, StateId, UNCONFIGURED, state,
};
use super::middleware::{Publisher, Server};
use crate::msgs::RosMessage;
use crate::msgs::lifecycle_msgs::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableStatesResponse,
    GetAvailableTransitionsResponse, GetStateResponse, Transition, TransitionEvent,
};

impl Message for EmptyRequest {}
impl Message for ChangeStateRequest {}
impl Message for ChangeStateResponse {}
impl Message for GetStateResponse {}
impl Message for GetAvailableStatesResponse {}
impl Message for GetAvailableTransitionsResponse {}

/// A request to one of the services.
#[derive(Debug)]
pub enum Call {
    Change(RmwRequestId, Transition),
    GetState(RmwRequestId),
    States(RmwRequestId),
    Transitions(RmwRequestId),
    Graph(RmwRequestId),
    /// A request that did not decode: counted, not answered.
    Unreadable,
}

/// All requests of all five services, in arrival order.
pub type Calls<'a> = Pin<Box<dyn Stream<Item = Call> + 'a>>;

type Query<R> = Server<EmptyRequest, R>;

pub struct Lifecycle {
    change: Server<ChangeStateRequest, ChangeStateResponse>,
    get_state: Query<GetStateResponse>,
    states: Query<GetAvailableStatesResponse>,
    transitions: Query<GetAvailableTransitionsResponse>,
    graph: Query<GetAvailableTransitionsResponse>,
    events: Publisher<TransitionEvent>,
    current: Cell<StateId>,
    unreadable: Cell<u64>,
}

fn server<Q: Message + Clone + 'static, R: Message + 'static>(
    graph: &mut RosGraph,
    mapping: ServiceMapping,
    service: &str,
    ty: &str,
) -> Result<Server<Q, R>, GraphError> {
    let name = format!("{}/{service}", graph.fully_qualified_name());
    graph.server(mapping, &name, &format!("lifecycle_msgs/srv/{ty}"))
}

fn mapped<'a, Q: Message + 'a>(
    stream: impl Stream<Item = Result<(RmwRequestId, Q), String>> + 'a,
    f: impl Fn(RmwRequestId, Q) -> Call + 'a,
) -> Calls<'a> {
    Box::pin(stream.map(move |r| match r {
        Ok((id, q)) => f(id, q),
        Err(_) => Call::Unreadable,
    }))
}

/// Nanoseconds since the epoch, as rcl stamps transition events.
fn wall_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos().min(u64::MAX as u128) as u64)
}

impl Lifecycle {
    /// The services under the node's own name (`~/change_state`, ...), unconfigured.
    pub fn new(graph: &mut RosGraph, mapping: ServiceMapping) -> Result<Self, GraphError> {
        let fqn = graph.fully_qualified_name().to_string();
        Ok(Self {
            change: server(graph, mapping, "change_state", "ChangeState")?,
            get_state: server(graph, mapping, "get_state", "GetState")?,
            states: server(graph, mapping, "get_available_states", "GetAvailableStates")?,
            transitions: server(
                graph,
                mapping,
                "get_available_transitions",
                "GetAvailableTransitions",
            )?,
            graph: server(graph, mapping, "get_transition_graph", "GetTransitionGraph")?,
            events: graph.publisher(
                &format!("{fqn}/transition_event"),
                TransitionEvent::TYPE_NAME,
                RELIABLE_10,
            )?,
            current: Cell::new(UNCONFIGURED),
            unreadable: Cell::new(0),
        })
    }

    pub fn current(&self) -> StateId {
        self.current.get()
    }

    /// Requests that did not decode, so far.
    pub fn unreadable(&self) -> u64 {
        self.unreadable.get()
    }

    pub fn calls(&self) -> Calls<'_> {
        Box::pin(futures::stream::select_all([
            mapped(self.change.requests(), |id, q: ChangeStateRequest| {
                Call::Change(id, q.transition)
            }),
            mapped(self.get_state.requests(), |id, _| Call::GetState(id)),
            mapped(self.states.requests(), |id, _| Call::States(id)),
            mapped(self.transitions.requests(), |id, _| Call::Transitions(id)),
            mapped(self.graph.requests(), |id, _| Call::Graph(id)),
        ]))
    }

    /// Answers a query; a `change_state` request comes back with the edge it names, or is
    /// refused here (`success: false`, as rcl answers a transition the state lacks).
    pub fn answer(&self, call: Call) -> Option<(RmwRequestId, &'static Edge)> {
        // A reply that cannot be written is the client's loss: it times out and retries.
        let _ = match call {
            Call::Change(id, t) => match machine::requested(self.current(), &t) {
                Some(edge) => return Some((id, edge)),
                None => self
                    .change
                    .send_response(id, ChangeStateResponse { success: false }),
            },
            Call::GetState(id) => self.get_state.send_response(
                id,
                GetStateResponse {
                    current_state: state(self.current()),
                },
            ),
            Call::States(id) => self.states.send_response(
                id,
                GetAvailableStatesResponse {
                    available_states: STATES.iter().map(|s| state(*s)).collect(),
                },
            ),
            Call::Transitions(id) => self.transitions.send_response(id, self.descriptions(true)),
            Call::Graph(id) => self.graph.send_response(id, self.descriptions(false)),
            Call::Unreadable => {
                self.unreadable.set(self.unreadable.get() + 1);
                Ok(())
            }
        };
        None
    }

    fn descriptions(&self, current_only: bool) -> GetAvailableTransitionsResponse {
        let edges: Vec<&Edge> = match current_only {
            true => machine::available(self.current()).collect(),
            false => machine::EDGES.iter().collect(),
        };
        GetAvailableTransitionsResponse {
            available_transitions: edges.iter().map(|e| e.description()).collect(),
        }
    }

    /// Takes `edge` into its transition state and out by `outcome`, publishing both events,
    /// then answers the request. Returns the state reached.
    pub fn complete(&self, id: RmwRequestId, edge: &Edge, outcome: Outcome) -> StateId {
        self.publish(edge);
        let done = machine::finished(edge.goal, outcome);
        if let Some(out) = done {
            self.publish(out);
        }
        self.current.set(done.map_or(edge.goal, |e| e.goal));
        let success = outcome == Outcome::Success;
        let _ = self
            .change
            .send_response(id, ChangeStateResponse { success });
        self.current()
    }

    fn publish(&self, e: &Edge) {
        let _ = self.events.publish(TransitionEvent {
            timestamp: wall_ns(),
            transition: e.transition(),
            start_state: state(e.start),
            goal_state: state(e.goal),
        });
    }
}

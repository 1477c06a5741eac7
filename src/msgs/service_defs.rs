//! Definitions of the interfaces the node serves and that no message of its own carries: the
//! rcl_interfaces parameter services and the lifecycle_msgs ones, with the message types
//! they use, in `.msg` / `.srv` syntax (Jazzy's). They exist for the type hashes
//! (`type_hash.rs`): rmw_zenoh names every service by its hash.

/// The request and response definitions of a service (`pkg/srv/Name`).
pub fn service(name: &str) -> Option<(&'static str, &'static str)> {
    Some(match name {
        "rcl_interfaces/srv/GetParameters" => ("string[] names\n", "ParameterValue[] values\n"),
        "rcl_interfaces/srv/GetParameterTypes" => ("string[] names\n", "uint8[] types\n"),
        "rcl_interfaces/srv/SetParameters" => (
            "Parameter[] parameters\n",
            "SetParametersResult[] results\n",
        ),
        "rcl_interfaces/srv/SetParametersAtomically" => {
            ("Parameter[] parameters\n", "SetParametersResult result\n")
        }
        "rcl_interfaces/srv/ListParameters" => (
            "uint64 DEPTH_RECURSIVE=0\nstring[] prefixes\nuint64 depth\n",
            "ListParametersResult result\n",
        ),
        "rcl_interfaces/srv/DescribeParameters" => {
            ("string[] names\n", "ParameterDescriptor[] descriptors\n")
        }
        "lifecycle_msgs/srv/ChangeState" => ("Transition transition\n", "bool success\n"),
        "lifecycle_msgs/srv/GetState" => ("", "State current_state\n"),
        "lifecycle_msgs/srv/GetAvailableStates" => ("", "State[] available_states\n"),
        "lifecycle_msgs/srv/GetAvailableTransitions" | "lifecycle_msgs/srv/GetTransitionGraph" => {
            ("", "TransitionDescription[] available_transitions\n")
        }
        _ => return None,
    })
}

/// Every service the node serves (`ros2 service list`'s types).
pub const SERVED: [&str; 11] = [
    "rcl_interfaces/srv/GetParameters",
    "rcl_interfaces/srv/GetParameterTypes",
    "rcl_interfaces/srv/SetParameters",
    "rcl_interfaces/srv/SetParametersAtomically",
    "rcl_interfaces/srv/ListParameters",
    "rcl_interfaces/srv/DescribeParameters",
    "lifecycle_msgs/srv/ChangeState",
    "lifecycle_msgs/srv/GetState",
    "lifecycle_msgs/srv/GetAvailableStates",
    "lifecycle_msgs/srv/GetAvailableTransitions",
    "lifecycle_msgs/srv/GetTransitionGraph",
];

/// The message types those services use (`pkg/Type`), `ServiceEventInfo`, which every
/// service's event message carries, and what a node publishes besides its own topics
/// (`/rosout`, `/parameter_events`, a managed node's `transition_event`).
pub fn message(name: &str) -> Option<&'static str> {
    Some(match name {
        "rcl_interfaces/ParameterValue" => {
            "uint8 type\nbool bool_value\nint64 integer_value\nfloat64 double_value\n\
             string string_value\nbyte[] byte_array_value\nbool[] bool_array_value\n\
             int64[] integer_array_value\nfloat64[] double_array_value\nstring[] string_array_value\n"
        }
        "rcl_interfaces/Parameter" => "string name\nParameterValue value\n",
        "rcl_interfaces/SetParametersResult" => "bool successful\nstring reason\n",
        "rcl_interfaces/ListParametersResult" => "string[] names\nstring[] prefixes\n",
        "rcl_interfaces/ParameterDescriptor" => {
            "string name\nuint8 type\nstring description\nstring additional_constraints\n\
             bool read_only false\nbool dynamic_typing false\n\
             FloatingPointRange[<=1] floating_point_range\nIntegerRange[<=1] integer_range\n"
        }
        "rcl_interfaces/FloatingPointRange" => {
            "float64 from_value\nfloat64 to_value\nfloat64 step\n"
        }
        "rcl_interfaces/IntegerRange" => "int64 from_value\nint64 to_value\nuint64 step\n",
        "lifecycle_msgs/State" => {
            "uint8 PRIMARY_STATE_UNKNOWN=0\nuint8 PRIMARY_STATE_UNCONFIGURED=1\n\
             uint8 PRIMARY_STATE_INACTIVE=2\nuint8 PRIMARY_STATE_ACTIVE=3\n\
             uint8 PRIMARY_STATE_FINALIZED=4\nuint8 id\nstring label\n"
        }
        "lifecycle_msgs/Transition" => {
            "uint8 TRANSITION_CREATE=0\nuint8 TRANSITION_CONFIGURE=1\nuint8 id\nstring label\n"
        }
        "lifecycle_msgs/TransitionDescription" => {
            "Transition transition\nState start_state\nState goal_state\n"
        }
        "lifecycle_msgs/TransitionEvent" => {
            "uint64 timestamp\nTransition transition\nState start_state\nState goal_state\n"
        }
        "rcl_interfaces/Log" => {
            "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n\
             builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\n\
             string file\nstring function\nuint32 line\n"
        }
        "rcl_interfaces/ParameterEvent" => {
            "builtin_interfaces/Time stamp\nstring node\nParameter[] new_parameters\n\
             Parameter[] changed_parameters\nParameter[] deleted_parameters\n"
        }
        "service_msgs/ServiceEventInfo" => {
            "uint8 REQUEST_SENT=0\nuint8 REQUEST_RECEIVED=1\nuint8 RESPONSE_SENT=2\n\
             uint8 RESPONSE_RECEIVED=3\nuint8 event_type\nbuiltin_interfaces/Time stamp\n\
             char[16] client_gid\nint64 sequence_number\n"
        }
        _ => return None,
    })
}

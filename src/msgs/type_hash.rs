//! REP-2011 type hashes (`RIHS01_<sha256>`), as Jazzy's rosidl computes them: the SHA-256 of
//! the canonical JSON of a type's description (its fields, then every type it refers to,
//! sorted by name; defaults and constants left out). Computed from the definitions the node
//! embeds (`schema.rs`, kpe_msgs from `msgs/`), so no hash is written by hand. rmw_zenoh
//! puts the hash in every key, and Jazzy's DDS RMWs in each endpoint's USER_DATA.
//!
//! Written here because no crate computes them from `.msg` text: ros2-client's own table
//! covers only the types its Zenoh backend sends.

use std::collections::BTreeMap;
use std::fmt::Write;

use sha2::{Digest, Sha256};

use super::schema::{self, short_name};
use super::service_defs;

/// One field of an individual type description.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Field {
    name: String,
    type_id: u8,
    capacity: u64,
    string_capacity: u64,
    /// `pkg/msg/Type` of a nested type, else empty.
    nested: String,
}

/// type_description_interfaces/msg/FieldType ids of the primitive types.
fn primitive_id(base: &str) -> Option<u8> {
    Some(match base {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

/// `pkg/Type` or `Type` (of `package`) as `pkg/msg/Type`; a service's own parts
/// (`Name_Request`, `Name_Response`, `Name_Event`) are `pkg/srv/...`.
fn full_name(package: &str, base: &str) -> String {
    let service_part = ["_Request", "_Response", "_Event"]
        .iter()
        .any(|s| base.ends_with(s));
    match base.split_once('/') {
        Some((pkg, ty)) => format!("{pkg}/msg/{}", ty.rsplit('/').next().unwrap_or(ty)),
        None if service_part => format!("{package}/srv/{base}"),
        None => format!("{package}/msg/{base}"),
    }
}

/// A field line's type (`float64[9]`, `string<=8[<=3]`, `pkg/Type[]`) in `package`.
fn field(package: &str, ty: &str, name: &str) -> Option<Field> {
    let (base, suffix) = match ty.find('[') {
        Some(i) => (&ty[..i], Some(ty[i + 1..].strip_suffix(']')?)),
        None => (ty, None),
    };
    let (base, string_capacity) = match base.split_once("<=") {
        Some((b, n)) => (b, n.parse().ok()?),
        None => (base, 0),
    };
    let (mut type_id, nested) = match primitive_id(base) {
        // Bounded strings have their own ids (21, 22).
        Some(17) if string_capacity > 0 => (21, String::new()),
        Some(18) if string_capacity > 0 => (22, String::new()),
        Some(id) => (id, String::new()),
        None => (1, full_name(package, base)),
    };
    let capacity = match suffix {
        None => 0,
        Some("") => {
            type_id += 144;
            0
        }
        Some(n) => match n.strip_prefix("<=") {
            Some(max) => {
                type_id += 96;
                max.trim().parse().ok()?
            }
            None => {
                type_id += 48;
                n.trim().parse().ok()?
            }
        },
    };
    Some(Field {
        name: name.to_string(),
        type_id,
        capacity,
        string_capacity,
        nested,
    })
}

/// The fields of `type_name` (`pkg/msg/Type`) from its definition text.
fn fields_of(type_name: &str, lookup: &dyn Fn(&str) -> Option<String>) -> Option<Vec<Field>> {
    let text = lookup(type_name)?;
    let package = type_name.split('/').next().unwrap_or("");
    let mut fields: Vec<Field> = schema::fields(&text)
        .iter()
        .map(|(ty, name)| field(package, ty, name))
        .collect::<Option<_>>()?;
    if fields.is_empty() {
        // rosidl gives an empty message one member, as IDL structs need one.
        fields.push(Field {
            name: "structure_needs_at_least_one_member".into(),
            type_id: 3,
            capacity: 0,
            string_capacity: 0,
            nested: String::new(),
        });
    }
    Some(fields)
}

fn json_string(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// One individual type description as Python's `json.dumps(separators=(', ', ': '))`
/// writes it (the form rosidl hashes).
fn describe(name: &str, fields: &[Field], out: &mut String) {
    out.push_str("{\"type_name\": ");
    json_string(name, out);
    out.push_str(", \"fields\": [");
    for (i, f) in fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        json_string(&f.name, out);
        let _ = write!(
            out,
            ", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": ",
            f.type_id, f.capacity, f.string_capacity
        );
        json_string(&f.nested, out);
        out.push_str("}}");
    }
    out.push_str("]}");
}

/// The canonical JSON of `type_name` with definitions from `lookup` (`pkg/msg/Type` to text).
pub fn hashable_json(type_name: &str, lookup: &dyn Fn(&str) -> Option<String>) -> Option<String> {
    let top = fields_of(type_name, lookup)?;
    let mut refs: BTreeMap<String, Vec<Field>> = BTreeMap::new();
    let mut queue: Vec<String> = top.iter().map(|f| f.nested.clone()).collect();
    while let Some(t) = queue.pop() {
        if t.is_empty() || refs.contains_key(&t) {
            continue;
        }
        let fields = fields_of(&t, lookup)?;
        queue.extend(fields.iter().map(|f| f.nested.clone()));
        refs.insert(t, fields);
    }
    let mut out = String::from("{\"type_description\": ");
    describe(type_name, &top, &mut out);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, (name, fields)) in refs.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        describe(name, fields, &mut out);
    }
    out.push_str("]}");
    Some(out)
}

/// `RIHS01_<sha256 hex>` of the canonical JSON.
pub fn rihs01_of_json(json: &str) -> String {
    let digest = Sha256::digest(json.as_bytes());
    let mut s = String::from("RIHS01_");
    for b in digest {
        let _ = write!(s, "{b:02x}");
    }
    s
}

/// The embedded definition of `pkg/msg/Type`, or of a service's part (`pkg/srv/Name_Request`,
/// `_Response`, and `_Event` as rosidl makes it: the event info, then at most one request
/// and one response).
fn embedded(type_name: &str) -> Option<String> {
    let short = short_name(type_name);
    if let Some(text) = schema::definition(&short).or_else(|| service_defs::message(&short)) {
        return Some(text.to_string());
    }
    let (service, part) = type_name.rsplit_once('_')?;
    let (request, response) = service_defs::service(service)?;
    let name = service.rsplit('/').next().unwrap_or(service);
    Some(match part {
        "Request" => request.to_string(),
        "Response" => response.to_string(),
        "Event" => format!(
            "service_msgs/ServiceEventInfo info\n{name}_Request[<=1] request\n{name}_Response[<=1] response\n"
        ),
        _ => return None,
    })
}

/// The RIHS01 hash of a service the node serves (`pkg/srv/Name`): of the type rosidl makes
/// of it, `request_message`, `response_message` and `event_message`.
pub fn service_hash(service: &str) -> Option<String> {
    service_defs::service(service)?;
    let top = |t: &str| match t == service {
        true => {
            let name = service.rsplit('/').next().unwrap_or(service);
            Some(format!(
                "{name}_Request request_message\n{name}_Response response_message\n{name}_Event event_message\n"
            ))
        }
        false => embedded(t),
    };
    hashable_json(service, &top).map(|j| rihs01_of_json(&j))
}

/// The RIHS01 hash of a message type the node embeds (`pkg/msg/Type`), `None` for one it
/// does not know.
pub fn type_hash(type_name: &str) -> Option<String> {
    hashable_json(type_name, &embedded).map(|j| rihs01_of_json(&j))
}

/// Like [`type_hash`], with definitions from `lookup` (for types the node does not embed).
pub fn type_hash_with(type_name: &str, lookup: &dyn Fn(&str) -> Option<String>) -> Option<String> {
    hashable_json(type_name, lookup).map(|j| rihs01_of_json(&j))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Jazzy's published hashes (the installed `share/<pkg>/msg/*.json`), with the
    /// definitions of those packages.
    fn jazzy(name: &str) -> Option<String> {
        Some(
            match name {
                "std_msgs/msg/String" => "string data\n",
                "builtin_interfaces/msg/Time" => "int32 sec\nuint32 nanosec\n",
                "rcl_interfaces/msg/Log" => {
                    "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n\
                     builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\n\
                     string file\nstring function\nuint32 line\n"
                }
                _ => return None,
            }
            .to_string(),
        )
    }

    #[test]
    fn jazzy_known_answers() {
        assert_eq!(
            type_hash_with("std_msgs/msg/String", &jazzy).as_deref(),
            Some("RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18")
        );
        let log = Some("RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac");
        assert_eq!(
            type_hash_with("rcl_interfaces/msg/Log", &jazzy).as_deref(),
            log
        );
        // The embedded definition, which the node's /rosout publisher announces.
        assert_eq!(type_hash("rcl_interfaces/msg/Log").as_deref(), log);
    }

    #[test]
    fn embedded_types_hash_as_jazzy_publishes_them() {
        // As `ros2 topic info -v` on Jazzy shows them (sensor_msgs 5.3, vision_msgs 4.1,
        // diagnostic_msgs 5.3, std_msgs 5.3).
        for (t, want) in [
            (
                "std_msgs/msg/Header",
                "f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
            ),
            (
                "sensor_msgs/msg/Image",
                "d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47",
            ),
            (
                "sensor_msgs/msg/CompressedImage",
                "15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
            ),
            (
                "sensor_msgs/msg/CameraInfo",
                "b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275",
            ),
            (
                "vision_msgs/msg/Detection2DArray",
                "214274120007f4a683866481336b70310268cfa107aebe9d594a6acf75bda968",
            ),
            (
                "diagnostic_msgs/msg/DiagnosticArray",
                "5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
            ),
        ] {
            assert_eq!(type_hash(t), Some(format!("RIHS01_{want}")), "{t}");
        }
    }

    #[test]
    fn served_services_hash_as_jazzy_publishes_them() {
        for (srv, want) in [
            (
                "GetParameters",
                "bf9803d5c74cf989a5de3e0c2e99444599a627c7ff75f97b8c05b01003675cbc",
            ),
            (
                "GetParameterTypes",
                "da199c878688b3e530bdfe3ca8f74cb9fa0c303101e980a9e8f260e25e1c80ca",
            ),
            (
                "SetParameters",
                "56eed9a67e169f9cb6c1f987bc88f868c14a8fc9f743a263bc734c154015d7e0",
            ),
            (
                "SetParametersAtomically",
                "0e192ef259c07fc3c07a13191d27002222e65e00ccec653ca05e856f79285fcd",
            ),
            (
                "ListParameters",
                "3e6062bfbb27bfb8730d4cef2558221f51a11646d78e7bb30a1e83afac3aad9d",
            ),
            (
                "DescribeParameters",
                "845b484d71eb0673dae682f2e3ba3c4851a65a3dcfb97bddd82c5b57e91e4cff",
            ),
        ] {
            let name = format!("rcl_interfaces/srv/{srv}");
            assert_eq!(
                service_hash(&name),
                Some(format!("RIHS01_{want}")),
                "{name}"
            );
        }
        for srv in service_defs::SERVED {
            assert!(service_hash(srv).is_some(), "{srv}");
        }
        assert!(service_hash("nope/srv/Nothing").is_none());
    }

    #[test]
    fn field_types_map_to_rosidl_ids() {
        let f =
            |ty| field("p", ty, "x").map(|f| (f.type_id, f.capacity, f.string_capacity, f.nested));
        assert_eq!(f("float64[9]"), Some((11 + 48, 9, 0, String::new())));
        assert_eq!(f("uint8[]"), Some((3 + 144, 0, 0, String::new())));
        assert_eq!(f("string<=8[<=3]"), Some((21 + 96, 3, 8, String::new())));
        assert_eq!(f("Point2D"), Some((1, 0, 0, "p/msg/Point2D".into())));
        assert_eq!(
            f("std_msgs/Header[]"),
            Some((145, 0, 0, "std_msgs/msg/Header".into()))
        );
        assert_eq!(f("float64[x]"), None);
    }

    #[test]
    fn every_embedded_type_has_a_hash() {
        for t in [
            "sensor_msgs/msg/CameraInfo",
            "sensor_msgs/msg/Image",
            "sensor_msgs/msg/CompressedImage",
            "vision_msgs/msg/Detection2DArray",
            "kpe_msgs/msg/RoiEncodingArray",
            "diagnostic_msgs/msg/DiagnosticArray",
            "rosgraph_msgs/msg/Clock",
            "foxglove_msgs/msg/ImageAnnotations",
        ] {
            let h = type_hash(t).unwrap_or_else(|| panic!("{t}"));
            assert!(h.starts_with("RIHS01_") && h.len() == 71, "{t}: {h}");
        }
        assert!(type_hash("nope/msg/Nothing").is_none());
    }
}

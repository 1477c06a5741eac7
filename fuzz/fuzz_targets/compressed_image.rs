#![no_main]
//! cargo fuzz target: see `kpe_node::fuzzing::compressed_image`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| kpe_node::fuzzing::compressed_image(data));

//! bytes -> Episode or error, never a panic, an abort or a huge allocation.
//! Also checks the summary reader, and that whatever parses writes back and reads back equal.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taxpose_core::episode_log::{read_episode_bytes, summarize_bytes, write_episode_bytes, WriteOptions};

fuzz_target!(|data: &[u8]| {
    let _ = summarize_bytes(data);
    if let Ok(ep) = read_episode_bytes(data) {
        if let Ok(bytes) = write_episode_bytes(&ep, &WriteOptions::default()) {
            let again = read_episode_bytes(&bytes).expect("a written episode reads back");
            // NaN != NaN, so compare the re-encoded bytes rather than the episodes.
            let bytes2 = write_episode_bytes(&again, &WriteOptions::default()).unwrap();
            assert_eq!(bytes, bytes2);
        }
    }
});

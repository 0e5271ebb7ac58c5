//! Fuzz target: any bytes, in any split, through the RPLIDAR decoder, the revolution
//! assembler and the request decoder must never panic. The first input byte picks the
//! descriptor the stream is assumed to follow (so the frame decoders get exercised), the
//! second the chunk size.
#![no_main]

use libfuzzer_sys::fuzz_target;
use morphoplan::lidar::rplidar::{AnswerType, Decoder, Descriptor, Event, RequestDecoder, RevolutionAssembler};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else { return };
    let Some((&chunk, rest)) = rest.split_first() else { return };
    let prefix = match pick % 4 {
        0 => Descriptor::multiple(5, AnswerType::Measurement).encode().to_vec(),
        1 => Descriptor::multiple(84, AnswerType::Capsuled).encode().to_vec(),
        2 => Descriptor::multiple(84, AnswerType::DenseCapsuled).encode().to_vec(),
        _ => Vec::new(),
    };
    let mut d = Decoder::new();
    let mut asm = RevolutionAssembler::new();
    let mut events = Vec::new();
    d.feed(&prefix, &mut events);
    for part in rest.chunks(usize::from(chunk).max(1)) {
        d.feed(part, &mut events);
    }
    for e in &events {
        if let Event::Node(n) = e {
            let _ = asm.push(n, 0.0);
        }
    }
    let _ = RequestDecoder::new().feed(rest);
});
